"""velcro_controller package."""
