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

"""The one check of a ``joint_states`` reading (the potentiometers) before a loop uses it.

The controller needs the link alone (a rig without a swing sensor still closes its
position loop); the shaper needs the swing too.  A reading is refused when a joint is
missing, the positions do not match the joints, a position is not finite or outside
what the sensor can report, or the link jumped farther than the rig moves (a glitch:
control.JumpFilter).  The reasons are the words the nodes count in their diagnostics.
"""
import math

#: the link potentiometer reads up to this share of the stroke past either end stop (its
#: travel is longer than the cylinder's); farther is a broken wire or a wrong scale.
SENSOR_MARGIN = 0.1
#: the swing potentiometer's range (rad either side of hanging straight down).
SWING_RANGE_RAD = math.pi


class BadMeasurement(ValueError):
    """A reading refused; the message is the reason."""


def read_joint_states(names, positions, hard, jumps, now, stamp, with_swing=False):
    """(link m, swing rad or None, jumped) of a reading received at ``now``, stamped ``stamp``.

    ``hard``: the axis's hard limits (rig.limits.hard_limits); ``jumps``: the loop's
    control.JumpFilter, which takes the link reading.  ``jumped``: the link was accepted
    at a new place (confirmed by several readings), so a loop holds it instead of
    chasing anything.  Raises BadMeasurement.
    """
    if 'link' not in names or (with_swing and 'swing' not in names):
        raise BadMeasurement(f'joints {list(names)} lack link and swing' if with_swing
                             else f'no joint link in {list(names)}')
    if len(positions) != len(names):
        raise BadMeasurement('positions do not match the joints')
    link = positions[names.index('link')]
    margin = SENSOR_MARGIN * (hard.max_position - hard.min_position)
    link_in_range = hard.min_position - margin <= link <= hard.max_position + margin
    swing = None
    if with_swing:
        swing = positions[names.index('swing')]
        if not (math.isfinite(link) and math.isfinite(swing)):
            raise BadMeasurement('a position is not finite')
        if not link_in_range or abs(swing) > SWING_RANGE_RAD:
            raise BadMeasurement('a position is outside the sensor range')
    elif not (math.isfinite(link) and link_in_range):
        raise BadMeasurement('link position not finite or outside the sensor range')
    taken, jumped = jumps.accept(link, now, stamp)
    if not taken:
        raise BadMeasurement('link jumped farther than the rig moves')
    return link, swing, jumped
