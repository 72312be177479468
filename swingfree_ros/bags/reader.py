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

"""Read a recording (a bag directory or one split file) into per-topic numpy arrays.

Every way a bag can be unreadable becomes one :class:`BagError` line that names
the bag and, where it helps, the fix (``swingfree bag repair``).  Before anything is
read, every storage file is checked (:mod:`swingfree_ros.bags.integrity`): a chunk or
summary whose CRC fails raises :class:`BagIntegrityError` naming the file and the
chunk, and ``Bag.integrity`` says whether the rest was verified or could not be.
Messages are decoded with the definitions the bag carries (rosbags' AnyReader),
falling back to the ROS 2 Jazzy typestore.  The graph's topics are found by their
role (swingfree_ros.foundation.graph.RECORDED) in the namespace the rig ran under, which the
bag's topic names show (``Bag.topics``).
"""
import json
import struct
import sys
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag2 import ReaderError
from rosbags.typesys import TypesysError

from swingfree_ros.bags.common import BagError, BagIntegrityError, bag_files, jazzy_typestore
from swingfree_ros.bags.formats import SUFFIXES
from swingfree_ros.bags.integrity import BagIntegrity, check_files
from swingfree_ros.foundation.graph import recorded_topics, TOPIC_JOINT_STATES

PROGRESS_MIN_MESSAGES = 50_000
# What damaged message bytes raise in rosbags' reader and deserializer.
_DECODE_ERRORS = (AnyReaderError, ReaderError, TypesysError, KeyError, ValueError, IndexError,
                  struct.error, OverflowError, EOFError)


def _stamp(header):
    return header.stamp.sec + header.stamp.nanosec * 1e-9


def _duration(value):
    return value.sec + value.nanosec * 1e-9


def _joint_state(msg):
    return (_stamp(msg.header), list(msg.name), np.asarray(msg.position, float),
            np.asarray(msg.velocity, float))


def _trajectory(msg):
    return (_stamp(msg.header), list(msg.joint_names),
            [(_duration(p.time_from_start), np.asarray(p.positions, float),
              np.asarray(p.velocities, float), np.asarray(p.accelerations, float))
             for p in msg.points])


DECODERS = {
    'sensor_msgs/msg/JointState': _joint_state,
    'trajectory_msgs/msg/JointTrajectory': _trajectory,
    'std_msgs/msg/Float64MultiArray': lambda msg: np.asarray(msg.data, float),
    'std_msgs/msg/String': lambda msg: msg.data,
}


@dataclass
class Move:
    """One move found in a bag: the shaper's move description and its plan."""

    info: dict
    start_time: float
    plan: dict = None
    end_time: float = None   # start of the next move or end of the recording

    @property
    def move_id(self):
        return self.info.get('move_id')


@dataclass
class Bag:
    """An opened recording: metadata and decoded series, read in one pass on demand."""

    path: Path
    reader: AnyReader
    counts: dict
    types: dict
    start_ns: int
    end_ns: int
    storage: str
    files: int
    progress: bool = None
    integrity: BagIntegrity = None   # the verdict on the storage files (open_bag)
    namespace: str = '/'             # the rig's namespace, from the topic names
    _decoded: dict = field(default=None, repr=False)

    @property
    def topics(self):
        """{role: topic name} of the graph's recorded topics in this bag's namespace."""
        return {role: name for role, (name, _) in recorded_topics(self.namespace).items()}

    def has(self, role):
        """True if the bag holds messages of the graph topic ``role`` (e.g. 'joint_states')."""
        return bool(self.counts.get(self.topics[role]))

    @property
    def duration_s(self):
        return max(0, self.end_ns - self.start_ns) * 1e-9

    @property
    def message_count(self):
        return sum(self.counts.values())

    def _decode(self, topics):
        """Decode the given topics (those not decoded yet) in one pass over the files."""
        if self._decoded is None:
            self._decoded = {}
        wanted = [c for c in self.reader.connections if c.msgtype in DECODERS
                  and c.topic in topics and c.topic not in self._decoded]
        if not wanted:
            return self._decoded
        total = sum(c.msgcount for c in wanted)
        out = {c.topic: ([], []) for c in wanted}
        show = self.progress if self.progress is not None else (
            sys.stderr.isatty() and total >= PROGRESS_MIN_MESSAGES)
        bar = _Progress(total, f'reading {self.path.name}') if show else None
        try:
            for i, (conn, timestamp, raw) in enumerate(self.reader.messages(connections=wanted)):
                times, values = out[conn.topic]
                times.append(timestamp)
                values.append(DECODERS[conn.msgtype](self.reader.deserialize(raw, conn.msgtype)))
                if bar is not None and i % 2000 == 0:
                    bar.update(i)
        except _DECODE_ERRORS as error:
            verified = self.integrity is not None and self.integrity.status == 'verified'
            unverified = '' if verified else ' (the bag is unverified: a damaged chunk?)'
            raise BagError(f'{self.path}: cannot decode messages: '
                           f'{error or type(error).__name__}{unverified}') from None
        finally:
            if bar is not None:
                bar.close(total)
        for topic, (times, values) in out.items():
            self._decoded[topic] = (np.asarray(times, np.int64) * 1e-9, values)
        return self._decoded

    def load(self, topics):
        """Decode these topics now, in one pass (series() and moves() then reuse them)."""
        self._decode(set(topics))

    def series(self, topic):
        """Arrays of one topic; ``t`` is the recorder's receive time (s since epoch).

        JointState: ``stamp``, ``names``, ``position`` and ``velocity`` (N × joints);
        single-point JointTrajectory (the setpoint): ``stamp``, ``position``,
        ``velocity``, ``acceleration`` (N,); Float64MultiArray: ``data`` (N × k).
        """
        decoded = self._decode({topic})
        if topic not in decoded:
            raise BagError(f'{self.path}: no decodable topic {topic} in the bag')
        t, values = decoded[topic]
        msgtype = self.types[topic]
        if msgtype == 'sensor_msgs/msg/JointState':
            return SimpleNamespace(
                t=t, stamp=np.array([v[0] for v in values]),
                names=values[0][1] if values else [],
                position=_stack([v[2] for v in values]),
                velocity=_stack([v[3] for v in values]))
        if msgtype == 'trajectory_msgs/msg/JointTrajectory':
            first = [v[2][0] if v[2] else (0.0, np.full(1, np.nan), np.full(1, np.nan),
                                           np.full(1, np.nan)) for v in values]
            return SimpleNamespace(
                t=t, stamp=np.array([v[0] for v in values]),
                position=np.array([_first(p[1]) for p in first]),
                velocity=np.array([_first(p[2]) for p in first]),
                acceleration=np.array([_first(p[3]) for p in first]))
        if msgtype == 'std_msgs/msg/Float64MultiArray':
            return SimpleNamespace(t=t, data=_stack(values))
        return SimpleNamespace(t=t, data=list(values))

    def moves(self):
        """Moves in start order, from the shaper's move descriptions (JSON) joined with its
        plans by stamp."""
        move_topic, plan_topic = self.topics['move'], self.topics['plan']
        decoded = self._decode({move_topic, plan_topic})
        if move_topic not in decoded:
            return []
        plans = []
        if plan_topic in decoded:
            for stamp, joints, points in decoded[plan_topic][1]:
                plans.append((stamp, {'joint_names': joints,
                                      't': np.array([p[0] for p in points]),
                                      'position': np.array([_first(p[1]) for p in points]),
                                      'velocity': np.array([_first(p[2]) for p in points]),
                                      'acceleration': np.array([_first(p[3])
                                                                for p in points])}))
        moves, seen = [], set()
        for text in decoded[move_topic][1]:
            try:
                info = json.loads(text)
            except json.JSONDecodeError:
                raise BagError(f'{self.path}: a {move_topic} message is not JSON: '
                               f'{text[:60]!r}') from None
            key = json.dumps(info, sort_keys=True)
            if key in seen:  # a transient-local re-delivery (recorder restarted)
                continue
            seen.add(key)
            start = float(info.get('start_time', np.nan))
            plan = min(plans, key=lambda p: abs(p[0] - start), default=None)
            if plan is not None and abs(plan[0] - start) > 1e-3:
                plan = None
            moves.append(Move(info, start, plan[1] if plan else None))
        moves.sort(key=lambda m: m.start_time)
        end = self.end_ns * 1e-9
        for move, following in zip(moves, moves[1:] + [None]):
            move.end_time = following.start_time if following else end
        return moves

    def close(self):
        self.reader.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def _first(values):
    return float(values[0]) if len(values) else np.nan


def _stack(rows):
    if not rows:
        return np.zeros((0, 0))
    width = max(len(r) for r in rows)
    out = np.full((len(rows), width), np.nan)
    for i, row in enumerate(rows):
        out[i, :len(row)] = row
    return out


def open_bag(path, progress=None):
    """Open a bag directory (or one .mcap/.db3 split); raises BagError with one clear line."""
    path = Path(path)
    if not path.exists():
        raise BagError(f'{path}: no such bag (file or directory not found)')
    if path.is_dir() and not (path / 'metadata.yaml').is_file():
        if any(path.glob('*.mcap')) or any(path.glob('*.db3')) or \
                any(path.glob('*/*.mcap')) or any(path.glob('*/*.db3')):
            raise BagError(f'{path}: no metadata.yaml (an interrupted recording?); '
                           f'run: swingfree bag repair {path}')
        raise BagError(f'{path}: not a rosbag2 bag (no metadata.yaml and no .mcap/.db3 files)')
    if not path.is_dir() and (not path.is_file() or path.suffix not in SUFFIXES.values()):
        raise BagError(f'{path}: not a bag (expected a bag directory, .mcap or .db3 file)')
    hint = '' if path.is_file() else f'; try: swingfree bag repair {path}'
    try:
        integrity = check_files(bag_files(path))
    except BagIntegrityError as error:
        fix = '' if path.is_file() else f'; run: swingfree bag repair {path} (keeps what verifies)'
        raise BagIntegrityError(f'{error}{fix}') from None
    except BagError as error:
        raise BagError(f'{path}: cannot read the bag: {error}{hint}') from None
    reader = AnyReader([path], default_typestore=jazzy_typestore())
    try:
        reader.open()
    except (AnyReaderError, ReaderError, TypesysError, KeyError, ValueError, OSError) as error:
        text = ' '.join(str(a) for a in error.args) or type(error).__name__
        raise BagError(f'{path}: cannot read the bag: {text}{hint}') from None
    try:
        bag = _describe(path, reader, progress)
        bag.integrity = integrity
    except BaseException:
        reader.close()
        raise
    return bag


def _namespace(path, topics):
    """The rig's namespace: where its joint_states topic is (one rig per bag)."""
    suffix = '/' + TOPIC_JOINT_STATES
    found = sorted({t[:-len(suffix)] or '/' for t in topics if t.endswith(suffix)})
    if len(found) > 1:
        raise BagError(f'{path}: the bag holds several rigs ({", ".join(found)}); '
                       'compare them one bag per rig')
    return found[0] if found else '/'


def _describe(path, reader, progress):
    counts, types = {}, {}
    known = reader.typestore.fielddefs
    namespace = _namespace(path, [conn.topic for conn in reader.connections])
    expected_types = dict(recorded_topics(namespace).values())
    for conn in reader.connections:
        if conn.msgtype not in known:
            raise BagError(f'{path}: topic {conn.topic} has unknown type {conn.msgtype} '
                           '(no definition in the bag)')
        expected = expected_types.get(conn.topic)
        if expected and conn.msgtype != expected:
            raise BagError(f'{path}: topic {conn.topic} has type {conn.msgtype}, '
                           f'expected {expected}')
        counts[conn.topic] = counts.get(conn.topic, 0) + conn.msgcount
        types[conn.topic] = conn.msgtype
    if not sum(counts.values()):
        raise BagError(f'{path}: the bag is empty (0 messages)')
    storage = reader.readers[0].storage
    files = len(getattr(storage, 'storages', [storage]))
    plugin = type(getattr(storage, 'storages', [storage])[0]).__name__
    return Bag(path, reader, counts, types, reader.start_time, reader.end_time - 1,
               'sqlite3' if 'Sqlite3' in plugin else 'mcap', files, progress,
               namespace=namespace)


class _Progress:
    """A one-line progress bar on stderr."""

    def __init__(self, total, label):
        self.total = max(1, total)
        self.label = label

    def update(self, done):
        filled = int(30 * done / self.total)
        sys.stderr.write(f'\r{self.label} [{"#" * filled}{"." * (30 - filled)}] '
                         f'{100 * done / self.total:5.1f} %')
        sys.stderr.flush()

    def close(self, done):
        self.update(done)
        sys.stderr.write('\n')
        sys.stderr.flush()
