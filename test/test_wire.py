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

"""The preserialized messages: each servo-rate message and the whole-plan JointTrajectory
written field by field are byte for byte what rosbags' CDR serializer writes, and what
rclpy reads back."""
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from swingfree_ros.bags.common import jazzy_typestore
from swingfree_ros.ros.nodes.wire import command_template, dense_message, serialized, \
    Template, trajectory_bytes
from swingfree_ros.servo.trajectory_output import Dense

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


def _type_name(message):
    package, _, _ = type(message).__module__.partition('.')
    return f'{package}/msg/{type(message).__name__}'


#: the messages the nodes publish from templates (and one with a byte and strings).
SERVO_MESSAGES = [
    JointState(name=['link', 'swing'], position=[0.25, -0.01]),
    JointState(name=['link', 'swing', 'spool'], position=[0.2, 0.1, 0.3],
               velocity=[1.0, 2.0, 3.0]),
    FluidPressure(fluid_pressure=1.5e7, variance=0.0),
    Float64MultiArray(data=[0.125]),
    JointTrajectory(joint_names=['link'], points=[JointTrajectoryPoint(
        positions=[0.3], velocities=[0.1], accelerations=[-0.2])]),
    DiagnosticStatus(level=DiagnosticStatus.WARN, name='shaper', message='moving',
                     values=[KeyValue(key='moves', value='3')]),
]


@pytest.mark.parametrize('message', SERVO_MESSAGES, ids=_type_name)
def test_a_message_is_serialized_as_rosbags_and_rclpy_read_it(message):
    if hasattr(message, 'header'):
        message.header.stamp.sec, message.header.stamp.nanosec = 12, 345
    written = serialized(message)
    typestore = jazzy_typestore()
    read = typestore.deserialize_cdr(written, _type_name(message))     # strict: exact size
    assert bytes(typestore.serialize_cdr(read, _type_name(message))) == written
    assert deserialize_message(written, type(message)) == message


class _WideText:
    """A message with a field type the servo messages never have."""

    text = 'ü'

    @staticmethod
    def get_fields_and_field_types():
        return {'text': 'wstring'}


def test_a_field_type_without_a_writer_is_named():
    with pytest.raises(TypeError, match='wstring'):
        serialized(_WideText())


def test_a_template_puts_the_stamp_and_the_values_in_place():
    template = Template(lambda markers: JointState(name=['link', 'swing'], position=markers),
                        2)
    first = deserialize_message(template.bytes_for(1_500_000_000, [0.1, 0.2]), JointState)
    second = deserialize_message(template.bytes_for(2_000_000_001, [-0.3, 0.4]), JointState)
    assert (first.header.stamp.sec, first.header.stamp.nanosec) == (1, 500_000_000)
    assert list(first.position) == [0.1, 0.2]
    assert (second.header.stamp.sec, second.header.stamp.nanosec) == (2, 1)
    assert list(second.position) == [-0.3, 0.4] and list(second.name) == ['link', 'swing']


def test_the_forward_command_and_a_dense_trajectory_read_back():
    command = command_template()
    assert list(deserialize_message(command.bytes_for(0, [0.3125]), Float64MultiArray).data) \
        == [0.3125]
    times = np.array([0.0, 0.004, 0.01])
    dense = Dense('trajectory', 1_700_000_000.25, times, np.array([0.1, 0.2, 0.3]),
                  np.array([1.0, 2.0, 0.0]), np.array([-1.0, 0.5, 0.0]))
    message = deserialize_message(dense_message('boom_slide', dense), JointTrajectory)
    stamp = message.header.stamp
    assert (stamp.sec, stamp.nanosec) == (1_700_000_000, 250_000_000)
    assert list(message.joint_names) == ['boom_slide']
    assert [p.time_from_start.nanosec for p in message.points] == [0, 4_000_000, 10_000_000]
    assert [(p.positions[0], p.velocities[0], p.accelerations[0]) for p in message.points] \
        == list(zip([0.1, 0.2, 0.3], [1.0, 2.0, 0.0], [-1.0, 0.5, 0.0]))
