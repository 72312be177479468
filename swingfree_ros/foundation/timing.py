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

"""Loop-timing statistics of a periodic callback (no rclpy import).

Runs inside the 1 kHz servo loop, so a tick is a few float operations: the
period goes into a fixed-bin histogram (whole-run percentiles at bin
resolution) and a preallocated ring (recent rate), nothing is allocated.
The percentiles are computed only when somebody asks (diagnostics at 1 Hz),
from cumulative sums of already-sorted bins (about 0.1 ms).

Definitions (used in diagnostics, docs/benchmarks.md and the benchmark):
- period: time between the starts of two consecutive callbacks;
- jitter: |period - nominal period|;
- overrun: a callback whose own execution took longer than one nominal period;
- gap: a period longer than ``GAP_PERIODS`` nominal periods.
"""
import math

import numpy as np

GAP_PERIODS = 3.0
BURST_PERIODS = 0.25    # StepClock: ticks closer than this are a burst, not the timer's phase
BIN_S = 5e-6
_PERCENTILES = (50.0, 99.0)


class LoopStats:
    """Statistics of a loop meant to run at ``rate_hz``; times are seconds from any clock.

    ``warmup_s``: ticks in the first seconds after the first tick are ignored
    (start-up, DDS discovery), so the figures describe the steady loop.
    """

    def __init__(self, rate_hz: float, warmup_s: float = 0.0, max_period_s: float = 0.1,
                 ring_size: int = 1024):
        if not math.isfinite(rate_hz) or rate_hz <= 0.0:
            raise ValueError(f'rate_hz must be a positive finite number, got {rate_hz!r}')
        if not math.isfinite(warmup_s) or warmup_s < 0.0:
            raise ValueError(f'warmup_s must be >= 0, got {warmup_s!r}')
        self.rate_hz = float(rate_hz)
        self.period = 1.0 / self.rate_hz
        self.warmup_s = float(warmup_s)
        self._bins = int(math.ceil(max_period_s / BIN_S)) + 1
        self._ring = [0.0] * int(ring_size)
        self.reset()

    def reset(self):
        """Forget everything (e.g. when the rate changes or a measurement starts)."""
        self._hist = np.zeros(self._bins, dtype=np.int64)
        self._jitter_hist = np.zeros(self._bins, dtype=np.int64)
        self._busy_hist = np.zeros(self._bins, dtype=np.int64)
        self._first = None
        self._last = None
        self._start = None
        self._ring_i = 0
        self._ring_n = 0
        self.ticks = 0
        self.overruns = 0
        self.gaps = 0
        self.max_period = 0.0
        self.min_period = math.inf
        self.max_busy = 0.0

    def tick(self, now: float) -> None:
        """Record the start of a callback at time ``now``."""
        last = self._last
        self._last = now
        if last is None:
            self._first = now
            return
        if now - self._first < self.warmup_s:
            return
        if self._start is None:
            self._start = last
        dt = now - last
        self.ticks += 1
        last_bin = self._bins - 1
        index = int(dt / BIN_S + 0.5) if dt > 0.0 else 0
        self._hist[index if index < last_bin else last_bin] += 1
        index = int(abs(dt - self.period) / BIN_S + 0.5)
        self._jitter_hist[index if index < last_bin else last_bin] += 1
        if dt > self.max_period:
            self.max_period = dt
        if dt < self.min_period:
            self.min_period = dt
        if dt > GAP_PERIODS * self.period:
            self.gaps += 1
        ring_i = self._ring_i
        self._ring[ring_i] = now
        self._ring_i = (ring_i + 1) % len(self._ring)
        if self._ring_n < len(self._ring):
            self._ring_n += 1

    def done(self, now: float) -> None:
        """Record the end of the callback that started at the last ``tick``."""
        if self._start is None or self._last is None:
            return
        busy = now - self._last
        index = int(busy / BIN_S + 0.5) if busy > 0.0 else 0
        last_bin = self._bins - 1
        self._busy_hist[index if index < last_bin else last_bin] += 1
        if busy > self.max_busy:
            self.max_busy = busy
        if busy > self.period:
            self.overruns += 1

    def _recent_rate(self) -> float:
        n = self._ring_n
        if n < 2:
            return 0.0
        size = len(self._ring)
        newest = self._ring[(self._ring_i - 1) % size]
        oldest = self._ring[(self._ring_i - n) % size]
        return (n - 1) / (newest - oldest) if newest > oldest else 0.0

    def snapshot(self) -> dict:
        """JSON-ready figures (ms for times); the percentiles are at 5 µs resolution."""
        out = {
            'nominal_rate_hz': self.rate_hz,
            'ticks': self.ticks,
            'rate_hz': 0.0,
            'recent_rate_hz': self._recent_rate(),
            'overruns': self.overruns,
            'gaps': self.gaps,
        }
        if self.ticks:
            out['rate_hz'] = self.ticks / (self._last - self._start)
        for label, hist in (('period', self._hist), ('jitter', self._jitter_hist),
                            ('busy', self._busy_hist)):
            for pct, value in zip(_PERCENTILES, _percentiles(hist)):
                out[f'{label}_p{int(pct)}_ms'] = value * 1e3
        out['period_max_ms'] = self.max_period * 1e3
        out['period_min_ms'] = (self.min_period if self.ticks else 0.0) * 1e3
        out['jitter_max_ms'] = (max(self.max_period - self.period,
                                    self.period - self.min_period) if self.ticks else 0.0) * 1e3
        out['busy_max_ms'] = self.max_busy * 1e3
        return out


def _percentiles(hist):
    """Percentiles (s) of a histogram whose bin k holds values near k * BIN_S."""
    cumulative = np.cumsum(hist)
    total = cumulative[-1]
    if total <= 0:
        return [0.0] * len(_PERCENTILES)
    return [float(np.searchsorted(cumulative, pct / 100.0 * total, side='left')) * BIN_S
            for pct in _PERCENTILES]


class StepClock:
    """The fixed model steps a real-time simulation owes at each tick of its timer.

    The model advances in steps of ``dt`` to keep up with the wall time since its first
    tick.  The grid of step times follows the timer's own phase: a timer only fires late,
    so a tick that comes earlier in its period than the grid (the first tick, which set
    the grid, came late) moves the grid there instead of finding no step due — else
    every tick that jitters across the grid would carry nothing and the next one two
    steps, and a sensor fed by the model would lose that share of its readings.  A tick
    less than a quarter period after the one before is a burst (timer events queued
    while the loop was held up): it never moves the grid.  More than ``max_catch_up``
    steps due: the excess is skipped, the model pauses instead of integrating a burst.
    """

    def __init__(self, dt: float, max_catch_up: int):
        if not dt > 0.0 or not max_catch_up >= 1:
            raise ValueError(f'dt must be > 0 and max_catch_up >= 1, got {dt!r}, '
                             f'{max_catch_up!r}')
        self.dt = float(dt)
        self.max_catch_up = int(max_catch_up)
        self.start = None
        self.steps = 0
        self._last = None

    def due(self, now: float) -> tuple:
        """(steps to integrate at this tick, steps skipped) for a tick at ``now``."""
        if self.start is None:
            self.start = self._last = now
            return 0, 0
        behind = (now - self.start) / self.dt - self.steps
        if behind < 1.0 and now - self._last >= BURST_PERIODS * self.dt:
            self.start -= (1.0 - behind) * self.dt
            behind = 1.0
        self._last = now
        due = int(behind + 1e-6)
        skipped = max(0, due - self.max_catch_up)
        if skipped:
            self.start += skipped * self.dt
            due = self.max_catch_up
        self.steps += due
        return due, skipped
