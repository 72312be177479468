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

"""The joint_states check the controller and the shaper share: what each needs, and the
reasons a reading is refused (the controller's are in test_controller_core)."""
import math

import pytest

from swingfree_ros.rig import RigParams
from swingfree_ros.rig.limits import hard_limits
from swingfree_ros.servo.control import JumpFilter
from swingfree_ros.servo.measurement import BadMeasurement, read_joint_states

HARD = hard_limits(RigParams.default())


def read(names, positions, jumps=None, now=0.0, with_swing=True):
    jumps = JumpFilter(HARD.max_velocity) if jumps is None else jumps
    return read_joint_states(names, positions, HARD, jumps, now, now, with_swing=with_swing)


def test_a_good_reading_gives_link_and_swing():
    assert read(['swing', 'link'], [0.1, 0.2]) == (0.2, 0.1, False)
    assert read(['link', 'swing'], [0.2, math.nan], with_swing=False) == (0.2, None, False)


@pytest.mark.parametrize('names, positions, reason', [
    (['arm', 'swing'], [0.2, 0.0], "joints ['arm', 'swing'] lack link and swing"),
    (['link'], [0.2], "joints ['link'] lack link and swing"),
    (['link', 'swing'], [0.2], 'positions do not match the joints'),
    (['link', 'swing'], [math.inf, 0.0], 'a position is not finite'),
    (['link', 'swing'], [0.2, math.nan], 'a position is not finite'),
    (['link', 'swing'], [-5.0, 0.0], 'a position is outside the sensor range'),
    (['link', 'swing'], [0.2, 10.0], 'a position is outside the sensor range'),
])
def test_the_shaper_needs_both_joints_in_range(names, positions, reason):
    with pytest.raises(BadMeasurement) as refused:
        read(names, positions)
    assert str(refused.value) == reason


def test_the_sensor_range_is_the_stroke_and_a_tenth_of_it_past_each_end():
    assert read(['link', 'swing'], [0.659, -math.pi])[0] == 0.659
    with pytest.raises(BadMeasurement):
        read(['link', 'swing'], [0.661, 0.0])


def test_a_link_jump_is_refused_by_the_loop_s_filter():
    jumps = JumpFilter(HARD.max_velocity)
    read(['link', 'swing'], [0.2, 0.0], jumps)
    with pytest.raises(BadMeasurement, match='link jumped farther than the rig moves'):
        read(['link', 'swing'], [0.3, 0.0], jumps, now=0.004)
    assert read(['link', 'swing'], [0.201, 0.0], jumps, now=0.008)[0] == 0.201
