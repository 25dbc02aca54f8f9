# The peeling graph as four containers on one DDS network (the image of
# docker/Dockerfile). Build once: docker build -f docker/Dockerfile -t velcro .
# Then: docker compose -f docker/compose.yaml up, and send a goal from any of them:
#   docker compose -f docker/compose.yaml exec planner bash -lc \
#     'ros2 action send_goal /velcro/peel_episode velcro_msgs/action/PeelEpisode "{}"'
# For a real arm, drop the sim service and put your geometry in a file mounted at
# /ws/config/my_arm.yaml, added as the last --params-file of each node.
x-node: &node
  image: velcro
  network_mode: host          # DDS discovery between the containers
  ipc: host                   # Fast DDS shared memory between the containers
  environment:
    ROS_DOMAIN_ID: "42"
  restart: "no"

services:
  sim:
    <<: *node
    command: ["bash", "-lc", "source /ws/install/setup.bash && ros2 run velcro_sim sim_node --ros-args --params-file /ws/config/geometry.yaml --params-file /ws/config/sim.yaml"]
  force_loop:
    <<: *node
    command: ["bash", "-lc", "source /ws/install/setup.bash && ros2 run velcro_controller force_loop_node --ros-args --params-file /ws/config/geometry.yaml --params-file /ws/config/force_loop.yaml"]
  estimator:
    <<: *node
    command: ["bash", "-lc", "source /ws/install/setup.bash && ros2 run velcro_estimator estimator_node --ros-args --params-file /ws/config/geometry.yaml --params-file /ws/config/estimator.yaml"]
  planner:
    <<: *node
    command: ["bash", "-lc", "source /ws/install/setup.bash && ros2 run velcro_controller planner_node --ros-args --params-file /ws/config/geometry.yaml --params-file /ws/config/planner.yaml"]
