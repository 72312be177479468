# Copyright 2026 swingfree_ros developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Start the swingfree_ros graph on a ROS 2 Jazzy install (needs launch and launch_ros).

    ros2 launch swingfree_ros swingfree_launch.py
    ros2 launch swingfree_ros swingfree_launch.py params_file:=/path/my.yaml loopback:=false
    ros2 launch swingfree_ros swingfree_launch.py namespace:=/crane_a
    ros2 launch swingfree_ros swingfree_launch.py composed:=true

``namespace:=`` runs the whole rig under that namespace (every node's topics and
services are relative, so two rigs share a domain); the parameter file's node sections
are keyed ``/**/<node>`` so that they apply there too.

``composed:=true`` runs the three servo nodes in one ``servo_container`` process
(fewer wake-ups per servo period; a crash takes them together), the recorder apart.

``loopback:=true`` (default) keeps DDS on this machine exactly like `swingfree bringup`
(discovery range LOCALHOST, the package's Fast DDS loopback profile); pass
``loopback:=false`` when the nodes are spread over several computers on a LAN.
Machines without ros2 launch use `swingfree bringup`, which starts the same nodes
with the same parameter file.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction, SetEnvironmentVariable
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node, PushRosNamespace

PACKAGE = 'swingfree_ros'
# Console scripts of setup.py, installed to lib/swingfree_ros/; the same set as
# swingfree_ros.foundation.graph.GRAPH_NODES, which `swingfree bringup` starts
# (test_ros_infra_launch checks both).
NODES = ('axis_sim_node', 'controller_node', 'shaper_node', 'recorder_node')
# graph.COMPOSED_NODES: what servo_container runs in one process with composed:=true
COMPOSED = ('axis_sim_node', 'controller_node', 'shaper_node')
CONTAINER = 'servo_container'


def generate_launch_description():
    share = get_package_share_directory(PACKAGE)
    params_file = LaunchConfiguration('params_file')
    loopback = IfCondition(LaunchConfiguration('loopback'))
    composed = LaunchConfiguration('composed')
    actions = [
        DeclareLaunchArgument('params_file',
                              default_value=os.path.join(share, 'config', 'swingfree.yaml'),
                              description='ROS parameter file of every node'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='ROS namespace of the rig, e.g. /crane_a '
                                          '(empty: the root namespace)'),
        DeclareLaunchArgument('composed', default_value='false',
                              description='run the servo nodes in one servo_container process'),
        DeclareLaunchArgument('loopback', default_value='true',
                              description='keep all DDS traffic on 127.0.0.1 / shared memory'),
        SetEnvironmentVariable('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST', condition=loopback),
        SetEnvironmentVariable('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp', condition=loopback),
        SetEnvironmentVariable('FASTRTPS_DEFAULT_PROFILES_FILE',
                               os.path.join(share, 'config', 'fastdds_loopback.xml'),
                               condition=loopback),
    ]
    rig = [PushRosNamespace(LaunchConfiguration('namespace'))]
    for name in NODES:
        rig.append(Node(package=PACKAGE, executable=name, name=name, output='screen',
                        emulate_tty=True, parameters=[params_file],
                        condition=UnlessCondition(composed) if name in COMPOSED else None))
    # no name: it would rename every node of the container
    rig.append(Node(package=PACKAGE, executable=CONTAINER, output='screen', emulate_tty=True,
                    parameters=[params_file], condition=IfCondition(composed)))
    actions.append(GroupAction(rig))
    return LaunchDescription(actions)
