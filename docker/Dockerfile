# A system-ROS image of the workspace (the apt route, no venv):
#   docker build -f docker/Dockerfile -t velcro .
#   docker run --rm velcro                      # the demo: one simulated episode
#   docker run --rm -it velcro bash -lc 'colcon test --base-paths src && colcon test-result'
#   docker compose -f docker/compose.yaml up    # the four nodes as separate containers
# Not exercised in CI here (no Docker engine on the CI machines); the same
# steps are the "ROS users" section of README.md.
FROM ros:jazzy-ros-base

ENV DEBIAN_FRONTEND=noninteractive
RUN apt-get update && apt-get install -y --no-install-recommends \
      python3-pip python3-colcon-common-extensions python3-rosdep \
      python3-numpy python3-scipy python3-yaml python3-matplotlib python3-pytest \
      ros-jazzy-ament-flake8 ros-jazzy-ament-pep257 ros-jazzy-ament-cmake-pytest \
      ros-jazzy-pinocchio ros-jazzy-example-robot-data ros-jazzy-std-srvs \
      ros-jazzy-visualization-msgs ros-jazzy-launch-ros \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /ws
COPY . /ws
# Ruckig has no Jazzy apt package with Python bindings: take it from PyPI.
RUN pip3 install --break-system-packages ruckig==0.19.4 \
    && . /opt/ros/jazzy/setup.sh \
    && colcon build --base-paths src

RUN echo 'source /opt/ros/jazzy/setup.bash && source /ws/install/setup.bash' >> /root/.bashrc
ENV VELCRO_CONFIG_DIR=/ws/config
CMD ["bash", "-lc", "source /opt/ros/jazzy/setup.bash && source /ws/install/setup.bash && python3 -m velcro_eval.demo_node --json /tmp/demo.json"]
