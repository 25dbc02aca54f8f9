# A vertical strap plane with the tool axis normal to it (issue 39's UR5 stand-in):
# python -m velcro_eval.loop_sim --placement params --params config/cells/vertical_normal.yaml
# The plane's x axis (along the strap) is horizontal, its y axis (the free side) points up;
# the tool's z axis (and the 16 cm tool offset) points into the plane (-z), its x along the
# strap (the default orientation). The arm follows its commands rate-limited at 1 rad/s,
# without a first-order lag.
/**:
  ros__parameters:
    tool_offset: [0.0, 0.0, 0.16]
    plane_origin: [-0.4, 0.3, 0.0]
    plane_rpy: [1.5707963267948966, 0.0, 0.3]
velcro_sim:
  ros__parameters:
    tool_rotation_rpy: [3.141592653589793, 0.0, 0.0]
    arm:
      velocity_scale: 0.31746   # 1 rad/s of the UR5's 3.15 rad/s
      time_constant: 0.0        # rate-limited, no first-order lag
