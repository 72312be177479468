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

"""Driving the live ROS graph from Python (rclpy, but not a node).

``client`` talks to a running graph (move requests and the rig's answers: ``status``
keeps what its nodes report, ``spinning`` runs the client's node in its own thread);
``recording`` records its servo-rate streams; ``scenarios`` scripts moves, goals, an
operator and the identification on a client and a recorder; ``faults`` makes node
faults (``restarts`` kills and starts the nodes again); ``demo`` (its tables in
``demo_tables``) and ``record_test_data`` start the graph through
swingfree_ros.ros.launcher and run scripted sessions on it.  The demo, the
benchmarks and the end-to-end tests all use these, so they drive the graph in one way.
"""
