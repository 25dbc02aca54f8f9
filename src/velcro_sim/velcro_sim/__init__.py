"""velcro_sim package."""
