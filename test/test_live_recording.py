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

"""The live Recorder without DDS: messages handed to its callbacks as a spin thread would.

A stand-in client records which subscriptions the Recorder makes on its node and hands
it setpoints as ShaperClient's listener does; the tests check what is subscribed, what a
recording holds, what is rejected, and the waits on the streams' stamps.
"""
import math

from builtin_interfaces.msg import Time
import numpy as np
import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, Header

from swingfree_ros.foundation import graph
from swingfree_ros.ros.live.recording import FIELDS, Recorder


class Node:
    def __init__(self):
        self.callbacks = {}

    def create_subscription(self, message_type, topic, callback, qos):
        self.callbacks[topic] = (message_type, callback)


class Client:
    """What a Recorder uses of a ShaperClient."""

    def __init__(self, namespace='/', joints=graph.Joints()):
        self.namespace = namespace
        self.joints = joints
        self.node = Node()
        self.setpoint_listeners = []
        self.clock = 100.0

    def now(self):
        return self.clock

    def add_setpoint_listener(self, callback):
        self.setpoint_listeners.append(callback)

    def wait_for(self, condition, timeout, what):
        if not condition():
            raise TimeoutError(what)

    def setpoint(self, t, position, velocity=0.0, acceleration=0.0):
        for listener in self.setpoint_listeners:
            listener(t, (position, velocity, acceleration))

    def deliver(self, role, msg):
        self.node.callbacks[graph.recorded_topics(self.namespace)[role][0]][1](msg)


def _joints(t, link, swing, velocities=None, spool=None, names=('link', 'swing')):
    names, positions = list(names), [link, swing]
    if spool is not None:
        names.append('spool')
        positions.append(spool)
    sec = int(math.floor(t))
    return JointState(header=Header(stamp=Time(sec=sec, nanosec=round((t - sec) * 1e9))),
                      name=names, position=positions, velocity=velocities or [])


def test_only_the_recorded_streams_are_subscribed_and_the_setpoint_comes_from_the_client():
    client = Client('/crane_a')
    Recorder(client, ('joint_states', 'setpoint'))
    topics = graph.recorded_topics('/crane_a')
    assert set(client.node.callbacks) == {topics['joint_states'][0]}
    assert client.node.callbacks[topics['joint_states'][0]][0] is JointState
    assert len(client.setpoint_listeners) == 1
    other = Client()
    Recorder(other, ('true_state', 'valve_command'))
    assert len(other.node.callbacks) == 2 and other.setpoint_listeners == []


def test_a_recording_holds_every_sample_between_start_and_take_as_arrays():
    client = Client()
    recorder = Recorder(client)
    client.deliver('joint_states', _joints(1.0, 0.1, 0.01))     # before the recording
    assert recorder.latest['joint_states'] == pytest.approx((1.0, 0.1, 0.01))
    recorder.start()
    client.deliver('joint_states', _joints(1.5, 0.2, 0.02))
    client.deliver('joint_states', _joints(2.25, 0.3, 0.03))
    client.deliver('true_state', _joints(2.0, 0.2, 0.02, [0.5, 0.05, 0.0], spool=0.4))
    client.setpoint(2.0, 0.25, 0.1, 1.0)
    client.clock = 7.5
    client.deliver('valve_command', Float64MultiArray(data=[0.3]))
    recording = recorder.take()
    assert set(recording) == set(FIELDS)
    js = recording['joint_states']
    assert js['t'] == pytest.approx([1.5, 2.25])
    assert js['link'] == pytest.approx([0.2, 0.3]) and js['swing'] == pytest.approx([0.02, 0.03])
    truth = recording['true_state']
    assert [truth[f][0] for f in FIELDS['true_state']] == pytest.approx(
        [0.2, 0.02, 0.5, 0.05, 0.4])
    assert recording['setpoint']['acceleration'] == pytest.approx([1.0])
    assert recording['valve_command']['t'] == pytest.approx([7.5])     # receipt time
    assert recording['valve_command']['u'] == pytest.approx([0.3])
    client.deliver('joint_states', _joints(3.0, 0.4, 0.04))     # after take: not stored
    assert recorder.take() == {}


def test_an_empty_recording_has_empty_series_of_every_field():
    recorder = Recorder(Client(), ('true_state',))
    recorder.start()
    truth = recorder.take()['true_state']
    assert set(truth) == {'t', *FIELDS['true_state']}
    assert all(series.shape == (0,) for series in truth.values())


@pytest.mark.parametrize('role,msg', [
    ('joint_states', JointState(name=['link'], position=[0.1])),
    ('joint_states', JointState(name=['link', 'swing'], position=[0.1])),
    ('joint_states', _joints(1.0, float('nan'), 0.0)),
    ('true_state', _joints(1.0, 0.1, 0.0, [0.0, 0.0, 0.0], spool=None)),
    ('true_state', _joints(1.0, 0.1, 0.0, [0.0], spool=0.4)),
    ('valve_command', Float64MultiArray(data=[0.1, 0.2])),
    ('valve_command', Float64MultiArray(data=[float('inf')])),
])
def test_a_malformed_message_is_counted_and_never_stored(role, msg):
    client = Client()
    recorder = Recorder(client)
    recorder.start()
    client.deliver(role, msg)
    assert recorder.rejected == {role: 1}
    assert role not in recorder.latest
    assert recorder.take()[role]['t'].size == 0


def test_unknown_topics_are_refused():
    with pytest.raises(ValueError, match="unknown topics \\['move'\\]"):
        Recorder(Client(), ('setpoint', 'move'))


def test_the_waits_follow_the_stamped_streams():
    client = Client()
    recorder = Recorder(client, ('joint_states', 'setpoint', 'valve_command'))
    with pytest.raises(TimeoutError, match='joint_states, setpoint, valve_command'):
        recorder.wait_for_streams()
    client.setpoint(5.0, 0.2)
    client.deliver('joint_states', _joints(4.9, 0.2, 0.0))
    client.clock = 1.0               # the command's receipt time does not count
    client.deliver('valve_command', Float64MultiArray(data=[0.0]))
    recorder.wait_for_streams()
    with pytest.raises(TimeoutError):
        recorder.wait_recorded_until(5.0, 1.0)
    client.deliver('joint_states', _joints(5.0, 0.2, 0.0))
    recorder.wait_recorded_until(5.0, 1.0)


def test_joint_states_are_read_under_the_rig_s_joint_names_the_truth_under_the_model_s():
    client = Client(joints=graph.Joints('boom_slide', 'rope_angle'))
    recorder = Recorder(client)
    recorder.start()
    client.deliver('joint_states', _joints(1.0, 0.2, 0.01, names=('rope_angle', 'boom_slide')))
    client.deliver('joint_states', _joints(1.5, 0.3, 0.02))         # link/swing: not this rig
    client.deliver('true_state', _joints(1.0, 0.2, 0.01, [0.5, 0.05, 0.0], spool=0.4))
    recording = recorder.take()
    assert recording['joint_states']['link'].tolist() == [0.01]
    assert recording['joint_states']['swing'].tolist() == [0.2]
    assert recorder.rejected['joint_states'] == 1
    assert recording['true_state']['link'].tolist() == [0.2]


def test_a_rig_without_a_swing_sensor_records_the_link_and_a_swing_not_measured():
    client = Client(joints=graph.Joints('boom_slide', ''))
    recorder = Recorder(client)
    recorder.start()
    stamp = Header(stamp=Time(sec=1))
    client.deliver('joint_states', JointState(header=stamp, name=['boom_slide'],
                                              position=[0.25]))
    client.deliver('joint_states', JointState(header=stamp, name=['rope_angle'],
                                              position=[0.01]))   # no link
    recording = recorder.take()
    assert recording['joint_states']['link'].tolist() == [0.25]
    assert np.isnan(recording['joint_states']['swing']).all()
    assert recorder.rejected['joint_states'] == 1
