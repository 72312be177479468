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

"""A recording repeated in time: hour-long bags made from a short one (benchmarks, tests).

Each copy of the source follows the previous one a period later (the source's length
plus one servo period, rounded up to a whole second): receipt times, header stamps and
the move descriptions' start times shift by the same whole number of seconds and move ids
count on, so every copy's moves are the source's moves, later.  A whole second keeps the
times' float values exact (seconds since the epoch and their fraction round alike), so a
copy's figures are the source's to the last bit but for the commands, which are placed
by receipt times (nanoseconds times 1e-9, which rounds differently).
The copy is written by the recorder's own writer (:class:`SplitWriter`: splits of
DEFAULT_SPLIT_PERIOD of recording time or DEFAULT_SPLIT_MESSAGES messages, CRCs in every
file), so it is laid out as a recording of that length would be.

``clock`` makes the stamps lie on purpose: ``restarting`` — the nodes' clock starts again
with every copy (stamps and move start times repeat, as in a simulation restarted under a
recorder that keeps wall time); ``stamps_restart`` — only the header stamps repeat, the
move descriptions keep counting (their windows cannot be placed after the first copy).
"""
import json
import math
import struct

from swingfree_ros.bags.decoding import learn_layout, STAMP_NANOSEC, STAMP_SEC
from swingfree_ros.bags.formats import DEFAULT_SPLIT_MESSAGES, DEFAULT_SPLIT_PERIOD
from swingfree_ros.bags.reader import open_bag
from swingfree_ros.bags.writer import SplitWriter

CLOCKS = ('continuous', 'restarting', 'stamps_restart')
STAMPED_TYPES = ('sensor_msgs/msg/JointState', 'trajectory_msgs/msg/JointTrajectory')
_SEC = struct.Struct('<i')
_NANOSEC = struct.Struct('<I')


def repeat_bag(source, target, seconds, clock='continuous', compression='none'):
    """Write ``target``: the bag ``source`` repeated until ``seconds`` of recording.

    Returns (copies, messages written)."""
    if clock not in CLOCKS:
        raise ValueError(f'clock must be one of {list(CLOCKS)}, got {clock!r}')
    if not 0 < seconds <= 24 * 3600:
        raise ValueError(f'seconds must be in (0, 86400], got {seconds}')
    with open_bag(source) as bag:
        specs = bag.topic_specs()
        types = dict(bag.types)
        typestore = bag.typestore
        move_topic = bag.topics['move']
        messages = list(bag.raw_messages())
        moves = max((m.move_id or 0 for m in bag.moves()), default=0)
        first, last = _time_span(bag)
    period_s = math.ceil((last - first + _servo_period_ns(messages, bag.topics['joint_states']))
                         * 1e-9)
    period_ns = period_s * 1_000_000_000
    copies = max(1, math.ceil(seconds * 1e9 / period_ns))
    stamps = _stamp_offsets(typestore, types, messages)
    now = [first * 1e-9]
    written = 0
    with SplitWriter(target, 'mcap', compression, split_period=DEFAULT_SPLIT_PERIOD,
                     split_messages=DEFAULT_SPLIT_MESSAGES, clock=lambda: now[0]) as writer:
        for spec in specs:
            writer.add_topic(spec.name, spec.msgtype, spec.qos, spec.msgdef, spec.digest)
        for copy in range(copies):
            shift = copy * period_ns
            stamp_shift = 0 if clock != 'continuous' else shift
            move_shift = shift if clock != 'restarting' else 0
            for topic, receipt, data in messages:
                if topic == move_topic:
                    data = _moved(typestore, data, move_shift // 1_000_000_000, copy * moves)
                elif stamp_shift and topic in stamps:
                    data = _restamped(data, stamps[topic], stamp_shift)
                now[0] = (receipt + shift) * 1e-9
                writer.write(topic, receipt + shift, data)
                written += 1
    return copies, written


def _time_span(bag):
    """(earliest, latest) time in the bag (ns), receipt times and header stamps alike: a
    copy starts after the last of them, so no stream goes back at the seam."""
    first, last = bag.start_ns, bag.end_ns
    stamped = [t for t in bag.counts if bag.types[t] in STAMPED_TYPES]
    for batch in bag.batches(stamped, stamps_only=stamped):
        for columns in batch.columns.values():
            first = min(first, round(columns['stamp'].min() * 1e9))
            last = max(last, round(columns['stamp'].max() * 1e9))
    return first, last


def _servo_period_ns(messages, topic):
    times = [receipt for t, receipt, _ in messages if t == topic]
    if len(times) < 2:
        return 1_000_000
    return max(1, round((times[-1] - times[0]) / (len(times) - 1)))


def _stamp_offsets(typestore, types, messages):
    """{topic: (sec offset, nanosec offset)} of the stamped topics (from their first
    message's layout: the header is the first field, so every message has it there)."""
    found = {}
    for topic, _, data in messages:
        if topic in found or topic not in types:
            continue
        fields = typestore.fielddefs[types[topic]][1]
        if not fields or fields[0][1][1] != 'std_msgs/msg/Header':
            found[topic] = None
            continue
        layout = learn_layout(typestore, types[topic], data, paths=(STAMP_SEC, STAMP_NANOSEC))
        found[topic] = (layout.fields[STAMP_SEC][0], layout.fields[STAMP_NANOSEC][0]) \
            if layout else None
    return {topic: where for topic, where in found.items() if where}


def _restamped(data, where, shift_ns):
    sec_at, nanosec_at = where
    total = _SEC.unpack_from(data, sec_at)[0] * 1_000_000_000 + \
        _NANOSEC.unpack_from(data, nanosec_at)[0] + shift_ns
    buffer = bytearray(data)
    _SEC.pack_into(buffer, sec_at, total // 1_000_000_000)
    _NANOSEC.pack_into(buffer, nanosec_at, total % 1_000_000_000)
    return bytes(buffer)


def _moved(typestore, data, shift_s, id_shift):
    if not shift_s and not id_shift:
        return data
    message = typestore.deserialize_cdr(data, 'std_msgs/msg/String')
    info = json.loads(message.data)
    if 'start_time' in info:
        info['start_time'] += shift_s
    if isinstance(info.get('move_id'), int):
        info['move_id'] += id_shift
    text = typestore.types['std_msgs/msg/String'](data=json.dumps(info))
    return bytes(typestore.serialize_cdr(text, 'std_msgs/msg/String'))
