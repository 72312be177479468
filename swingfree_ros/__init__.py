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

Layout (the math never imports rclpy):
  shaping/      reference profiles, shapers, the method registry and the residual
                definition (paper section 3)
  analysis.py   residual sweeps and band widths
  params.py     the parameter schema (one table per configurable thing)
  rig/          simulated hydraulic axis, pendulum and potentiometers
  control.py    closed-loop position controller (paper Fig. 12)
  simulation.py offline closed loop; metrics.py move metrics from time series
  bags/         rosbag2 recording, repair, reading, comparison
  nodes/        thin rclpy wrappers (shaper, axis sim, controller, recorder)
  cli/          the `swingfree` command
"""
