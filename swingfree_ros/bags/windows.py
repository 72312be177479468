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

"""The time windows of moves cut out of streams that are read once, front to back.

A window (:class:`Span`) is a time range on the shaper's clock, anchored where the move's
description was recorded (its *position* in the recording).  A stream's samples come a
chunk at a time, in recording order, already checked by
:class:`~swingfree_ros.bags.stamps.StreamClock` (forward-going, in segments).  A window
takes the samples of the stream's segment current where it is anchored and whose times
fall inside its range: when a bag's clock restarted, the same stamps occur in several
segments and only the run the move was recorded in is the move's.

What is held is bounded by the windows, not by the recording: each stream keeps the last
RING_S seconds it delivered (a window's lead is recorded before its move's description),
each window keeps its own samples, and a window is handed back (:meth:`finished`) as soon
as every stream has gone DONE_MARGIN_S past its end or into a later segment.

A stream read on its receipt clock (one without stamps) is placed with the window's
``offset``: receipt time minus shaper time, zero when the two clocks are the same.
"""
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from swingfree_ros.bags.stamps import StreamClock

#: seconds of each stream kept for the windows anchored later (their lead).
RING_S = 10.0
#: a window is complete once its streams are this far past its end: a move that starts
#: before the end (and so ends the window earlier) is recorded well before then.
DONE_MARGIN_S = 1.0


@dataclass
class Span:
    """One window to cut: [t0, t1] on the shaper's clock, anchored at ``position``."""

    key: object
    position: int
    t0: float
    t1: float
    offset: float = 0.0     # receipt clock minus shaper clock


@dataclass(frozen=True)
class Stream:
    """How a role's topic is cut: its clock, and the columns a window keeps of it."""

    receipt_clock: bool
    take: Callable    # (decoded columns, joint names) -> {column: array}


def cut_windows(bag, streams, anchor, clocks=None):
    """Read the ``streams`` (role -> Stream) of ``bag`` once, front to back, and yield
    (Span, window) as each window is complete.

    ``anchor`` has ``topics`` (more topics to read, e.g. the moves) and is called as
    ``anchor(batch, collector)`` on each batch before its samples are fed: it adds the
    windows anchored in the batch (and may shrink earlier ones).  ``clocks`` (role ->
    StreamClock, made here when not given) check each stream's clock and keep its report.
    """
    topics = {role: bag.topics[role] for role in streams}
    if clocks is None:
        clocks = {}
    for role, topic in topics.items():
        clocks.setdefault(role, StreamClock(topic, bag.start_ns * 1e-9,
                                            ties_kept=streams[role].receipt_clock))
    collector = WindowCollector({role: s.receipt_clock for role, s in streams.items()})
    for batch in bag.batches(list(topics.values()) + list(anchor.topics)):
        anchor(batch, collector)
        for role, stream in streams.items():
            columns = batch.columns.get(topics[role])
            if columns is None:
                continue
            time = columns['receipt'] if stream.receipt_clock else columns['stamp']
            keep, segments = clocks[role].check(time, columns['receipt'],
                                                batch.where(topics[role]))
            taken = stream.take(columns, batch.names.get(topics[role]))
            collector.feed(role, columns['order'][keep], time[keep], segments[keep],
                           {k: v[keep] for k, v in taken.items()})
        yield from collector.finished()
    yield from collector.close()


class FixedSpans:
    """An anchor for windows known before reading (cut_windows): all added at once."""

    topics = ()

    def __init__(self, spans):
        self.spans = list(spans)

    def __call__(self, batch, collector):
        for span in self.spans:
            collector.add(span)
        self.spans = []


@dataclass
class _Cut:
    """A window's progress in one stream."""

    segment: int = None     # None: not anchored yet
    pieces: list = field(default_factory=list)
    done: bool = False


class _Stream:
    def __init__(self, receipt_clock):
        self.receipt_clock = receipt_clock
        self.ring = []          # recent pieces: dicts with order, t, segment, columns
        self.latest = None      # (segment, t) of the last sample delivered
        self.empty = {'t': np.zeros(0)}   # a window without samples, with the columns


class WindowCollector:
    """Cuts windows out of the streams ``streams`` (name -> True for a receipt clock)."""

    def __init__(self, streams):
        self.streams = {name: _Stream(receipt) for name, receipt in streams.items()}
        self.spans = {}         # key -> (Span, {stream: _Cut})

    def add(self, span):
        """A window anchored at ``span.position``: before any sample after it is fed."""
        self.spans[span.key] = (span, {name: _Cut() for name in self.streams})

    def shrink(self, key, t1):
        """End a window earlier (the next move starts before it ends)."""
        if key not in self.spans:
            return
        span, cuts = self.spans[key]
        span.t1 = min(span.t1, t1)
        for name, cut in cuts.items():
            lo, hi = self._range(name, span)
            cut.pieces = [_within(piece, piece['segment'] >= 0, lo, hi) for piece in cut.pieces]

    def feed(self, name, positions, times, segments, columns):
        """The next samples of stream ``name`` (kept ones, recording order)."""
        if not len(positions):
            return
        stream = self.streams[name]
        piece = {'order': np.asarray(positions), 't': np.asarray(times, dtype=float),
                 'segment': np.asarray(segments), **columns}
        stream.ring.append(piece)
        stream.empty = {k: v[:0] for k, v in piece.items()}
        last = int(piece['order'][-1])
        for span, cuts in self.spans.values():
            cut = cuts[name]
            if cut.done:
                continue
            lo, hi = self._range(name, span)
            if cut.segment is None:
                if span.position <= last:
                    self._anchor(stream, span, cut, lo, hi)
            else:
                cut.pieces.append(_within(piece, piece['segment'] == cut.segment, lo, hi))
        stream.latest = (int(piece['segment'][-1]), float(piece['t'][-1]))
        for span, cuts in self.spans.values():
            cut = cuts[name]
            if cut.segment is not None and not cut.done:
                segment, t = stream.latest
                cut.done = segment > cut.segment or t > self._range(name, span)[1] + \
                    DONE_MARGIN_S
        self._prune(stream)

    def finished(self):
        """(Span, window) of every window complete in all streams, removed from here;
        a window is {stream: {'t': shaper-clock times, column: values}}."""
        done = [key for key, (_, cuts) in self.spans.items()
                if all(cut.done for cut in cuts.values())]
        return [self._hand_back(key) for key in done]

    def close(self):
        """(Span, window) of every window left: the streams have ended."""
        return [self._hand_back(key) for key in list(self.spans)]

    def _range(self, name, span):
        shift = span.offset if self.streams[name].receipt_clock else 0.0
        return span.t0 + shift, span.t1 + shift

    def _anchor(self, stream, span, cut, lo, hi):
        """Fix the window's segment: the one of the last sample before its anchor."""
        ring = _join(stream.ring)
        before = np.searchsorted(ring['order'], span.position) - 1
        cut.segment = int(ring['segment'][max(before, 0)])
        cut.pieces = [_within(ring, ring['segment'] == cut.segment, lo, hi)]

    def _prune(self, stream):
        segment, t = stream.latest
        stream.ring = [p for p in stream.ring
                       if p['segment'][-1] == segment and p['t'][-1] >= t - RING_S]

    def _hand_back(self, key):
        span, cuts = self.spans.pop(key)
        window = {}
        for name, cut in cuts.items():
            joined = _join(cut.pieces) or dict(self.streams[name].empty)
            if self.streams[name].receipt_clock:
                joined['t'] = joined['t'] - span.offset
            window[name] = {k: v for k, v in joined.items() if k not in ('order', 'segment')}
        return span, window


def _within(piece, mask, lo, hi):
    t = piece['t']
    keep = mask & (t >= lo) & (t <= hi)
    return {k: v[keep] for k, v in piece.items()}


def _join(pieces):
    pieces = [p for p in pieces if p['t'].size]
    if not pieces:
        return {}
    return {k: np.concatenate([p[k] for p in pieces]) for k in pieces[0]}


#: the streams whose clocks a bag's stamp check reads (header stamps).
STAMPED_ROLES = ('joint_states', 'setpoint', 'true_state')


def check_stamps(bag, roles=STAMPED_ROLES):
    """The StreamClock of each stamped stream of ``bag`` after reading it once (stamps
    alone are decoded)."""
    topics = {role: bag.topics[role] for role in roles if bag.has(role)}
    clocks = {role: StreamClock(topic, bag.start_ns * 1e-9) for role, topic in topics.items()}
    for batch in bag.batches(list(topics.values()), stamps_only=tuple(topics.values())):
        for role, topic in topics.items():
            columns = batch.columns.get(topic)
            if columns is not None:
                clocks[role].check(columns['stamp'], columns['receipt'], batch.where(topic))
    return list(clocks.values())


def after_last_motion(bag, stream, tolerance, keep_s):
    """The samples of ``stream`` (role -> Stream whose columns hold ``link``) from the last
    one whose link is farther than ``tolerance`` from the final link position, for at
    most ``keep_s`` s: the free swing of a bag without move descriptions.  The stream is
    read twice (its final position, then where it last moved), holding only that stretch;
    when its clock restarted, the stretch is in the last segment.
    """
    (role, how), = stream.items()
    topic = bag.topics[role]
    final = None
    for batch in bag.batches([topic]):
        final = how.take(batch.columns[topic], batch.names.get(topic))['link'][-1]
    clock = StreamClock(topic, bag.start_ns * 1e-9)
    held, held_segment = [], None
    for batch in bag.batches([topic]):
        columns = batch.columns[topic]
        keep, segments = clock.check(columns['stamp'], columns['receipt'], batch.where(topic))
        last = keep & (segments == clock.segment)
        taken = {k: v[last] for k, v in how.take(columns, batch.names.get(topic)).items()}
        taken['t'] = columns['stamp'][last]
        if held_segment != clock.segment:
            held, held_segment = [], clock.segment
        moving = np.flatnonzero(np.abs(taken['link'] - final) > tolerance)
        if moving.size:
            held = [{k: v[moving[-1]:] for k, v in taken.items()}]
        else:
            held.append(taken)
        first = next((p['t'][0] for p in held if p['t'].size), None)
        if first is not None:
            held = [{k: v[p['t'] <= first + keep_s] for k, v in p.items()} for p in held]
    return _join(held) or {'t': np.zeros(0), 'link': np.zeros(0), 'swing': np.zeros(0)}
