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

"""Servo-rate messages serialized once and patched per publication.

Building a ROS message in Python and converting it for every publication costs
several times more than publishing bytes (rclpy's ``Publisher.publish`` takes
serialized bytes as they are).  A :class:`Template` serializes the message once
with distinct marker values in the fields that change and finds their byte
offsets; a publication then writes the header stamp and those doubles in place.
The bytes are plain little-endian CDR as a publication of the message object puts
on the wire, written here from the message's own field list (:func:`serialized`): rclpy's
``serialize_message`` leaves uninitialised padding and trailing bytes that strict CDR
readers (the bag tools) refuse, and a bag library is not a node's dependency.
"""
import math
import struct

import numpy as np
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from swingfree_ros.foundation.graph import DEFAULT_JOINT

#: the whole-plan message is decimated to at most this many points.
MAX_PLAN_POINTS = 20000
_DOUBLE = struct.Struct('<d')
_STAMP = struct.Struct('<iI')
# CDR: 4 bytes of encapsulation header, then the message; a Header is its first field.
_STAMP_OFFSET = 4
_MARKER_SEC, _MARKER_NANOSEC = 0x5A5A5A5A, 0x3C3C3C3C


#: struct formats of the CDR primitives (rclpy's field type names).
_PRIMITIVES = {'double': 'd', 'float': 'f', 'int8': 'b', 'uint8': 'B', 'int16': 'h',
               'uint16': 'H', 'int32': 'i', 'uint32': 'I', 'int64': 'q', 'uint64': 'Q',
               'boolean': '?', 'octet': 'B'}
_PACKERS = {kind: struct.Struct('<' + code) for kind, code in _PRIMITIVES.items()}


def _element(kind):
    """(element type, fixed length or None) of 'sequence<T>', 'sequence<T, N>' (bounded:
    still a length on the wire) and 'T[N]'; (None, None) for a single value."""
    if kind.startswith('sequence<'):
        return kind[len('sequence<'):-1].split(',')[0].strip(), None
    if kind.endswith(']'):
        bracket = kind.index('[')
        return kind[:bracket], int(kind[bracket + 1:-1])
    return None, None


def _write(buffer, kind, value):
    """Append ``value`` of rclpy field type ``kind`` to ``buffer`` (after the 4-byte
    encapsulation header: alignment counts from its end)."""
    element, length = _element(kind)
    if element is not None:
        if length is None:
            _write(buffer, 'uint32', len(value))
        for item in value:
            _write(buffer, element, item)
    elif kind in _PACKERS:
        packer = _PACKERS[kind]
        if isinstance(value, bytes):        # rclpy holds an octet as one byte
            value = value[0]
        buffer.extend(bytes(-(len(buffer) - 4) % packer.size))
        buffer.extend(packer.pack(value))
    elif kind == 'string' or kind.startswith('string<'):
        text = value.encode() + b'\x00'
        _write(buffer, 'uint32', len(text))
        buffer.extend(text)
    elif '/' in kind:
        _write_fields(buffer, value)
    else:
        raise TypeError(f'no CDR writer for a field of type {kind}')


def _write_fields(buffer, message):
    """A nested message is its fields in order (no alignment of its own)."""
    for field, kind in message.get_fields_and_field_types().items():
        _write(buffer, kind, getattr(message, field))


def serialized(message) -> bytes:
    """The CDR bytes of an rclpy ``message``, as a publication sends them."""
    buffer = bytearray(b'\x00\x01\x00\x00')      # encapsulation: CDR, little endian
    _write_fields(buffer, message)
    return bytes(buffer)


def _aligned(offset, size):
    return offset + (-offset) % size


def _point_layout(start):
    """Where the fields of a one-joint JointTrajectoryPoint starting at ``start`` lie (CDR
    offsets from the origin, after the encapsulation header): (the three sequence
    lengths, the three doubles, the effort length, sec, nanosec, the end)."""
    lengths, doubles = [], []
    offset = start
    for _ in range(3):                          # positions, velocities, accelerations
        offset = _aligned(offset, 4)
        lengths.append(offset)
        offset = _aligned(offset + 4, 8)
        doubles.append(offset)
        offset += 8
    effort = _aligned(offset, 4)                # an empty sequence: its length only
    return lengths, doubles, effort, effort + 4, effort + 8, effort + 12


def trajectory_bytes(joint, times, positions, velocities, accelerations) -> bytes:
    """A JointTrajectory of one joint (stamp 0) as CDR bytes, written field by field.

    The layout is that of :func:`serialized` (the bytes are the same): a point's fields
    lie where the alignment rules put them, and from the second point on every point
    has the same layout, so all are written at once with numpy (building thousands of
    message objects costs tens of ms per thousand points, far beyond a stop's planning
    lead).
    """
    name = joint.encode() + b'\x00'
    names_at = _aligned(8 + 4 + 1, 4)       # after the stamp and frame_id '' (its null)
    count_at = _aligned(names_at + 8 + len(name), 4)
    count = len(times)
    first = _point_layout(count_at + 4)
    rest = _point_layout(first[-1])
    size = rest[-1] - first[-1]
    end = first[-1] + (count - 1) * size if count else count_at + 4
    buffer = np.zeros(4 + end, dtype=np.uint8)
    buffer[1] = 1                           # encapsulation: CDR, little endian

    def put(offsets, values, dtype):
        raw = np.ascontiguousarray(values, dtype=dtype).view(np.uint8)
        width = np.dtype(dtype).itemsize
        buffer[4 + np.asarray(offsets)[:, None] + np.arange(width)] = \
            raw.reshape(len(offsets), width)
    put([8, names_at, names_at + 4, count_at], [1, 1, len(name), count], '<u4')
    buffer[4 + names_at + 8:4 + names_at + 8 + len(name)] = np.frombuffer(name, np.uint8)
    index = np.arange(count)

    def each(first_offset, rest_offset):
        return np.where(index == 0, first_offset, rest_offset + (index - 1) * size)
    for field, values in enumerate((positions, velocities, accelerations)):
        put(each(first[0][field], rest[0][field]), np.ones(count), '<u4')
        put(each(first[1][field], rest[1][field]), values, '<f8')
    sec, nanosec = np.divmod(np.rint(np.asarray(times, dtype=float) * 1e9).astype(np.int64),
                             1_000_000_000)
    put(each(first[3], rest[3]), sec, '<i4')
    put(each(first[4], rest[4]), nanosec, '<u4')
    return buffer.tobytes()


def plan_message(prepared, joint=DEFAULT_JOINT):
    """The whole trajectory (decimated to MAX_PLAN_POINTS) as serialized JointTrajectory
    bytes of ``joint``, stamp 0 (set at publication); runs in the planning worker."""
    sampled = prepared.sampled
    count = len(sampled.positions)
    stride = max(1, math.ceil(count / MAX_PLAN_POINTS))
    index = list(range(0, count, stride)) + ([count - 1] if (count - 1) % stride else [])
    return trajectory_bytes(joint,
                            [min(i / sampled.rate_hz, sampled.duration) for i in index],
                            [sampled.positions[i] for i in index],
                            [sampled.velocities[i] for i in index],
                            [sampled.accelerations[i] for i in index])


def dense_message(joint, dense) -> bytes:
    """A servo.trajectory_output Dense as serialized JointTrajectory bytes of ``joint``,
    stamped with its start."""
    seconds = math.floor(dense.stamp)
    return stamped(trajectory_bytes(joint, dense.times, dense.positions, dense.velocities,
                                    dense.accelerations),
                   seconds * 1_000_000_000 + round((dense.stamp - seconds) * 1e9))


def stamped(message, stamp_ns) -> bytes:
    """Serialized ``message`` bytes (a stamped message) with the header stamp ``stamp_ns``."""
    buffer = bytearray(message)
    _STAMP.pack_into(buffer, _STAMP_OFFSET, *divmod(int(stamp_ns), 1_000_000_000))
    return bytes(buffer)


def _marker(index):
    """A double that no real field holds (and whose bytes occur nowhere else)."""
    return -1.2345678901234567e-300 * (index + 3)


class Template:
    """A message whose stamp (if stamped) and chosen float64 fields change per publication.

    ``build(markers)`` returns the message with ``markers[i]`` in the i-th changing
    field (a list of doubles).  ``bytes_for(stamp_ns, values)`` gives the serialized
    message with the values in place.
    """

    def __init__(self, build, count, stamped=True):
        markers = [_marker(i) for i in range(count)]
        message = build(markers)
        if stamped:
            message.header.stamp.sec = _MARKER_SEC
            message.header.stamp.nanosec = _MARKER_NANOSEC
        self._buffer = bytearray(serialized(message))
        if stamped and _STAMP.unpack_from(self._buffer, _STAMP_OFFSET) != (
                _MARKER_SEC, _MARKER_NANOSEC):
            raise ValueError('the message does not start with a header stamp')
        self._stamped = stamped
        self._offsets = []
        for value in markers:
            pattern = _DOUBLE.pack(value)
            offset = self._buffer.find(pattern)
            if offset < 0 or self._buffer.find(pattern, offset + 1) >= 0:
                raise ValueError('a changing field is not a unique float64 of the message')
            self._offsets.append(offset)

    def bytes_for(self, stamp_ns, values):
        """The serialized message stamped ``stamp_ns`` (ns) with ``values`` in place."""
        buffer = self._buffer
        if self._stamped:
            _STAMP.pack_into(buffer, _STAMP_OFFSET, *divmod(int(stamp_ns), 1_000_000_000))
        pack = _DOUBLE.pack_into
        for offset, value in zip(self._offsets, values):
            pack(buffer, offset, value)
        return bytes(buffer)


def setpoint_template(joint=DEFAULT_JOINT) -> Template:
    """The setpoint stream's message: one point of the link ``joint`` (position, velocity,
    acceleration), stamped."""
    def build(markers):
        point = JointTrajectoryPoint(positions=[markers[0]], velocities=[markers[1]],
                                     accelerations=[markers[2]])
        return JointTrajectory(joint_names=[joint], points=[point])
    return Template(build, 3)


def command_template() -> Template:
    """The forward command of a position controller: ``Float64MultiArray`` ``[position]``
    (the ros2_controllers forward_command_controller's message; no stamp)."""
    return Template(lambda markers: Float64MultiArray(data=[markers[0]]), 1, stamped=False)
