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

"""The preserialized messages: the whole-plan JointTrajectory written field by field is
byte for byte what rosbags' CDR serializer writes."""
import numpy as np
import pytest

from swingfree_ros.bags.common import jazzy_typestore
from swingfree_ros.ros.nodes.wire import trajectory_bytes

TYPE = 'trajectory_msgs/msg/JointTrajectory'


def _reference(joint, times, positions, velocities, accelerations):
    typestore = jazzy_typestore()
    types = typestore.types
    point, duration = types['trajectory_msgs/msg/JointTrajectoryPoint'], \
        types['builtin_interfaces/msg/Duration']
    points = [point(positions=np.array([p]), velocities=np.array([v]),
                    accelerations=np.array([a]), effort=np.zeros(0),
                    time_from_start=duration(*divmod(int(round(t * 1e9)), 1_000_000_000)))
              for t, p, v, a in zip(times, positions, velocities, accelerations)]
    header = types['std_msgs/msg/Header'](stamp=types['builtin_interfaces/msg/Time'](0, 0),
                                          frame_id='')
    return bytes(typestore.serialize_cdr(types[TYPE](header, [joint], points), TYPE))


@pytest.mark.parametrize('joint', ['l', 'li', 'lin', 'link', 'links', 'link_a', 'link_ab',
                                   'link_abc'])
@pytest.mark.parametrize('count', [0, 1, 2, 3, 1000])
def test_the_plan_message_is_what_the_cdr_serializer_writes(joint, count):
    rng = np.random.default_rng(count)
    times = np.sort(rng.uniform(0.0, 100.0, count))
    positions, velocities, accelerations = rng.normal(size=(3, count))
    written = trajectory_bytes(joint, times, positions, velocities, accelerations)
    assert written == _reference(joint, times, positions, velocities, accelerations)
    message = jazzy_typestore().deserialize_cdr(written, TYPE)
    assert [p.positions[0] for p in message.points] == list(positions)
