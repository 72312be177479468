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

"""The simulated rig: parameters, hydraulic axis variants, potentiometers; an axis's limits
from either kind of rig file (no rclpy)."""
from swingfree_ros.rig.hydraulics import AxisState, make_axis, MODELS
from swingfree_ros.rig.limits import axis_limits, AxisLimits, hard_limits
from swingfree_ros.rig.params import load_rig, RigLimits, RigParameterError, RigParams
from swingfree_ros.rig.sensors import Potentiometers

__all__ = ['axis_limits', 'AxisLimits', 'AxisState', 'hard_limits', 'load_rig', 'make_axis',
           'MODELS', 'Potentiometers', 'RigLimits', 'RigParameterError', 'RigParams']
