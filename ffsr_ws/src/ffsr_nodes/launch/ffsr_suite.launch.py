"""The ffsr suite: obstacle input, map server, planner and free-floating simulator.

    ros2 launch ffsr_nodes ffsr_suite.launch.py
    ros2 launch ffsr_nodes ffsr_suite.launch.py params_file:=/path/to/params.yaml

Each node is its own process (the executables ``ros2 run ffsr_nodes <name>`` starts),
with the parameters of ``params_file`` (default: the installed config/ffsr_params.yaml).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

NODES = ('obstacle_input', 'map_server', 'planner', 'simulator')


def generate_launch_description():
    default_params = os.path.join(get_package_share_directory('ffsr_nodes'), 'config',
                                  'ffsr_params.yaml')
    params = LaunchConfiguration('params_file')
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=default_params,
                              description='YAML parameter file of the four nodes'),
        *(Node(package='ffsr_nodes', executable=name, name=name, parameters=[params],
               output='screen', emulate_tty=True) for name in NODES),
    ])
