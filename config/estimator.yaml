velcro_estimator:
  ros__parameters: {}
