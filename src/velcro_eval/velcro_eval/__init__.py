"""velcro_eval package."""
