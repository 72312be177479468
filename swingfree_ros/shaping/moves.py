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

"""Moves: what a user asks for (MoveSpec), the planned Plan and plan_move, which checks it
against the Limits (``shaping.parts``).

A plan is a sum of *pieces* (a scaled, delayed base profile each, built by a method of
the registry in ``methods``), optionally passed through a unit-area moving-average
filter of length ``smoothing`` (corner smoothing: the transform is multiplied by that of
the filter, so a zero residual stays zero, and the ramp's velocity steps become finite
accelerations).  Everything downstream — sampling for the nodes, the residual, the CLI
and reports — uses the same Plan.
"""
from dataclasses import asdict, dataclass
import math
from typing import Optional, Tuple

import numpy as np

from swingfree_ros.foundation import physics
from swingfree_ros.foundation.physics import GRAVITY
from swingfree_ros.foundation.validation import finite, nonnegative, positive, within
from swingfree_ros.shaping.methods import METHODS, method
from swingfree_ros.shaping.parts import (
    DURATION_RANGE_S, LIMIT_UNITS, MIN_DISTANCE_M, OMEGA_RANGE_RAD_S, MoveRejected,
    move_damping, move_tolerance, plausible_position)
from swingfree_ros.shaping.profiles import PROFILES
from swingfree_ros.shaping.residual import check_evaluable, impulse_transform, residual


def natural_frequency(m, r, ig, g=GRAVITY):
    """Swing natural frequency of a compound pendulum, paper eq. 5, with its inputs checked."""
    for name, value in (('mass m', m), ('distance r', r), ('g', g)):
        positive(name, value)
    nonnegative('inertia IG', ig)
    omega = physics.natural_frequency(m, r, ig, g)
    low, high = OMEGA_RANGE_RAD_S
    if not (math.isfinite(omega) and low <= omega <= high):
        raise ValueError(f'pendulum (m {m:g} kg, r {r:g} m, IG {ig:g} kg m^2) gives omega_n '
                         f'{omega:g} rad/s, outside [{low:g}, {high:g}] rad/s')
    return omega


def swing_frequency(omega_n=None, period=None, pendulum=None, rope_length=None):
    """The model's swing frequency (rad/s) from exactly one of omega_n, period, pendulum
    and rope_length (a point mass that far below the hook), within OMEGA_RANGE_RAD_S."""
    given = [v for v in (omega_n, period, pendulum, rope_length) if v is not None]
    if len(given) != 1:
        raise ValueError('give exactly one of omega_n, period, pendulum (m, r, IG) and '
                         'rope length')
    low, high = OMEGA_RANGE_RAD_S
    if omega_n is not None:
        name = 'natural frequency omega_n'
        return within(name, positive(name, omega_n), low, high, 'rad/s')
    if period is not None:
        period = within('period', positive('period', period), 2 * math.pi / high,
                        2 * math.pi / low, 's')
        return 2 * math.pi / period
    if rope_length is not None:
        omega = physics.rope_frequency(positive('rope length', rope_length))
        if not low <= omega <= high:
            raise ValueError(f'rope length {rope_length:g} m gives omega_n {omega:g} rad/s, '
                             f'outside [{low:g}, {high:g}] rad/s')
        return omega
    if len(pendulum) != 3:
        raise ValueError('pendulum must be (m, r, IG)')
    return natural_frequency(*pendulum)


@dataclass(frozen=True)
class MoveSpec:
    """A requested move; validated on construction (ValueError names the parameter).

    Give ``distance`` or ``target`` (absolute, with ``start``); the swing frequency as
    ``omega_n`` (rad/s), ``period`` (s), ``pendulum`` = (m, r, IG) for eq. 5 or
    ``rope_length`` (m, a point mass that far below the hook).
    ``duration`` is the total move time (s), shaper and smoothing included (ignored, and
    may be 0, for a limits-aware method such as ``fastest``).
    """

    method: str
    duration: float
    distance: Optional[float] = None
    start: float = 0.0
    target: Optional[float] = None
    omega_n: Optional[float] = None
    period: Optional[float] = None
    pendulum: Optional[Tuple[float, float, float]] = None
    rope_length: Optional[float] = None
    damping: float = 0.0
    smoothing: float = 0.0
    base: str = 'cycloid'
    y1: Optional[float] = None
    tolerance: float = 0.05

    def __post_init__(self):
        limits_aware = method(self.method).limits_aware
        set_ = object.__setattr__
        # a limits-aware method (fastest) picks its own duration: 0 is allowed there
        duration = finite('duration', self.duration)
        if not (duration == 0.0 and limits_aware):
            duration = within('duration', positive('duration', duration),
                              *DURATION_RANGE_S, 's')
        set_(self, 'duration', duration)
        set_(self, 'start', plausible_position('start', self.start))
        if (self.distance is None) == (self.target is None):
            raise ValueError('give exactly one of distance and target')
        if self.distance is not None:
            set_(self, 'distance', plausible_position('distance', self.distance))
            set_(self, 'target', plausible_position('target', self.start + self.distance))
        else:
            set_(self, 'target', plausible_position('target', self.target))
            set_(self, 'distance', self.target - self.start)
        if self.distance == 0.0:
            raise ValueError('distance must be non-zero (target equals start)')
        if abs(self.distance) < MIN_DISTANCE_M:
            raise ValueError(f'distance {self.distance:g} m is shorter than the shortest move, '
                             f'{MIN_DISTANCE_M:g} m')
        set_(self, 'omega_n', swing_frequency(self.omega_n, self.period, self.pendulum,
                                              self.rope_length))
        set_(self, 'damping', move_damping(self.damping))
        check_evaluable(self.omega_n, self.damping, duration)   # plan_move checks a chosen one
        set_(self, 'smoothing', nonnegative('smoothing', self.smoothing))
        if self.base not in PROFILES or PROFILES[self.base].start_jump:
            smooth = [n for n, p in PROFILES.items() if not p.start_jump]
            raise ValueError(f'unknown base profile {self.base!r}; choose one of '
                             f'{", ".join(smooth)}')
        if self.y1 is not None:
            set_(self, 'y1', plausible_position('y1', self.y1))
        set_(self, 'tolerance', move_tolerance(self.tolerance))

    @property
    def period_n(self):
        return 2 * math.pi / self.omega_n

    def replace(self, **changes):
        """A copy with some fields changed (distance/target kept consistent)."""
        values = asdict(self)
        values.update(changes)
        if 'target' in changes:
            values['distance'] = None
        else:
            values['target'] = None
        models = ('period', 'pendulum', 'rope_length')
        values.update(dict.fromkeys(models))
        if any(k in changes for k in models):
            values['omega_n'] = None
            values.update({k: changes[k] for k in models if k in changes})
        return MoveSpec(**values)


class Plan:
    """A planned move: sampling, transform of its velocity, peaks, summary.

    ``reference_distance`` (m) is the unshaped step its residual is relative to: the
    distance of a point-to-point move, a trajectory's largest excursion from its start
    (a trajectory may end where it started).
    """

    _PEAK_SAMPLES = 2001

    def __init__(self, spec, parts):
        self.spec = spec
        self.pieces = list(parts.pieces)
        self.y1, self.y2 = parts.y1, parts.y2
        self.impulses = parts.impulses
        self.info = dict(parts.info)
        self.smoothing = spec.smoothing if parts.smoothing is None else parts.smoothing
        self.start, self.target, self.distance = spec.start, spec.target, spec.distance
        self.omega_n, self.damping = spec.omega_n, spec.damping
        self.method = spec.method
        self.reference_distance = abs(self.distance) if parts.reference_distance is None \
            else float(parts.reference_distance)
        end = float(max(p.t0 + p.tau for p in self.pieces) + self.smoothing)
        # Shaped moves end at the requested total up to rounding: report that total.
        self.duration = spec.duration if abs(end - spec.duration) < 1e-9 else end
        self._peaks = None

    def _relative(self, t):
        t = np.asarray(t, dtype=float)
        pos = np.zeros_like(t)
        vel = np.zeros_like(t)
        acc = np.zeros_like(t)
        ts = self.smoothing
        for piece in self.pieces:
            profile = piece.shape
            x = (t - piece.t0) / piece.tau
            if ts > 0.0:
                # Moving average of length ts: exact from the profile's running integral.
                xs = x - ts / piece.tau
                integral = profile.running_integral(x) - profile.running_integral(xs)
                p1, v1, _ = profile.sample(x)
                p0, v0, _ = profile.sample(xs)
                pos += piece.distance * piece.tau * integral / ts
                vel += piece.distance * (p1 - p0) / ts
                acc += piece.distance * (v1 - v0) / (piece.tau * ts)
            else:
                p, v, a = profile.sample(x)
                pos += piece.distance * p
                vel += piece.distance * v / piece.tau
                acc += piece.distance * a / piece.tau ** 2
        return pos, vel, acc

    def sample(self, t):
        """(position, velocity, acceleration) at times t (s since the move start)."""
        t = np.asarray(t, dtype=float)
        pos, vel, acc = self._relative(t)
        done = t >= self.duration
        pos = np.where(done, self.distance, pos)
        vel = np.where(done, 0.0, vel)
        acc = np.where(done, 0.0, acc)
        return self.start + pos, vel, acc

    def velocity_transform(self, p):
        """int y'(t) exp(-p t) dt of the move (velocity steps included), vectorised over p."""
        p = np.asarray(p, dtype=complex)
        # Pieces sharing shape and duration (impulse trains) share one profile transform.
        groups = {}
        for piece in self.pieces:
            groups.setdefault((id(piece.shape), piece.tau), []).append(piece)
        total = np.zeros_like(p)
        for (_, tau), pieces in groups.items():
            delays = np.array([piece.t0 for piece in pieces])
            weights = np.array([piece.distance for piece in pieces])
            total = total + impulse_transform(weights, delays, p) \
                * pieces[0].shape.laplace(p * tau)
        if self.smoothing > 0.0:
            total = total * PROFILES['ramp'].laplace(p * self.smoothing)
        return total

    @property
    def velocity_steps(self):
        """[(time, jump in m/s)] of the velocity; empty when smoothed."""
        if self.smoothing > 0.0:
            return []
        steps = {}
        for piece in self.pieces:
            profile = piece.shape
            for t, jump in ((piece.t0, profile.start_jump), (piece.t0 + piece.tau,
                                                             profile.end_jump)):
                if jump:
                    steps[t] = steps.get(t, 0.0) + piece.distance * jump / piece.tau
        return sorted(steps.items())

    def _compute_peaks(self):
        if self._peaks is None:
            edges = [p.t0 + p.tau * b for p in self.pieces for b in p.shape.breakpoints]
            edges += [e + self.smoothing for e in edges]
            t = np.union1d(np.linspace(0.0, self.duration, self._PEAK_SAMPLES), edges)
            t = np.union1d(t, np.maximum(np.asarray(edges) - 1e-12, 0.0))
            pos, vel, acc = self.sample(t)
            peak_acc = math.inf if self.velocity_steps else float(np.max(np.abs(acc)))
            self._peaks = (float(np.min(pos)), float(np.max(pos)),
                           float(np.max(np.abs(vel))), peak_acc)
        return self._peaks

    @property
    def position_range(self):
        return self._compute_peaks()[:2]

    @property
    def peak_velocity(self):
        return self._compute_peaks()[2]

    @property
    def peak_acceleration(self):
        """Peak |acceleration| (m/s^2); inf when the velocity has steps (unsmoothed ramp)."""
        return self._compute_peaks()[3]

    def residual(self, ratio=1.0):
        """Residual swing at w' = ratio * w_n with the design damping (shaping.residual)."""
        return float(residual(self, ratio * self.omega_n, self.damping))

    def summary(self):
        """JSON-ready description of the plan."""
        low, high = self.position_range
        out = {
            'method': self.method,
            'description': METHODS[self.method],
            'start': self.start, 'target': self.target, 'distance': self.distance,
            'duration': self.duration,
            'omega_n': self.omega_n, 'period': 2 * math.pi / self.omega_n,
            'damping': self.damping, 'smoothing': self.smoothing,
            'peak_velocity': self.peak_velocity,
            'peak_acceleration': (None if math.isinf(self.peak_acceleration)
                                  else self.peak_acceleration),
            'velocity_steps': [[t, jump] for t, jump in self.velocity_steps],
            'position_min': low, 'position_max': high,
            'residual_at_design': self.residual(),
        }
        if self.y1 is not None:
            out.update(y1=self.y1, y2=self.y2)
        if self.impulses is not None:
            out['impulse_times'] = [float(v) for v in self.impulses[0]]
            out['impulse_amplitudes'] = [float(v) for v in self.impulses[1]]
        out.update(self.info)
        return out


def _plan_unchecked(spec, limits=None):
    entry = method(spec.method)
    return Plan(spec, entry.build(spec, limits) if entry.limits_aware else entry.build(spec))


def _smallest_passing(spec, limits, name, start):
    """Smallest value of the spec field ``name`` (duration or smoothing) whose plan passes
    ``limits``, or None: doubling from ``start`` to a passing value, then bisection."""
    def passes(value):
        try:
            return not limits.violations(_plan_unchecked(spec.replace(**{name: value})))
        except ValueError:          # MoveRejected, or a value outside the plausible range
            return False
    high = start
    for _ in range(40):
        if passes(high):
            break
        high *= 2.0
        if name == 'smoothing' and high >= spec.duration:
            return None
    else:
        return None
    low = 0.0
    while high - low > 1e-4 * high:
        mid = 0.5 * (low + high)
        if passes(mid):
            high = mid
        else:
            low = mid
    return high


def plan_move(spec, limits=None):
    """Plan ``spec``; with ``limits`` refuse (MoveRejected) a move that violates them, and
    one whose residual cannot be evaluated (residual.check_evaluable)."""
    plan = _plan_unchecked(spec, limits)
    try:
        check_evaluable(plan.omega_n, plan.damping, plan.duration)
    except ValueError as error:
        raise MoveRejected(f'{spec.method} move refused: {error}') from None
    if limits is None:
        return plan
    problems = limits.violations(plan)
    if not problems:
        return plan
    parts = []
    for name, value, limit, excess in problems:
        unit = LIMIT_UNITS[name]
        if math.isinf(value):
            smoothing = _smallest_passing(spec, limits, 'smoothing', 0.01)
            hint = ('no smoothing time passes at this duration' if smoothing is None
                    else f'a smoothing time of {smoothing:.4g} s passes at this duration')
            parts.append(f'{name} {limit:.4g} {unit} exceeded: the velocity steps '
                         f'{[round(j, 4) for _, j in plan.velocity_steps]} m/s need infinite '
                         f'acceleration ({hint})')
        else:
            parts.append(f'{name} {limit:.4g} {unit} exceeded by {excess:.4g} {unit} '
                         f'(plan reaches {value:.4g} {unit})')
    shortest = _smallest_passing(spec, limits, 'duration', spec.duration)
    advice = ('no duration passes' if shortest is None
              else f'shortest duration that passes: {shortest:.4g} s')
    raise MoveRejected(f'{spec.method} move refused: {"; ".join(parts)}; {advice}')
