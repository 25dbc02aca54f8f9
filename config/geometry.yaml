# The geometry parameters (velcro_estimator.geometry.GeometryConfig), read by
# every node. SI units (m, rad); plane_rpy is fixed-axis roll, pitch, yaw.
/**:
  ros__parameters:
    base_frame: base_link            # frame of the arm base; plane_origin/plane_rpy are in it
    tool_frame: tool0                # flange frame the F/T sensor and gripper are mounted on
    plane_frame: strap_plane         # frame_id of the strap plane in estimates and results
    tool_offset: [0.0, 0.0, 0.0]     # gripped strap end in tool_frame (m)
    plane_origin: [-0.62424, 0.280362, 0.0] # strap plane origin (the strap's start) in base_frame (m)
    plane_rpy: [0.0, 0.0, -0.087266] # strap plane orientation in base_frame (rad)
    joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]
    urdf_path: ''                    # empty: example-robot-data's UR5
    force_sign: 1.0                  # +1: the wrench is the force of the strap on the tool
    initial_peeled: 0.1              # prior peeled length r at the start (m)
