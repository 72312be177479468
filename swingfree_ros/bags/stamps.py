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

"""The clock of a recorded stream, checked as the stream is read.

A stream's time is its header stamp (its receipt time when it has none).  Read in the order
it was recorded it should only go forward; a bag whose clock restarted (a simulation
restarted, two runs merged) or whose publisher stamps badly does not.  :class:`StreamClock`
takes a stream a chunk at a time and sorts every sample by the rules below, so the rest of
the reader only ever sees a stream that goes forward, in *segments* that each start where
the clock went back:

- **repeated**: the same time as the latest so far: dropped;
- **backwards**: before the latest by at most RESTART_S (out of order): dropped;
- **restart**: before the latest by more than RESTART_S: kept, the first of a new segment;
- **jump**: after the latest by more than JUMP_S: kept (a gap in the stream, or a clock that
  leapt forward).

On a receipt clock (a stream without stamps) two messages may be received at the same
time: there equal times are both kept.  Every event is counted and the first few are kept
with where they are (receipt time into the recording and file), for the report.  Work and
memory per chunk do not depend on how many lies the chunk holds: a chunk is checked with
numpy, split at each restart, and a chunk with more than MAX_SPLITS restarts is finished
sample by sample.
"""
from dataclasses import dataclass, field

import numpy as np

RESTART_S = 1.0
JUMP_S = 1.0
KINDS = ('repeated', 'backwards', 'restart', 'jump')
EXAMPLES = 3          # events of each kind kept with where they happened
MAX_SPLITS = 8        # restarts in one chunk checked with numpy before going sample by sample
_WORDS = {'repeated': 'repeated stamps (dropped)',
          'backwards': 'stamps out of order (dropped)',
          'restart': f'restarts (the clock went back by more than {RESTART_S:g} s)',
          'jump': f'jumps (the clock leapt forward by more than {JUMP_S:g} s)'}


@dataclass
class StampEvent:
    kind: str
    at_s: float       # receipt time into the recording
    file: str
    before: float     # the latest time so far
    after: float      # the sample's time

    def describe(self):
        return (f'+{self.at_s:.3f} s in {self.file}: '
                f'{self.before:.6f} -> {self.after:.6f}')


@dataclass
class StreamClock:
    """The clock check of one stream: its segments and the events counted so far."""

    topic: str
    origin_s: float = 0.0               # receipt time the recording starts at
    ties_kept: bool = False             # a receipt clock: equal times are two messages
    counts: dict = field(default_factory=lambda: dict.fromkeys(KINDS, 0))
    examples: dict = field(default_factory=lambda: {kind: [] for kind in KINDS})
    segment: int = 0
    latest: float = -np.inf

    def check(self, times, receipts, where):
        """(kept mask, segment of each sample) for the next samples of the stream, in
        recording order (``times`` s, ``receipts`` receipt times s); ``where(i)`` names
        the file of sample i."""
        times = np.asarray(times, dtype=float)
        keep = np.zeros(times.size, dtype=bool)
        segments = np.empty(times.size, dtype=np.int64)
        start, splits = 0, 0
        while start < times.size:
            if splits > MAX_SPLITS:
                self._one_by_one(times, receipts, where, start, keep, segments)
                break
            part = times[start:]
            before = np.maximum.accumulate(np.concatenate(([self.latest], part[:-1])))
            restart = np.flatnonzero(part < before - RESTART_S)
            stop = int(restart[0]) if restart.size else part.size
            if stop == 0:
                self._note('restart', receipts[start], where(start), self.latest, part[0])
                self.segment += 1
                self.latest = -np.inf
                splits += 1
                continue
            self._take(part[:stop], before[:stop], receipts[start:start + stop],
                       lambda i, at=start: where(at + i), keep[start:start + stop])
            segments[start:start + stop] = self.segment
            start += stop
        return keep, segments

    def _take(self, times, before, receipts, where, keep):
        keep[:] = times >= before if self.ties_kept else times > before
        for kind, hit in (('repeated', (times == before) & ~keep),
                          ('backwards', times < before),
                          ('jump', keep & np.isfinite(before) & (times - before > JUMP_S))):
            found = np.flatnonzero(hit)
            self.counts[kind] += found.size
            for i in found[:max(0, EXAMPLES - len(self.examples[kind]))]:
                self._example(kind, receipts[i], where(i), before[i], times[i])
        self.latest = max(self.latest, float(times.max()))

    def _one_by_one(self, times, receipts, where, start, keep, segments):
        for i in range(start, times.size):
            t = times[i]
            if t < self.latest - RESTART_S:
                self._note('restart', receipts[i], where(i), self.latest, t)
                self.segment += 1
                self.latest = -np.inf
            if t > self.latest or (self.ties_kept and t == self.latest):
                if np.isfinite(self.latest) and t - self.latest > JUMP_S:
                    self._note('jump', receipts[i], where(i), self.latest, t)
                keep[i] = True
                self.latest = t
            else:
                self._note('repeated' if t == self.latest else 'backwards', receipts[i],
                           where(i), self.latest, t)
            segments[i] = self.segment

    def _note(self, kind, receipt, file, before, after):
        self.counts[kind] += 1
        if len(self.examples[kind]) < EXAMPLES:
            self._example(kind, receipt, file, before, after)

    def _example(self, kind, receipt, file, before, after):
        self.examples[kind].append(StampEvent(kind, float(receipt) - self.origin_s, file,
                                              float(before), float(after)))

    @property
    def clean(self):
        return not any(self.counts.values())

    def describe(self):
        """One line: what lied and where it first did (None when nothing did)."""
        if self.clean:
            return None
        parts = []
        for kind in KINDS:
            if self.counts[kind]:
                first = self.examples[kind][0].describe()
                parts.append(f'{self.counts[kind]} {_WORDS[kind]}, first at {first}')
        return f'{self.topic}: ' + '; '.join(parts)

    def as_dict(self):
        return {'topic': self.topic, 'counts': dict(self.counts),
                'examples': {kind: [vars(e) for e in events]
                             for kind, events in self.examples.items() if events}}
