# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The peeling graph for a real arm: force loop, estimator and planner (no sim).

    ros2 launch velcro_controller peeling.launch.py params_file:=/path/to/my_arm.yaml

``params_file`` (a ROS 2 parameter file, e.g. a ``/**:`` section with the
geometry parameters) is applied to every node after the packaged defaults.
The arm driver must already publish ``/joint_states`` and
``/force_torque_sensor_broadcaster/wrench`` and run a position controller
listening on ``/forward_position_controller/commands``.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

NODES = (('velcro_controller', 'force_loop_node', 'force_loop.yaml'),
         ('velcro_estimator', 'estimator_node', 'estimator.yaml'),
         ('velcro_controller', 'planner_node', 'planner.yaml'))


def config_file(package: str, name: str) -> str:
    """Return an installed parameter file of a package."""
    return os.path.join(get_package_share_directory(package), 'config', name)


def peeling_nodes(params_file):
    """Return the three nodes: geometry defaults, the node's defaults, then ``params_file``."""
    geometry = config_file('velcro_estimator', 'geometry.yaml')
    return [Node(package=package, executable=executable, output='screen',
                 parameters=[geometry, config_file(package, own), params_file])
            for package, executable, own in NODES]


def generate_launch_description() -> LaunchDescription:
    """Launch the three nodes."""
    return LaunchDescription([
        DeclareLaunchArgument(
            'params_file', default_value=config_file('velcro_estimator', 'geometry.yaml'),
            description='ROS 2 parameter file applied to every node last (your arm)'),
        *peeling_nodes(LaunchConfiguration('params_file')),
    ])
