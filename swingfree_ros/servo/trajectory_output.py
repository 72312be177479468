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

"""The shaper in front of a trajectory controller, without ROS: what to send, and when.

With the shaper's ``output`` ``joint_trajectory`` nothing is streamed.  A controller that
interpolates on its own clock (ros2_controllers' joint_trajectory_controller) is given each
trajectory once, as one message of dense points (:class:`Dense`), each message replacing
what it had:

- whenever what the core is to follow changes (``ShaperCore.upcoming``: a move starts, a
  stop or a replacement is planned to take over, a goal is queued behind a stop or dropped
  from behind it), everything it is to follow, one trajectory after another from the time
  the first starts (the stamp), sampled from the plans at ``SPACING_S`` or closer with
  positions, velocities and accelerations; a switch that was sent and is now merely
  reached is not sent again;
- while operator commands drive, a rolling horizon (``ShaperCore.operator_forecast``):
  what the online shaper streams if no further command comes, the command held until the
  deadman and then the swing-free stop; sent when the command or the shaper's state
  changes, and at least ``HORIZON_RATE_HZ`` times a second while a command drives.  It ends
  at rest, so a controller left without messages still brings the load to a swing-free
  stop;
- when the core holds a position while what it sent still moves (it abandoned it: a
  tracking fault, lost measurements, a stop before a procedure's trajectory began), that
  position, as one point.

Times are node-clock seconds: the controller must keep the same clock (the same computer,
or synchronised computers).
"""
from dataclasses import dataclass
import math

import numpy as np

from swingfree_ros.shaping.online import DRIVING

#: the most time between two points of a trajectory sent (s).
SPACING_S = 0.01
#: operator horizons are sent at least this often while commands drive (Hz; checked at the
#: core's ticks, so a little later now and then).
HORIZON_RATE_HZ = 30.0
#: times closer than this are the same instant (s), positions the same place (m).
_SAME_TIME_S = 1e-6
_SAME_POSITION_M = 1e-9


@dataclass(frozen=True)
class Dense:
    """One trajectory message: ``kind`` ('trajectory', 'horizon' or 'hold'), the ``stamp``
    (node-clock s; 0: from its arrival) its points' ``times`` (s, from 0, increasing) count
    from, and per point the position (m), velocity (m/s) and acceleration (m/s^2); numpy
    arrays."""

    kind: str
    stamp: float
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray

    @property
    def end(self):
        """The node time of the last point (of a message with a stamp)."""
        return self.stamp + float(self.times[-1])


def dense_trajectory(start, trajectories, spacing=SPACING_S):
    """Prepared trajectories (shaper_core) run one after another from ``start`` as one
    :class:`Dense`: each sampled from its plan at equal steps of at most ``spacing`` from
    its start, the last one also at its end (at rest); one point where two meet."""
    times, values = [], []
    offset = 0.0
    for index, prepared in enumerate(trajectories):
        duration = prepared.sampled.duration
        last = index == len(trajectories) - 1
        steps = max(1, math.ceil(duration / spacing - 1e-9))
        local = np.arange(steps + 1 if last else steps) * (duration / steps)
        if duration <= 0.0:
            local = local[:1] if last else local[:0]
        sampled = prepared.plan.sample(local)
        times.append(offset + local)
        values.append([np.broadcast_to(np.asarray(v, dtype=float), local.shape)
                       for v in sampled])
        offset += duration
    positions, velocities, accelerations = (np.concatenate([v[i] for v in values])
                                            for i in range(3))
    return Dense('trajectory', float(start), np.concatenate(times), positions, velocities,
                 accelerations)


def horizon(forecast, rate_hz, spacing=SPACING_S):
    """An operator horizon from ``forecast`` (``OnlineShaper.forecast``: node times and
    values per servo tick) as a :class:`Dense`: every k-th tick, k the most ticks within
    ``spacing`` (every tick at servo rates below 1 / spacing), and the last, at rest."""
    times, positions, velocities, accelerations = (np.asarray(v, dtype=float)
                                                   for v in forecast)
    step = max(1, int(spacing * rate_hz + 1e-9))
    index = np.arange(0, len(times), step)
    if index[-1] != len(times) - 1:
        index = np.append(index, len(times) - 1)
    stamp = float(times[0])
    return Dense('horizon', stamp, times[index] - stamp, positions[index], velocities[index],
                 accelerations[index])


def hold(position):
    """Hold ``position`` (m) from the message's arrival (stamp 0, as a trajectory controller
    takes it: a point stamped now would have ended by the time it arrives): one point, at
    rest."""
    return Dense('hold', 0.0, np.zeros(1), np.array([float(position)]), np.zeros(1),
                 np.zeros(1))


class TrajectoryOutput:
    """What a ShaperCore ``core`` sends to a trajectory controller (see the module).

    Call :meth:`check` after every tick of the core; it returns the :class:`Dense` to send
    now, or None.
    """

    def __init__(self, core, spacing=SPACING_S, horizon_rate_hz=HORIZON_RATE_HZ):
        self.core = core
        self.spacing = float(spacing)
        self.horizon_period = 1.0 / float(horizon_rate_hz)
        self._sent = None               # the upcoming (start, [Prepared]) sent last
        self._last = None               # the last message sent
        self._command = None            # (command, state) of the operator at the last horizon
        self._horizon_at = -math.inf

    def check(self, now):
        """The message to send after the core's tick at ``now`` (node-clock s), or None."""
        core = self.core
        upcoming = core.upcoming()
        if upcoming is not None:
            if self._continues(*upcoming):
                return None
            self._sent = upcoming
            return self._sending(dense_trajectory(*upcoming, self.spacing))
        self._sent = None
        operator = core.operator
        if operator is not None:
            command = (operator.command_value, operator.state)
            due = operator.state == DRIVING and now - self._horizon_at >= self.horizon_period
            if command == self._command and not due:
                return None
            self._command, self._horizon_at = command, now
            return self._sending(horizon(core.operator_forecast(), core.rate_hz,
                                         self.spacing))
        self._command = None
        if core.hold is not None and not self._rests_at(now, core.hold):
            return self._sending(hold(core.hold))
        return None

    def _rests_at(self, now, position):
        """Whether every point still ahead in the last message rests at ``position``: the
        controller then holds what the core holds (vacuously so once it has ended)."""
        last = self._last
        if last is None:
            return True
        ahead = last.stamp + last.times > now + _SAME_TIME_S
        return bool(np.all(np.abs(last.positions[ahead] - position) < _SAME_POSITION_M)
                    and np.all(last.velocities[ahead] == 0.0))

    def _continues(self, start, trajectories):
        """Whether ``trajectories`` from ``start`` are what was sent last, or its tail (the
        same trajectories, the same times): the controller has them already."""
        if self._sent is None:
            return False
        sent_start, sent = self._sent
        for index, prepared in enumerate(sent):
            tail = sent[index:]
            if len(tail) == len(trajectories) and all(
                    a is b for a, b in zip(tail, trajectories)):
                return abs(sent_start - start) < _SAME_TIME_S
            sent_start += prepared.sampled.duration
        return False

    def _sending(self, message):
        self._last = message
        return message
