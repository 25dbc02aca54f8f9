"""velcro_estimator package."""
