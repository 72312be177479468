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

"""What every planner shares: the parts a method builds, the limits it plans within, and
its refusal.

A method builds ``PlanParts`` (pieces, each a scaled and delayed base profile) that
``moves.Plan`` turns into a move; ``Limits`` bound the result and ``MoveRejected`` says
why a move cannot be planned.  The method registry, the LP planner, stops, trajectories
and online shaping all import these from here, so none of them needs another's module.
The plausible ranges of a move and its limits live here too, for the same reason.
"""
from dataclasses import dataclass, field
from typing import Optional, Tuple

import numpy as np

from swingfree_ros.foundation.validation import (
    damping_ratio, ei_tolerance, finite, positive, within)
from swingfree_ros.shaping.profiles import PROFILES

# Plausible ranges of a move and its limits, checked by MoveSpec and Limits.  They lie far
# beyond any suspended-load transport (the shaper node's parameters are narrower), yet far
# enough inside the floating-point range that every derived figure stays finite: a
# kilometre in a millisecond gives 6e9 m/s^2, and omega_n * duration stays below 1e8 rad.
MAX_POSITION_M = 1.0e3              # |start|, |target|, |distance|, |Y1|, position limits
MIN_DISTANCE_M = 1.0e-6             # a micrometre: far below any potentiometer's resolution
DURATION_RANGE_S = (1.0e-3, 1.0e4)  # one 1 kHz servo period .. almost three hours
OMEGA_RANGE_RAD_S = (1.0e-3, 1.0e4)  # swing periods from 0.6 ms to 1.7 hours
MAX_VELOCITY_M_S = 1.0e3
MAX_ACCELERATION_M_S2 = 1.0e6

#: the unit of each limit, for refusals.
LIMIT_UNITS = {'min_position': 'm', 'max_position': 'm', 'max_velocity': 'm/s',
               'max_acceleration': 'm/s^2'}


class MoveRejected(ValueError):
    """A move that cannot be planned as asked (too short, over a limit)."""


def plausible_position(name, value):
    """A position or distance (m) within +-MAX_POSITION_M, as a float."""
    return within(name, value, -MAX_POSITION_M, MAX_POSITION_M, 'm')


def move_damping(value):
    """A requested damping ratio (moves, trajectories, online shaping), refused as
    ``damping``: the name of the field it is given in."""
    return damping_ratio(finite('damping', value), 'damping')


def move_tolerance(value):
    """A requested EI tolerance, refused as ``tolerance`` (the field it is given in)."""
    return ei_tolerance(finite('tolerance', value), 'tolerance')


@dataclass(frozen=True)
class Piece:
    """``distance`` times a normalised profile, starting at ``t0`` and lasting ``tau``.

    ``profile`` is a name in PROFILES or a ``profiles.Profile`` instance (so a new method
    can bring its own normalised shape).
    """

    profile: object
    distance: float
    t0: float
    tau: float

    @property
    def shape(self):
        return PROFILES[self.profile] if isinstance(self.profile, str) else self.profile


@dataclass
class PlanParts:
    """What a method builder returns: pieces plus the method's own numbers."""

    pieces: list
    y1: Optional[float] = None
    y2: Optional[float] = None
    impulses: Optional[Tuple[np.ndarray, np.ndarray]] = None
    info: dict = field(default_factory=dict)
    smoothing: Optional[float] = None     # a builder's own smoothing, overrides the spec's
    # the step the residual is relative to (m); None: |distance|
    reference_distance: Optional[float] = None


@dataclass(frozen=True)
class Limits:
    """Admissible motion; any field left None is not checked."""

    min_position: Optional[float] = None
    max_position: Optional[float] = None
    max_velocity: Optional[float] = None
    max_acceleration: Optional[float] = None

    def __post_init__(self):
        for name in ('min_position', 'max_position'):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, plausible_position(name, getattr(self, name)))
        for name, high in (('max_velocity', MAX_VELOCITY_M_S),
                           ('max_acceleration', MAX_ACCELERATION_M_S2)):
            if getattr(self, name) is not None:
                value = positive(name, getattr(self, name))
                object.__setattr__(self, name, within(name, value, 0.0, high,
                                                      LIMIT_UNITS[name]))
        if None not in (self.min_position, self.max_position) \
                and self.min_position >= self.max_position:
            raise ValueError('min_position must be below max_position')

    def violations(self, plan):
        """[(limit name, value, limit, excess)] of the plan."""
        out = []
        low, high = plan.position_range
        if self.min_position is not None and low < self.min_position:
            out.append(('min_position', low, self.min_position, self.min_position - low))
        if self.max_position is not None and high > self.max_position:
            out.append(('max_position', high, self.max_position, high - self.max_position))
        if self.max_velocity is not None and plan.peak_velocity > self.max_velocity:
            out.append(('max_velocity', plan.peak_velocity, self.max_velocity,
                        plan.peak_velocity - self.max_velocity))
        if self.max_acceleration is not None and plan.peak_acceleration > \
                self.max_acceleration:
            out.append(('max_acceleration', plan.peak_acceleration, self.max_acceleration,
                        plan.peak_acceleration - self.max_acceleration))
        return out


#: where the limits of a time-optimal move come from, for the refusal without them.
LIMITS_HINT = ('swingfree: --max-velocity and --max-acceleration, or --rig FILE for the '
               'limits of a rig file (plan, recommend, fastest); shaper node: the '
               'max_velocity_m_s and max_acceleration_m_s2 parameters')


def require_speed_limits(limits, what):
    """Refuse (MoveRejected) ``what`` unless ``limits`` bound velocity and acceleration.

    A time-optimal move runs at the limits, so they must be the axis' own, stated by
    the user: never a default of some other (e.g. the simulated) axis.
    """
    missing = [name for name in ('max_velocity', 'max_acceleration')
               if limits is None or getattr(limits, name) is None]
    if missing:
        raise MoveRejected(f'{what} plans only within explicit limits and '
                           f'{" and ".join(missing)} {"is" if len(missing) == 1 else "are"} '
                           f'not given; give them ({LIMITS_HINT})')
