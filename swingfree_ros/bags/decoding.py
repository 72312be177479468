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

"""Recorded messages decoded a chunk at a time: numpy for the fixed layouts of the
servo-rate streams, the general CDR decoder for anything else.

The servo-rate messages of one topic all have the same shape (a ``JointState`` of the same
joints, a one-point ``JointTrajectory``, a ``Float64MultiArray`` of one value): the same
length and the same bytes everywhere but in their numbers.  :func:`learn_layout` finds that
layout on the first message of a topic with the bag's own CDR serializer (rosbags'): it
re-serializes the decoded message (the bytes must come back as recorded), then flips each
number in turn and sees which bytes change.  Every message of the chunk whose length is the
layout's and whose other bytes (encapsulation header, string and sequence lengths, names,
padding) are the layout's is then read with numpy, all at once; every other message is
decoded on its own by the general decoder into the same columns.  No CDR rule is written
here: the positions come from the serializer the bag's definitions give.

What a topic decodes to (:class:`TopicDecoder`, by message type):

- ``JointState``: ``stamp`` (s), ``position`` and ``velocity`` (N × joints, the first
  message's joints; another message's values are taken by joint name, NaN where missing);
- ``JointTrajectory``: ``stamp`` and the first point's first ``position``, ``velocity`` and
  ``acceleration`` (NaN where absent);
- ``Float64MultiArray``: ``data`` (N × the first message's length, NaN-padded);
- ``String``: ``text``.

With ``stamps_only`` a stamped type gives ``stamp`` alone: the header is a message's first
field, so its stamp lies at the same bytes whatever the rest of the message holds.
"""
import copy
import dataclasses
import struct

import numpy as np
from rosbags.interfaces import Nodetype
from rosbags.serde import SerdeError

from swingfree_ros.bags.mcap_index import rows_at

#: CDR primitive types read as numbers, and their numpy types (little-endian CDR).
NUMERIC = {'float64': '<f8', 'float32': '<f4', 'int8': 'i1', 'uint8': 'u1', 'int16': '<i2',
           'uint16': '<u2', 'int32': '<i4', 'uint32': '<u4', 'int64': '<i8', 'uint64': '<u8'}
STAMP_SEC, STAMP_NANOSEC = ('header', 'stamp', 'sec'), ('header', 'stamp', 'nanosec')
#: a message with more numbers than this is no servo-rate message: decoded one by one.
MAX_NUMBERS = 64
#: what damaged or foreign message bytes raise in rosbags' deserializer.
DECODE_ERRORS = (SerdeError, KeyError, ValueError, IndexError, TypeError, OverflowError,
                 EOFError, UnicodeDecodeError, struct.error)


@dataclasses.dataclass
class Layout:
    """The bytes of one message shape: what every message of that shape shares, and where
    its numbers lie (path in the message -> (byte offset, numpy type))."""

    template: np.ndarray      # the sample's bytes (uint8)
    constant: np.ndarray      # True where every message of the shape has the same byte
    fields: dict

    @property
    def size(self):
        return self.template.size

    def matches(self, rows):
        """Which rows (N × size bytes) have this shape."""
        return np.all(rows[:, self.constant] == self.template[self.constant], axis=1)

    def column(self, rows, path):
        offset, dtype = self.fields[path]
        width = np.dtype(dtype).itemsize
        return np.ascontiguousarray(rows[:, offset:offset + width]).view(dtype)[:, 0]


def learn_layout(typestore, msgtype, raw, paths=None):
    """The Layout of the shape of message ``raw``, or None when its bytes are not what the
    serializer writes for it or it holds more than MAX_NUMBERS numbers (then every message
    of the topic takes the general path).  With ``paths`` only those numbers are located
    (a prefix such as the header stamp, which lies at the same bytes in any message)."""
    try:
        message = typestore.deserialize_cdr(bytes(raw), msgtype)
        base = bytes(typestore.serialize_cdr(message, msgtype))
    except DECODE_ERRORS:
        return None
    if base != bytes(raw):
        return None
    message = copy.deepcopy(message)   # its arrays are read-only views of ``raw``
    template = np.frombuffer(base, dtype=np.uint8)
    constant = np.ones(template.size, dtype=bool)
    fields = {}
    numbers = [(path, dtype) for path, dtype in _numbers(typestore, msgtype, message, ())
               if paths is None or path in paths]
    if len(numbers) > MAX_NUMBERS:
        return None
    for path, dtype in numbers:
        value = _get(message, path)
        _set(message, path, _flipped(value, dtype))
        other = np.frombuffer(bytes(typestore.serialize_cdr(message, msgtype)), np.uint8)
        _set(message, path, value)
        if other.size != template.size:
            return None
        where = np.flatnonzero(other != template)
        width = np.dtype(dtype).itemsize
        if where.size != width or where[-1] - where[0] != width - 1:
            return None
        fields[path] = (int(where[0]), dtype)
        constant[where] = False
    return Layout(template, constant, fields)


def _numbers(typestore, msgtype, message, path):
    """(path, numpy type) of every number in ``message`` (of type ``msgtype``)."""
    for name, (nodetype, desc) in typestore.fielddefs[msgtype][1]:
        value = getattr(message, name)
        here = path + (name,)
        if nodetype == Nodetype.NAME:
            yield from _numbers(typestore, desc, value, here)
        elif nodetype == Nodetype.BASE and desc[0] in NUMERIC:
            yield here, NUMERIC[desc[0]]
        elif nodetype in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            (element, element_desc), _ = desc
            if element == Nodetype.BASE and element_desc[0] in NUMERIC:
                for i in range(len(value)):
                    yield here + (i,), NUMERIC[element_desc[0]]
            elif element == Nodetype.NAME:
                for i, item in enumerate(value):
                    yield from _numbers(typestore, element_desc, item, here + (i,))


def _get(message, path):
    for step in path:
        message = message[step] if isinstance(step, int) else getattr(message, step)
    return message


def _set(message, path, value):
    parent, last = _get(message, path[:-1]), path[-1]
    if isinstance(last, int):
        parent[last] = value
    else:
        setattr(parent, last, value.item() if isinstance(value, np.generic) else value)


def _flipped(value, dtype):
    """``value`` with every bit of its bytes inverted (so every byte of it changes)."""
    raw = np.array(value, dtype=dtype).tobytes()
    return np.frombuffer(bytes(b ^ 0xFF for b in raw), dtype=dtype)[0]


class _JointStates:
    """JointState: stamp, position and velocity by the first message's joint names."""

    def __init__(self, sample):
        self.names = list(sample.name)
        self.width = len(self.names)
        self.velocity_width = len(sample.velocity)

    def empty(self, count):
        return {'stamp': np.zeros(count), 'position': np.full((count, self.width), np.nan),
                'velocity': np.full((count, self.velocity_width), np.nan)}

    def from_layout(self, layout, rows, out, index):
        out['stamp'][index] = _stamps(layout, rows)
        for j in range(self.width):
            out['position'][index, j] = layout.column(rows, ('position', j))
        for j in range(self.velocity_width):
            out['velocity'][index, j] = layout.column(rows, ('velocity', j))

    def from_message(self, message, out, i):
        out['stamp'][i] = _stamp(message.header)
        where = {name: k for k, name in enumerate(message.name)}
        for j, name in enumerate(self.names):
            k = where.get(name)
            if k is not None and k < len(message.position):
                out['position'][i, j] = message.position[k]
            if k is not None and j < self.velocity_width and k < len(message.velocity):
                out['velocity'][i, j] = message.velocity[k]


class _Setpoints:
    """JointTrajectory: stamp and the first point's first position, velocity, acceleration."""

    FIELDS = ('positions', 'velocities', 'accelerations')
    NAMES = ('position', 'velocity', 'acceleration')

    def __init__(self, sample):
        self.names = list(sample.joint_names)

    def empty(self, count):
        return {'stamp': np.zeros(count), **{n: np.full(count, np.nan) for n in self.NAMES}}

    def from_layout(self, layout, rows, out, index):
        out['stamp'][index] = _stamps(layout, rows)
        for field, name in zip(self.FIELDS, self.NAMES):
            path = ('points', 0, field, 0)
            if path in layout.fields:
                out[name][index] = layout.column(rows, path)

    def from_message(self, message, out, i):
        out['stamp'][i] = _stamp(message.header)
        if message.points:
            point = message.points[0]
            for field, name in zip(self.FIELDS, self.NAMES):
                values = getattr(point, field)
                if len(values):
                    out[name][i] = values[0]


class _Arrays:
    """Float64MultiArray: the values, as many per message as the first message has."""

    def __init__(self, sample):
        self.width = len(sample.data)

    def empty(self, count):
        return {'data': np.full((count, self.width), np.nan)}

    def from_layout(self, layout, rows, out, index):
        for j in range(self.width):
            out['data'][index, j] = layout.column(rows, ('data', j))

    def from_message(self, message, out, i):
        values = np.asarray(message.data, dtype=float)[:self.width]
        out['data'][i, :values.size] = values


class _Texts:
    """String: the text (no fixed layout: decoded one by one)."""

    def __init__(self, sample):
        pass

    def empty(self, count):
        return {'text': [''] * count}

    def from_message(self, message, out, i):
        out['text'][i] = message.data


class _Stamps:
    """A stamped message's header stamp alone (stamps_only)."""

    def __init__(self, sample):
        pass

    def empty(self, count):
        return {'stamp': np.zeros(count)}

    def from_message(self, message, out, i):
        out['stamp'][i] = _stamp(message.header)


KINDS = {'sensor_msgs/msg/JointState': _JointStates,
         'trajectory_msgs/msg/JointTrajectory': _Setpoints,
         'std_msgs/msg/Float64MultiArray': _Arrays,
         'std_msgs/msg/String': _Texts}


def _stamp(header):
    return header.stamp.sec + header.stamp.nanosec * 1e-9


def _stamps(layout, rows):
    return layout.column(rows, STAMP_SEC) + layout.column(rows, STAMP_NANOSEC) * 1e-9


def decodable(msgtype):
    return msgtype in KINDS


class TopicDecoder:
    """Decodes the messages of one topic of one bag, learning its layout on the first."""

    def __init__(self, typestore, msgtype, stamps_only=False):
        if msgtype not in KINDS:
            raise ValueError(f'no decoder for messages of type {msgtype}')
        self.typestore = typestore
        self.msgtype = msgtype
        self.stamps_only = stamps_only
        self.kind = None
        self.layout = None
        self.general = 0      # messages decoded one by one so far

    def decode(self, buffer, starts, lengths):
        """Columns of the messages at ``starts``/``lengths`` (byte arrays) of ``buffer``."""
        count = len(starts)
        if self.kind is None:
            if not count:
                return {}
            self._learn(buffer[starts[0]:starts[0] + lengths[0]].tobytes())
        out = self.kind.empty(count)
        rest = np.arange(count)
        if self.layout is not None and count:
            rest = self._fast(buffer, starts, lengths, out)
        for i in rest:
            raw = buffer[starts[i]:starts[i] + lengths[i]].tobytes()
            self.kind.from_message(self.typestore.deserialize_cdr(raw, self.msgtype), out, i)
        self.general += len(rest)
        return out

    def _learn(self, raw):
        sample = self.typestore.deserialize_cdr(raw, self.msgtype)
        if self.stamps_only:
            self.kind = _Stamps(sample)
            layout = learn_layout(self.typestore, self.msgtype, raw,
                                  paths=(STAMP_SEC, STAMP_NANOSEC))
            self.layout = layout if layout and STAMP_SEC in layout.fields else None
        else:
            self.kind = KINDS[self.msgtype](sample)
            self.layout = learn_layout(self.typestore, self.msgtype, raw) \
                if hasattr(self.kind, 'from_layout') else None

    def _fast(self, buffer, starts, lengths, out):
        """Fill the rows that have the layout; returns the indices of the others."""
        layout = self.layout
        if self.stamps_only:   # the stamp's bytes are the same in messages of any length
            width = max(offset + np.dtype(dtype).itemsize
                        for path, (offset, dtype) in layout.fields.items()
                        if path in (STAMP_SEC, STAMP_NANOSEC))
            fits = lengths >= width
            rows = rows_at(buffer, starts[fits], width)
            same = np.all(rows[:, :4] == layout.template[:4], axis=1)
            index = np.flatnonzero(fits)[same]
            out['stamp'][index] = _stamps(layout, rows[same])
        else:
            fits = lengths == layout.size
            rows = rows_at(buffer, starts[fits], layout.size)
            same = layout.matches(rows)
            index = np.flatnonzero(fits)[same]
            self.kind.from_layout(layout, rows[same], out, index)
        done = np.zeros(len(starts), dtype=bool)
        done[index] = True
        return np.flatnonzero(~done)
