# Over config/cells/vertical_in_plane.yaml: the tool axis along +x of the plane (in it) and
# the shoulder lifted past the back (start: shoulder lift -232 deg, Jacobian condition 8.6).
# python -m velcro_eval.loop_sim --placement params --seed 7 --first 2 \
#   --params config/cells/vertical_in_plane.yaml --params config/cells/vertical_in_plane_back.yaml
velcro_sim:
  ros__parameters:
    use_initial_joints: true
    seed_from_initial_joints: true
    initial_joints: [-0.2618, -4.0492, 1.4835, -0.576, -1.0123, -1.5708]
    tool_rotation_rpy: [1.570796, 0.0, 1.570796]
