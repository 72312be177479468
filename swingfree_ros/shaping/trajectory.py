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

"""Multi-point trajectories of the link (a JointTrajectory goal), interpolated and shaped.

A trajectory is a list of waypoints ``(time_from_start, position[, velocity[,
acceleration]])``; the current position, at rest, is the implicit start at t = 0 and the
last point is a rest point.  The segments between waypoints follow the spline rules of
ros2_controllers' joint_trajectory_controller where those are smooth:

* positions and velocities: cubic Hermite segments (continuous velocity);
* positions, velocities and accelerations: quintic Hermite segments (continuous
  acceleration);
* positions only: the controller interpolates linearly, whose velocity steps need an
  infinite acceleration, which no hydraulic axis follows and no acceleration limit can
  check.  Here the waypoint velocities are chosen instead, by the monotone piecewise-cubic
  rule of Fritsch & Butland (1984, the rule of scipy's ``PchipInterpolator``): zero at the
  start, at the end and wherever the path reverses or pauses (neighbouring segment slopes
  of opposite sign or zero), else a weighted harmonic mean of the neighbouring slopes.
  Each segment is then monotone between its two waypoints, so the path never overshoots
  a waypoint: waypoints inside the stroke give a path inside the stroke, and a direction
  reversal comes to rest at its waypoint.

The interpolated path is checked against the limits segment by segment at its exact
extremes (critical points of each polynomial).  It is then convolved with the impulse
shaper of the method, ``y(t) = sum_k A_k y_path(t - t_k)``: the trajectory lasts the
last waypoint's time plus the shaper's length, and because the amplitudes are positive
and sum to 1, its position, velocity and acceleration are convex combinations of the
path's, so the limits the path keeps the shaped trajectory keeps as well.

The result is a ``shaping.Plan`` whose one piece per impulse is the path as a normalised
``PiecewisePolynomial`` profile; its velocity transform is closed form per segment, so the
residual swing is ``analysis.residual`` as for any move, relative to a step of the
largest waypoint excursion from the start.
"""
from dataclasses import dataclass, field
import math
from typing import NamedTuple, Optional, Tuple

import numpy as np

from swingfree_ros.foundation.validation import finite as _finite
from swingfree_ros.shaping import impulse
from swingfree_ros.shaping.impulse import SHAPERS
from swingfree_ros.shaping.methods import method as registry_entry
from swingfree_ros.shaping.moves import Plan, swing_frequency
from swingfree_ros.shaping.parts import (
    MoveRejected, Piece, PlanParts, move_damping as _damping, move_tolerance as _tolerance)
from swingfree_ros.shaping.profiles import (
    Profile, QUADRATURE_RADIUS as _QUADRATURE_RADIUS, quadrature as _quadrature)

#: the package's unshaped methods: a trajectory planned with one of them runs unshaped.
UNSHAPED_METHODS = ('cycloid', 'poly345')
#: how far (m) a point at t = 0 may lie from the current position (it is taken as the start).
START_TOLERANCE = 1e-3


class Waypoint(NamedTuple):
    """One trajectory point of the link: s from the start, m, m/s, m/s^2."""

    time: float
    position: float
    velocity: Optional[float] = None
    acceleration: Optional[float] = None


def path_shaper(method):
    """The impulse shaper a method applies to a whole path: a SHAPERS name, None if unshaped.

    MoveRejected for a method that only makes point-to-point moves (the ramp methods build
    the move from a ramp and a base profile between two rests; the time-optimal methods
    solve for one rest-to-rest move).
    """
    if method in SHAPERS:
        return method
    if method in UNSHAPED_METHODS:
        return None
    registry_entry(method)          # an unknown name: the registry's refusal
    raise MoveRejected(f'{method} is point-to-point only: a multi-point trajectory needs '
                       f'an impulse shaper ({", ".join(SHAPERS)}) or an unshaped method '
                       f'({", ".join(UNSHAPED_METHODS)})')


@dataclass(frozen=True)
class TrajectorySpec:
    """A requested trajectory; validated on construction (ValueError names the value).

    ``points``: Waypoint or tuples (time, position[, velocity[, acceleration]]) with
    strictly increasing times; velocities for all points or none, accelerations only with
    velocities (the joint_trajectory_controller rule).  A point at t = 0 must be within
    ``START_TOLERANCE`` of ``start`` and at rest; it is taken as the start.  The swing
    frequency as for MoveSpec (exactly one of omega_n, period, pendulum).  ``duration``
    is derived: the last point's time plus the shaper's length.
    """

    method: str
    points: tuple
    start: float = 0.0
    omega_n: Optional[float] = None
    period: Optional[float] = None
    pendulum: Optional[Tuple[float, float, float]] = None
    damping: float = 0.0
    tolerance: float = 0.05
    shaper: Optional[str] = field(init=False, default=None)
    target: float = field(init=False, default=0.0)
    distance: float = field(init=False, default=0.0)
    duration: float = field(init=False, default=0.0)
    smoothing: float = field(init=False, default=0.0)

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, 'start', _finite('start', self.start))
        set_(self, 'points', _checked_points(self.points, self.start))
        set_(self, 'omega_n', swing_frequency(self.omega_n, self.period, self.pendulum))
        set_(self, 'damping', _damping(self.damping))
        set_(self, 'tolerance', _tolerance(self.tolerance))
        set_(self, 'shaper', path_shaper(self.method))
        set_(self, 'target', self.points[-1].position)
        set_(self, 'distance', self.target - self.start)
        set_(self, 'duration', self.base_duration + float(self.impulses()[0][-1]))

    @property
    def base_duration(self):
        """The interpolated path's duration: the last point's time (s)."""
        return self.points[-1].time

    def impulses(self):
        """(times, amplitudes) of the shaper; a single impulse at 0 when unshaped."""
        if self.shaper is None:
            return np.zeros(1), np.ones(1)
        amplitudes, times = impulse.shaper(self.shaper, self.omega_n, self.damping,
                                           self.tolerance)
        return times, amplitudes


def _checked_points(points, start):
    """Waypoints as floats, checked; ValueError naming the point."""
    try:
        points = [Waypoint(*p) for p in points]
    except TypeError:
        raise ValueError('every point must be (time, position[, velocity[, acceleration]])') \
            from None
    if not points:
        raise ValueError('a trajectory needs at least one point')
    out = []
    for i, p in enumerate(points):
        values = [_finite(f'point {i} {name}', getattr(p, name)) if getattr(p, name) is not None
                  else None for name in Waypoint._fields]
        out.append(Waypoint(*values))
        if values[0] < 0.0:
            raise ValueError(f'point {i} time_from_start must be >= 0 s, got {values[0]}')
        if i and values[0] <= out[i - 1].time:
            raise ValueError(f'point {i} time {values[0]:.6g} s is not after point {i - 1} '
                             f'({out[i - 1].time:.6g} s): times must increase strictly')
    for name, needs in (('velocity', None), ('acceleration', 'velocity')):
        given = [getattr(p, name) is not None for p in out]
        if any(given) and not all(given):
            missing = given.index(False)
            raise ValueError(f'point {missing} has no {name} while others have: give '
                             f'{name} for every point or for none')
        if all(given) and needs and any(getattr(p, needs) is None for p in out):
            raise ValueError(f'points with {name} need velocities too')
    last = out[-1]
    for name in ('velocity', 'acceleration'):
        if getattr(last, name):
            raise ValueError(f'the last point (point {len(out) - 1}) must be a rest point: '
                             f'{name} {getattr(last, name)} must be 0')
    if out[0].time == 0.0:
        first = out[0]
        if abs(first.position - start) > START_TOLERANCE:
            raise ValueError(f'point 0 at t = 0 is at {first.position:.6g} m, '
                             f'{abs(first.position - start):.3g} m from the current position '
                             f'{start:.6g} m (at most {START_TOLERANCE:g} m): the link cannot '
                             f'jump there; give it a later time')
        if first.velocity or first.acceleration:
            raise ValueError('point 0 at t = 0 is the start, which is at rest: its velocity '
                             'and acceleration must be 0')
    if max(abs(p.position - start) for p in out) == 0.0 or out[-1].time == 0.0:
        raise ValueError(f'the trajectory goes nowhere: every point is at the start '
                         f'{start:.6g} m')
    return tuple(out)


def _derivative(rows):
    """Rows of monomial coefficients differentiated, in the same layout (last column 0)."""
    out = np.zeros_like(rows)
    out[:, :-1] = rows[:, 1:] * np.arange(1, rows.shape[1])
    return out


class PiecewisePolynomial(Profile):
    """A normalised profile made of polynomial segments (a trajectory's interpolated path).

    ``knots``: segment boundaries in [0, 1] (0 and 1 included); ``coefficients[j, k]``:
    the position fraction on segment j as ``sum_k c_jk u^k`` in the local variable
    ``u = (x - knots[j]) / (knots[j + 1] - knots[j])`` in [0, 1].  Starts at 0 and rests
    at ``end`` (the last segment's end value).  Not smoothed by a plan (its acceleration
    is finite already), so it has no running integral.
    """

    name = 'piecewise_polynomial'
    description = 'interpolated trajectory (polynomial segments)'

    def __init__(self, knots, coefficients):
        self.knots = np.asarray(knots, dtype=float)
        self.coefficients = np.asarray(coefficients, dtype=float)
        self.widths = np.diff(self.knots)
        self.end = float(np.sum(self.coefficients[-1]))
        self.breakpoints = tuple(float(k) for k in self.knots)
        self._d1 = _derivative(self.coefficients)
        self._d2 = _derivative(self._d1)
        self._exponents = np.arange(self.coefficients.shape[1])

    def _local(self, x):
        x = np.asarray(x, dtype=float)
        j = np.clip(np.searchsorted(self.knots, x, side='right') - 1, 0, self.widths.size - 1)
        return j, (x - self.knots[j]) / self.widths[j]

    @staticmethod
    def _horner(rows, u):
        total = np.zeros_like(u)
        for k in range(rows.shape[-1] - 1, -1, -1):
            total = total * u + rows[..., k]
        return total

    def position(self, x):
        j, u = self._local(x)
        return self._horner(self.coefficients[j], u)

    def velocity(self, x):
        j, u = self._local(x)
        return self._horner(self._d1[j], u) / self.widths[j]

    def acceleration(self, x):
        j, u = self._local(x)
        return self._horner(self._d2[j], u) / self.widths[j] ** 2

    def sample(self, x):
        """(position, velocity, acceleration) for any x: 0 before, ``end`` after.

        The segment is located once for all three (a plan samples every servo tick).
        """
        x = np.asarray(x, dtype=float)
        j, u = self._local(np.clip(x, 0.0, 1.0))
        powers = u[..., None] ** self._exponents
        width = self.widths[j]
        inside = (x >= 0.0) & (x < 1.0)
        pos = (self.coefficients[j] * powers).sum(axis=-1)
        vel = (self._d1[j] * powers).sum(axis=-1) / width
        acc = (self._d2[j] * powers).sum(axis=-1) / width ** 2
        return (np.where(x < 0.0, 0.0, np.where(x >= 1.0, self.end, pos)),
                np.where(inside, vel, 0.0), np.where(inside, acc, 0.0))

    def laplace(self, s):
        """int_0^1 p'(x) exp(-s x) dx: per segment ``exp(-s x_j) int_0^1 P_j'(u) e^{-q u} du``
        with ``q = s w_j``; Gauss-Legendre where |q| is small (the closed form cancels
        there), else the closed form ``sum_k (D^(k)(0) - e^{-q} D^(k)(1)) / q^(k+1)``."""
        s = np.asarray(s, dtype=complex)
        q = s[..., None] * self.widths
        near = np.abs(q) < _QUADRATURE_RADIUS
        segment = np.where(near, _quadrature(self._derivative_at, np.where(near, q, 0.0)),
                           self._closed_segments(np.where(near, 1.0, q)))
        return (np.exp(-s[..., None] * self.knots[:-1]) * segment).sum(axis=-1)

    def _derivative_at(self, u):
        """P_j'(u) of every segment at the local points u: shape (segments, len(u))."""
        return self._horner(self._d1[:, None, :], np.asarray(u, dtype=float))

    def _closed_segments(self, q):
        """int_0^1 P_j'(u) e^{-q u} du by repeated integration by parts (exact, any q != 0)."""
        rows, decay = self._d1, np.exp(-q)
        total = np.zeros_like(q)
        power = q
        while rows.shape[1]:
            total = total + (rows[:, 0] - decay * rows.sum(axis=1)) / power
            rows = rows[:, 1:] * np.arange(1, rows.shape[1])
            power = power * q
        return total


def _hermite(q0, q1, v0, v1, a0, a1, h):
    """Monomial coefficients in u in [0, 1] of the cubic (a0, a1 None) or quintic Hermite
    segment from (q0, v0, a0) to (q1, v1, a1) over h seconds."""
    d, s0, s1 = q1 - q0, v0 * h, v1 * h
    if a0 is None:
        return [q0, s0, 3 * d - 2 * s0 - s1, -2 * d + s0 + s1, 0.0, 0.0]
    b0, b1 = a0 * h * h, a1 * h * h
    return [q0, s0, 0.5 * b0,
            10 * d - 6 * s0 - 4 * s1 - 1.5 * b0 + 0.5 * b1,
            -15 * d + 8 * s0 + 7 * s1 + 1.5 * b0 - b1,
            6 * d - 3 * s0 - 3 * s1 - 0.5 * b0 + 0.5 * b1]


def _monotone_velocities(times, positions):
    """Fritsch-Butland waypoint velocities: 0 at both ends, reversals and pauses."""
    h = np.diff(times)
    slope = np.diff(positions) / h
    velocity = np.zeros(len(times))
    for k in range(1, len(times) - 1):
        before, after = slope[k - 1], slope[k]
        if before * after > 0.0:
            w1, w2 = 2 * h[k] + h[k - 1], h[k] + 2 * h[k - 1]
            velocity[k] = (w1 + w2) / (w1 / before + w2 / after)
    return velocity


@dataclass(frozen=True)
class _Path:
    """The interpolated path in physical units: knots (s), segment coefficients (m)."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: Optional[np.ndarray]
    coefficients: np.ndarray
    labels: tuple
    interpolation: str
    chosen_velocities: bool


def _interpolate(spec):
    """The interpolated path of ``spec`` (the module docstring gives the rules)."""
    # a point at t = 0 is the start itself (checked to be within START_TOLERANCE of it)
    first = 1 if spec.points[0].time == 0.0 else 0
    points = spec.points[first:]
    times = np.array([0.0] + [p.time for p in points])
    positions = np.array([spec.start] + [p.position for p in points])
    accelerations = None
    if points[0].velocity is None:
        velocities = _monotone_velocities(times, positions)
        interpolation = 'monotone cubic (positions only; velocities chosen, Fritsch-Butland)'
    else:
        velocities = np.array([0.0] + [p.velocity for p in points])
        interpolation = 'cubic Hermite (positions and velocities)'
        if points[0].acceleration is not None:
            accelerations = np.array([0.0] + [p.acceleration for p in points])
            interpolation = 'quintic Hermite (positions, velocities and accelerations)'
    coefficients = []
    for j in range(len(points)):
        a0, a1 = (None, None) if accelerations is None else accelerations[j:j + 2]
        coefficients.append(_hermite(positions[j], positions[j + 1], velocities[j],
                                     velocities[j + 1], a0, a1, times[j + 1] - times[j]))
    labels = ('the start',) + tuple(f'point {i}' for i in range(first, len(spec.points)))
    return _Path(times, positions, velocities, accelerations, np.array(coefficients), labels,
                 interpolation, points[0].velocity is None)


def _extremes(rows):
    """Per row of monomial coefficients (a polynomial of u in [0, 1]): the lowest value,
    the u at it, the highest value, the u at it; at an end or a real critical point.

    The critical points are the eigenvalues of the derivative's companion matrix, one
    batched eigenvalue call per derivative degree.
    """
    rows = np.asarray(rows, dtype=float)
    count, size = rows.shape
    slope = _derivative(rows)[:, :-1]
    candidates = np.full((count, size + 1), np.nan)
    candidates[:, 0], candidates[:, 1] = 0.0, 1.0
    significant = np.abs(slope) > 1e-12 * np.abs(slope).max(axis=1, keepdims=True)
    degree = np.where(significant.any(axis=1),
                      size - 2 - np.argmax(significant[:, ::-1], axis=1), 0)
    for d in range(1, size - 1):
        chosen = np.nonzero(degree == d)[0]
        if not chosen.size:
            continue
        companion = np.zeros((chosen.size, d, d))
        companion[:, np.arange(1, d), np.arange(d - 1)] = 1.0
        companion[:, :, -1] = -slope[chosen, :d] / slope[chosen, d:d + 1]
        roots = np.linalg.eigvals(companion)
        inside = (np.abs(roots.imag) < 1e-9) & (roots.real > 0.0) & (roots.real < 1.0)
        candidates[chosen, 2:2 + d] = np.where(inside, roots.real, np.nan)
    values = np.zeros_like(candidates)
    for k in range(size - 1, -1, -1):
        values = values * candidates + rows[:, k:k + 1]
    low, high = np.nanargmin(values, axis=1), np.nanargmax(values, axis=1)
    pick = np.arange(count)
    return (values[pick, low], candidates[pick, low], values[pick, high],
            candidates[pick, high])


# the path may touch a limit: rounding of the segment polynomials is not an excess
_SLACK = 1e-9
_UNITS = {'position': 'm', 'velocity': 'm/s', 'acceleration': 'm/s^2'}


def _path_peaks(path):
    """Per quantity: (lowest, time, highest, time) of each segment at its exact extremes."""
    t0, h = path.times[:-1, None], np.diff(path.times)[:, None]
    d1 = _derivative(path.coefficients)
    d2 = _derivative(d1)
    out = {}
    for name, rows in (('position', path.coefficients), ('velocity', d1 / h),
                       ('acceleration', d2 / h ** 2)):
        low, u_low, high, u_high = _extremes(rows)
        out[name] = (low, t0[:, 0] + h[:, 0] * u_low, high, t0[:, 0] + h[:, 0] * u_high)
    return out


def _refusal(spec, path, limits):
    """The one-line reason ``path`` breaks ``limits`` (worst segment per limit), or None."""
    peaks = _path_peaks(path)
    bounds = [('min_position', 'position', limits.min_position, -1),
              ('max_position', 'position', limits.max_position, 1),
              ('max_velocity', 'velocity', limits.max_velocity, 0),
              ('max_acceleration', 'acceleration', limits.max_acceleration, 0)]
    parts, need = [], 1.0
    for limit_name, quantity, limit, side in bounds:
        if limit is None:
            continue
        worst = None
        for j, (low, t_low, high, t_high) in enumerate(zip(*peaks[quantity])):
            if side == -1:
                value, t, excess = low, t_low, limit - low
            elif side == 1:
                value, t, excess = high, t_high, high - limit
            else:
                value, t = (high, t_high) if abs(high) >= abs(low) else (low, t_low)
                excess = abs(value) - limit
            if excess > _SLACK * max(1.0, abs(limit)) and (worst is None or excess > worst[0]):
                worst = (excess, value, t, j)
        if worst is None:
            continue
        excess, value, t, j = worst
        unit = _UNITS[quantity]
        parts.append(f'{limit_name} {limit:.4g} {unit} exceeded by {excess:.4g} {unit} on '
                     f'the segment {path.labels[j]} -> {path.labels[j + 1]} '
                     f'({path.times[j]:.4g}-{path.times[j + 1]:.4g} s): {quantity} '
                     f'{value:.4g} {unit} at {t:.4g} s')
        if side == 0:
            ratio = abs(value) / limit
            need = max(need, ratio if quantity == 'velocity' else math.sqrt(ratio))
    if not parts:
        return None
    advice = ''
    if need > 1.0 and path.chosen_velocities:
        # chosen velocities scale as 1/k, accelerations as 1/k^2 when every time is k times later
        advice = (f'; every time_from_start {math.ceil(need * 1000.0) / 1000.0:g} times '
                  f'later keeps the velocity and acceleration limits')
    return f'{spec.method} trajectory refused: {"; ".join(parts)}{advice}'


def plan_trajectory(spec, limits=None):
    """The trajectory of ``spec`` as a Plan: the interpolated path convolved with the
    method's shaper (the path itself for an unshaped method).

    With ``limits`` (a ``shaping.Limits``) a path over them is refused (MoveRejected, one
    line naming the limit, the segment and the value); the shaped trajectory keeps every
    limit its path keeps.
    """
    path = _interpolate(spec)
    if limits is not None:
        reason = _refusal(spec, path, limits)
        if reason is not None:
            raise MoveRejected(reason)
    shaped = spec.shaper is not None
    impulses = spec.impulses()
    info = {
        'kind': 'trajectory',
        'description': (f'{SHAPERS[spec.shaper].description}, convolved with the interpolated path'
                        if shaped else 'interpolated path, unshaped'),
        'shaper': spec.shaper, 'interpolation': path.interpolation,
        'base_duration': spec.base_duration, 'shaper_duration': float(impulses[0][-1]),
        'knots': [[float(t), float(q), float(v)] for t, q, v in
                  zip(path.times, path.positions, path.velocities)],
    }
    if shaped and SHAPERS[spec.shaper].takes_tolerance:
        info['tolerance'] = spec.tolerance
    return segments_plan(spec, path.times, path.coefficients, impulses if shaped else None,
                         info)


def segments_plan(spec, times, coefficients, impulses=None, info=None):
    """A Plan of polynomial segments, convolved with ``impulses`` = (times, amplitudes).

    ``times``: the segment boundaries from 0 (s); ``coefficients[j]``: the positions (m)
    on segment j as monomial coefficients in ``u`` in [0, 1].  ``spec`` gives what a Plan
    reads (method, start, target, distance, omega_n, damping, duration, smoothing = 0).
    The residual is relative to a step of the largest excursion from the start.
    """
    times = np.asarray(times, dtype=float)
    duration = float(times[-1])
    normalised = np.array(coefficients, dtype=float)
    normalised[:, 0] -= spec.start
    scale = float(np.max(np.abs(normalised[:, 0]).tolist() + [abs(spec.distance)]))
    profile = PiecewisePolynomial(times / duration, normalised / scale)
    delays, amplitudes = (np.zeros(1), np.ones(1)) if impulses is None else impulses
    pieces = [Piece(profile, scale * float(a), float(t), duration)
              for a, t in zip(amplitudes, delays)]
    info = dict(info or {}, reference_distance=scale)
    return Plan(spec, PlanParts(pieces, impulses=impulses, info=info, smoothing=0.0,
                                reference_distance=scale))
