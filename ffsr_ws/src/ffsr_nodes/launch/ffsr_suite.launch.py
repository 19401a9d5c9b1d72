# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
The ffsr suite: obstacle input, map server, planner, free-floating simulator, executive.

    ros2 launch ffsr_nodes ffsr_suite.launch.py
    ros2 launch ffsr_nodes ffsr_suite.launch.py params_file:=/path/to/params.yaml
    ros2 launch ffsr_nodes ffsr_suite.launch.py rviz:=true robot:=ffsr_default

Each node is its own process (the executables ``ros2 run ffsr_nodes <name>`` starts),
with the parameters of ``params_file`` (default: the installed config/ffsr_params.yaml).
``rviz:=true`` also starts RViz with the installed rviz/ffsr.rviz (the simulator's
markers and odometry in ``world``, the map layers in ``joint_space``, placed beside the
workspace by a static transform), and robot_state_publisher with the URDF of ``robot``
(``ffsr_urdf``, the same the simulator publishes latched on /robot_description) fed by
/ffsr/joint_states. RViz and robot_state_publisher come with a desktop install of ROS 2,
not with ros-base.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import Command, LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

NODES = ('obstacle_input', 'map_server', 'planner', 'simulator', 'executive')
# Where the joint-space layers appear in RViz: the map's origin (joint 1 = 0, joint 2 = 0)
# 4 m to the right of the workspace's, 1 m of the view per rad.
JOINT_SPACE_IN_WORLD = ('4.0', '0.0', '0.0', '0', '0', '0')


def generate_launch_description():
    share = get_package_share_directory('ffsr_nodes')
    params = LaunchConfiguration('params_file')
    rviz = IfCondition(LaunchConfiguration('rviz'))
    description = ParameterValue(Command(['ros2 run ffsr_core ffsr_urdf ',
                                          LaunchConfiguration('robot')]),
                                 value_type=str)
    return LaunchDescription([
        DeclareLaunchArgument('params_file',
                              default_value=os.path.join(share, 'config', 'ffsr_params.yaml'),
                              description='YAML parameter file of the four nodes'),
        DeclareLaunchArgument('rviz', default_value='false',
                              description='also start RViz and robot_state_publisher'),
        DeclareLaunchArgument('robot', default_value='ffsr_default',
                              description='robot preset or YAML path for the URDF (the '
                              "scenario's robot)"),
        *(Node(package='ffsr_nodes', executable=name, name=name, parameters=[params],
               output='screen', emulate_tty=True) for name in NODES),
        Node(package='tf2_ros', executable='static_transform_publisher', condition=rviz,
             arguments=[*JOINT_SPACE_IN_WORLD, 'world', 'joint_space']),
        Node(package='robot_state_publisher', executable='robot_state_publisher',
             condition=rviz, parameters=[{'robot_description': description}],
             remappings=[('joint_states', '/ffsr/joint_states')]),
        Node(package='rviz2', executable='rviz2', condition=rviz,
             arguments=['-d', os.path.join(share, 'rviz', 'ffsr.rviz')]),
    ])
