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

"""swingfree_ros: swing-free transport of suspended loads with a hydraulic link.

One folder per layer, lowest first; a module imports only from its own layer or below
(docs/architecture.md, test/test_layers.py), and nothing below ``ros/`` imports rclpy:

  foundation/  physics, parameter schema, graph names, paths, timing, scheduling, signals
  shaping/     reference profiles, shapers, the method registry, the residual definition
  estimation/  residual sweeps, move metrics, swing identification, method comparison
  rig/         the simulated hydraulic axis, pendulum and potentiometers; axis limits
  servo/       shaper, controller and simulated-axis cores; offline closed loop; workers
  bags/        rosbag2 recording, integrity, repair, reading, comparison
  ros/         the nodes, the DDS environment, the launcher, the live client
  frontends/   the `swingfree` command, benchmarks and reports
"""
