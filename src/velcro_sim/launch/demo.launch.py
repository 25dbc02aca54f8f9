# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
The simulated peeling graph: the sim arm and strap plus the three peeling nodes.

    ros2 launch velcro_sim demo.launch.py shape:=arc seed:=3 rviz:=true
    ros2 action send_goal /velcro/peel_episode velcro_msgs/action/PeelEpisode "{}"

``shape``/``seed``/``index`` choose a paper generator configuration;
``scenario_file`` + ``scenario_name`` a scenario file instead.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.conditions import IfCondition
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

#: launch argument -> (default, parameter type of the sim node)
ARGUMENTS = {'shape': ('flat', str), 'seed': ('0', int), 'index': ('0', int),
             'scenario_file': ('', str), 'scenario_name': ('', str)}


def generate_launch_description() -> LaunchDescription:
    """Launch the sim, the peeling graph and optionally RViz."""
    controller_share = get_package_share_directory('velcro_controller')
    geometry = os.path.join(get_package_share_directory('velcro_estimator'), 'config',
                            'geometry.yaml')
    sim_defaults = os.path.join(get_package_share_directory('velcro_sim'), 'config', 'sim.yaml')
    rviz_config = os.path.join(get_package_share_directory('velcro_sim'), 'config',
                               'velcro.rviz')
    arguments = [DeclareLaunchArgument(name, default_value=default)
                 for name, (default, _) in ARGUMENTS.items()]
    arguments.append(DeclareLaunchArgument('rviz', default_value='false'))
    sim = Node(package='velcro_sim', executable='sim_node', output='screen',
               parameters=[geometry, sim_defaults,
                           {name: ParameterValue(LaunchConfiguration(name), value_type=kind)
                            for name, (_, kind) in ARGUMENTS.items()}])
    peeling = IncludeLaunchDescription(PythonLaunchDescriptionSource(
        os.path.join(controller_share, 'launch', 'peeling.launch.py')))
    rviz = Node(package='rviz2', executable='rviz2', arguments=['-d', rviz_config],
                condition=IfCondition(LaunchConfiguration('rviz')))
    return LaunchDescription([*arguments, sim, peeling, rviz])
