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

"""Recordings of one rig's servo-rate streams, taken on a live client's node.

A :class:`Recorder` (a ShaperClient's ``recorder``, made before its node spins)
subscribes, on the client's node, to the streams it records
(each servo-rate subscription costs this process CPU, so only those), keeps the latest
sample of each and, between :meth:`Recorder.start` and :meth:`Recorder.take`, every
sample.  The setpoint comes from the client's own subscription, so it is never
subscribed twice.  A recording is topic -> {'t': array, field: array, ...} in seconds
and SI units, what swingfree_ros.estimation.metrics aligns and measures.

Every callback checks what it is given: a malformed message is counted in ``rejected``
and never stops the client's spin thread.
"""
import collections
import math
import threading

import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from swingfree_ros.foundation import graph
from swingfree_ros.ros.nodes.qos import STREAM_QOS

#: Recorded fields per topic; every series also has 't' (s, header stamp or receipt time).
FIELDS = {
    'joint_states': ('link', 'swing'),
    'true_state': ('link', 'swing', 'link_velocity', 'swing_velocity', 'spool'),
    'setpoint': ('position', 'velocity', 'acceleration'),
    'valve_command': ('u',),
}
#: The streams whose 't' is the sender's header stamp on the nodes' clock.
STAMPED = ('joint_states', 'setpoint')


def header_stamp(msg) -> float:
    """A message's header stamp in seconds."""
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def joint_values(msg, with_velocity, extra=(), joints=graph.Joints()):
    """(link, swing[, their velocities], positions of the ``extra`` joints) of a JointState
    whose link and swing are called as ``joints`` says, or None if it lacks them.  On a rig
    without a swing sensor (``joints.swing`` empty) the swing is NaN: not measured."""
    names = list(msg.name)
    wanted = [name for name in (joints.link, joints.swing) if name]
    if not {*wanted, *extra} <= set(names) or len(msg.position) != len(names):
        return None
    if with_velocity and len(msg.velocity) != len(names):
        return None
    link = names.index(joints.link)
    swing = names.index(joints.swing) if joints.swing else None
    values = [msg.position[link], math.nan if swing is None else msg.position[swing]]
    if with_velocity:
        values += [msg.velocity[link], math.nan if swing is None else msg.velocity[swing]]
    return values + [msg.position[names.index(joint)] for joint in extra]


def _joint_states(msg, now, joints):
    return header_stamp(msg), joint_values(msg, False, joints=joints)


def _true_state(msg, now, joints):
    """The simulated axis's truth: under the model's own names, whatever the sensors'."""
    return header_stamp(msg), joint_values(msg, True, ('spool',))


def _valve_command(msg, now, joints):
    """Stamped on receipt: the command carries no header."""
    return now(), tuple(msg.data[:1]) if len(msg.data) == 1 else None


#: Topic -> (message type, (msg, now, joints) -> (t, values or None)) of the streams a Recorder
#: subscribes to itself.
_SUBSCRIBED = {
    'joint_states': (JointState, _joint_states),
    'true_state': (JointState, _true_state),
    'valve_command': (Float64MultiArray, _valve_command),
}


def valid_sample(t, values, not_measured=()) -> bool:
    """A sample with every value (and its time) present and finite, but for the values at
    the indices ``not_measured`` (NaN there: a swing that no sensor measures)."""
    return values is not None and bool(np.isfinite(t)) and all(
        np.isfinite(value) for index, value in enumerate(values) if index not in not_measured)


class Recorder:
    """The streams ``topics`` (keys of FIELDS) of ``client``'s rig: their latest samples
    (``latest``: topic -> (t, *values)) and, while a recording runs, all of them."""

    def __init__(self, client, topics=tuple(FIELDS)):
        unknown = set(topics) - set(FIELDS)
        if unknown:
            raise ValueError(f'record: unknown topics {sorted(unknown)}, allowed {list(FIELDS)}')
        self.client = client
        self.topics = frozenset(topics)
        self.latest = {}
        self.rejected = collections.Counter()
        self._lock = threading.Lock()
        self._buffers = None
        names = graph.recorded_topics(client.namespace)
        for topic in self.topics & set(_SUBSCRIBED):
            message_type, sample = _SUBSCRIBED[topic]
            client.node.create_subscription(
                message_type, names[topic][0],
                lambda msg, topic=topic, sample=sample: self._store(
                    topic, *sample(msg, client.now, client.joints)),
                STREAM_QOS)
        if 'setpoint' in self.topics:
            client.add_setpoint_listener(lambda t, values: self._keep('setpoint', t, values))

    def _store(self, topic, t, values):
        no_swing_sensor = topic == 'joint_states' and not self.client.joints.swing
        if not valid_sample(t, values, (1,) if no_swing_sensor else ()):
            self.rejected[topic] += 1
            return
        self._keep(topic, t, values)

    def _keep(self, topic, t, values):
        with self._lock:
            self.latest[topic] = (t, *values)
            if self._buffers is not None:
                self._buffers[topic].append((t, *values))

    def wait_for_streams(self, timeout: float = 30.0) -> None:
        """Block until every recorded stream has delivered a sample (a recording started
        before this may miss the start of a stream whose subscription still matches)."""
        self.client.wait_for(lambda: self.topics <= set(self.latest), timeout,
                             ', '.join(sorted(self.topics)))

    def wait_recorded_until(self, until: float, timeout: float) -> None:
        """Block until the recorded stamped streams (STAMPED) are past ``until`` (s, their
        stamps): a client that falls behind its subscriptions still records all of it."""
        streams = self.topics & set(STAMPED)

        def recorded():
            with self._lock:
                return all(self.latest[topic][0] >= until for topic in streams)
        self.client.wait_for(recorded, timeout, f'the streams up to {until:.3f} s')

    def start(self) -> None:
        """Start (or restart) storing every sample of the recorded streams."""
        with self._lock:
            self._buffers = {topic: [] for topic in self.topics}

    def take(self) -> dict:
        """Stop recording; topic -> {'t': array, field: array, ...} (seconds, SI units)."""
        with self._lock:
            buffers, self._buffers = self._buffers or {}, None
        out = {}
        for topic, rows in buffers.items():
            data = np.asarray(rows, dtype=float).reshape(-1, 1 + len(FIELDS[topic]))
            out[topic] = {'t': data[:, 0]}
            out[topic].update({field: data[:, i + 1] for i, field in enumerate(FIELDS[topic])})
        return out
