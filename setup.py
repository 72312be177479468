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

"""ament_python package definition of swingfree_ros.

The ROS wheels are deliberately not in install_requires: on a real Jazzy
install rclpy and the message packages come from apt.  The pip route for a
plain Python machine is requirements.txt + the Makefile.
"""
from glob import glob

from setuptools import find_packages, setup

package_name = 'swingfree_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.xml')),
        ('share/' + package_name + '/launch', glob('launch/*.py')),
    ],
    install_requires=['setuptools', 'numpy', 'scipy', 'pyyaml'],
    # `swingfree compare --jobs N / --scheduler ADDRESS` share bags among Dask workers.
    extras_require={'fleet': ['dask[distributed]']},
    zip_safe=True,
    maintainer='swingfree_ros developers',
    maintainer_email='swingfree-ros@users.noreply.github.com',
    description='Swing-free transport of suspended loads with a hydraulic link (ROS 2 Jazzy).',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'swingfree = swingfree_ros.frontends.cli.main:main',
            'shaper_node = swingfree_ros.ros.nodes.shaper_node:main',
            'axis_sim_node = swingfree_ros.ros.nodes.axis_sim_node:main',
            'controller_node = swingfree_ros.ros.nodes.controller_node:main',
            'recorder_node = swingfree_ros.ros.nodes.recorder_node:main',
            'servo_container = swingfree_ros.ros.nodes.servo_container:main',
        ],
    },
)
