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
  rule of Fritsch & Butland (1984): zero at the start, at the end and wherever the path
  reverses or pauses (neighbouring segment slopes of opposite sign or zero), else a
  weighted harmonic mean of the neighbouring slopes.  (scipy's ``PchipInterpolator`` uses
  the same rule between its ends but estimates slopes at the ends; the path rests there.)
  Each segment is then monotone between its two waypoints, so the path never overshoots
  a waypoint: waypoints inside the stroke give a path inside the stroke, and a direction
  reversal comes to rest at its waypoint.

The segments are scipy piecewise polynomials: ``CubicHermiteSpline`` for the cubic rules,
``BPoly.from_derivatives`` for the quintic, held as a ``PPoly``.  The interpolated path is
checked against the limits segment by segment at its exact extremes (each segment's ends
and the real roots of its derivative, ``PPoly.roots``).  It is then convolved with the
impulse shaper of the method, ``y(t) = sum_k A_k y_path(t - t_k)``: the trajectory lasts
the last waypoint's time plus the shaper's length, and because the amplitudes are
positive and sum to 1, its position, velocity and acceleration are convex combinations of
the path's, so the limits the path keeps the shaped trajectory keeps as well.

The result is a ``shaping.Plan`` whose one piece per impulse is the path as a normalised
``PiecewisePolynomial`` profile; its velocity transform is closed form per segment, so the
residual swing is ``analysis.residual`` as for any move, relative to a step of the
largest waypoint excursion from the start.
"""
from dataclasses import dataclass, field
import math
from typing import NamedTuple, Optional, Tuple

import numpy as np
from numpy.polynomial.polynomial import polyval
from scipy.interpolate import BPoly, CubicHermiteSpline, PPoly

from swingfree_ros.foundation.validation import finite
from swingfree_ros.shaping import impulse
from swingfree_ros.shaping.impulse import SHAPERS
from swingfree_ros.shaping.methods import method as registry_entry
from swingfree_ros.shaping.moves import Plan, swing_frequency
from swingfree_ros.shaping.parts import MoveRejected, move_damping, move_tolerance, Piece, \
    PlanParts
from swingfree_ros.shaping.profiles import Profile, QUADRATURE_RADIUS, quadrature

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
        set_(self, 'start', finite('start', self.start))
        set_(self, 'points', _checked_points(self.points, self.start))
        set_(self, 'omega_n', swing_frequency(self.omega_n, self.period, self.pendulum))
        set_(self, 'damping', move_damping(self.damping))
        set_(self, 'tolerance', move_tolerance(self.tolerance))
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
        values = [finite(f'point {i} {name}', getattr(p, name)) if getattr(p, name) is not None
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


class PiecewisePolynomial(Profile):
    """A normalised profile made of polynomial segments (a trajectory's interpolated path).

    ``path``: a ``scipy.interpolate.PPoly`` of the position fraction over the normalised
    time, breakpoints from 0 to 1.  Starts at 0 and rests at ``end``, its value at 1.  Not
    smoothed by a plan (its acceleration is finite already), so it has no running integral.
    """

    name = 'piecewise_polynomial'
    description = 'interpolated trajectory (polynomial segments)'

    def __init__(self, path):
        self.path = path
        self.knots = path.x
        self.widths = np.diff(self.knots)
        self.end = float(path(1.0))
        self.breakpoints = tuple(float(k) for k in self.knots)
        self._velocity = path.derivative()
        self._acceleration = self._velocity.derivative()
        # segment j as P_j(u), u = (x - knots[j]) / widths[j] in [0, 1]: P_j'(u) =
        # w_j p'(knots[j] + w_j u), its monomial coefficients (lowest power first) per row
        powers = np.arange(1, self._velocity.c.shape[0] + 1)
        self._local_slopes = self._velocity.c[::-1].T * self.widths[:, None] ** powers

    def position(self, x):
        return self.path(x)

    def velocity(self, x):
        return self._velocity(x)

    def acceleration(self, x):
        return self._acceleration(x)

    def laplace(self, s):
        """int_0^1 p'(x) exp(-s x) dx: per segment ``exp(-s x_j) int_0^1 P_j'(u) e^{-q u} du``
        with ``q = s w_j``; Gauss-Legendre where |q| is small (the closed form cancels
        there), else the closed form ``sum_k (D^(k)(0) - e^{-q} D^(k)(1)) / q^(k+1)``,
        ``D = P_j'``."""
        s = np.asarray(s, dtype=complex)
        q = s[..., None] * self.widths
        near = np.abs(q) < QUADRATURE_RADIUS
        segment = np.where(near, quadrature(self._local_slope, np.where(near, q, 0.0)),
                           self._closed_segments(np.where(near, 1.0, q)))
        return (np.exp(-s[..., None] * self.knots[:-1]) * segment).sum(axis=-1)

    def _local_slope(self, u):
        """P_j'(u) of every segment at the local points u (inside (0, 1)): shape
        (segments, len(u))."""
        widths = self.widths[:, None]
        return widths * self._velocity(self.knots[:-1, None] + widths * np.asarray(u))

    def _closed_segments(self, q):
        """int_0^1 P_j'(u) e^{-q u} du by repeated integration by parts (exact, any q != 0)."""
        rows, decay = self._local_slopes, np.exp(-q)
        total = np.zeros_like(q)
        power = q
        while rows.shape[1]:
            total = total + (rows[:, 0] - decay * rows.sum(axis=1)) / power
            rows = rows[:, 1:] * np.arange(1, rows.shape[1])     # the next derivative
            power = power * q
        return total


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
    """The interpolated path in physical units: ``polynomial``, a PPoly of the position (m)
    over the time from 0 (s), breakpoints at the waypoints' times."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    polynomial: PPoly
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
    if points[0].velocity is None:
        velocities = _monotone_velocities(times, positions)
        polynomial = CubicHermiteSpline(times, positions, velocities)
        interpolation = 'monotone cubic (positions only; velocities chosen, Fritsch-Butland)'
    elif points[0].acceleration is None:
        velocities = np.array([0.0] + [p.velocity for p in points])
        polynomial = CubicHermiteSpline(times, positions, velocities)
        interpolation = 'cubic Hermite (positions and velocities)'
    else:
        velocities = np.array([0.0] + [p.velocity for p in points])
        accelerations = np.array([0.0] + [p.acceleration for p in points])
        polynomial = _quintic_hermite(times, positions, velocities, accelerations)
        interpolation = 'quintic Hermite (positions, velocities and accelerations)'
    labels = ('the start',) + tuple(f'point {i}' for i in range(first, len(spec.points)))
    return _Path(times, positions, velocities, polynomial, labels, interpolation,
                 points[0].velocity is None)


def _quintic_hermite(times, positions, velocities, accelerations):
    """The quintic Hermite segments through the waypoints, as a PPoly.

    One ``BPoly.from_derivatives`` for every segment at once (it would otherwise build
    them one by one in Python): segment j, in its local variable u in [0, 1] (whose k-th
    derivatives are h_j^k times those in t), is component j of one vector-valued segment
    on [0, 1]; Bernstein coefficients stay the same when [0, 1] is mapped onto the
    segment's own interval.
    """
    h = np.diff(times)
    derivatives = list(enumerate((positions, velocities, accelerations)))
    local = BPoly.from_derivatives([0.0, 1.0], [[d[:-1] * h ** k for k, d in derivatives],
                                                [d[1:] * h ** k for k, d in derivatives]])
    return PPoly.from_bernstein_basis(BPoly.construct_fast(local.c[:, 0], times))


def _extreme_candidates(quantity, derivative):
    """Where the segments of ``quantity`` (a PPoly) take their extremes: both ends of each
    segment and the roots of its ``derivative`` inside it.  Arrays (segment, time, value),
    ordered by segment, each segment's start, end and then its interior roots.

    A segment's end is its own polynomial's value there: at a breakpoint the next segment
    may start elsewhere (a cubic path's acceleration steps at its waypoints).
    """
    knots = quantity.x
    count = knots.size - 1
    critical = derivative.roots(discontinuity=False, extrapolate=False)
    within = np.searchsorted(knots, critical, side='right') - 1
    # a root on a breakpoint is an end already; a segment whose derivative is identically
    # zero gives its start and nan (it then has no interior extreme)
    inside = (within < count) & (critical > knots[within])
    each = np.arange(count)
    segment = np.concatenate([each, each, within[inside]])
    time = np.concatenate([knots[:-1], knots[1:], critical[inside]])
    # a PPoly's last coefficient row is each segment's value at its start
    value = np.concatenate([quantity.c[-1],
                            polyval(np.diff(knots), quantity.c[::-1], tensor=False),
                            quantity(critical[inside])])
    order = np.argsort(segment, kind='stable')
    return segment[order], time[order], value[order]


# the path may touch a limit: rounding of the segment polynomials is not an excess
_SLACK = 1e-9
# values this close are the same extreme (a segment's end and the next one's start)
_ROUNDING = 1e-12
_UNITS = {'position': 'm', 'velocity': 'm/s', 'acceleration': 'm/s^2'}


def _refusal(spec, path, limits):
    """The one-line reason ``path`` breaks ``limits`` (worst segment per limit), or None."""
    bounds = [('min_position', 'position', limits.min_position, -1),
              ('max_position', 'position', limits.max_position, 1),
              ('max_velocity', 'velocity', limits.max_velocity, 0),
              ('max_acceleration', 'acceleration', limits.max_acceleration, 0)]
    checked = {quantity for _, quantity, limit, _ in bounds if limit is not None}
    candidates = {}
    polynomial = path.polynomial
    for quantity in ('position', 'velocity', 'acceleration'):
        derivative = polynomial.derivative()
        if quantity in checked:
            candidates[quantity] = _extreme_candidates(polynomial, derivative)
        polynomial = derivative
    parts, need = [], 1.0
    for limit_name, quantity, limit, side in bounds:
        if limit is None:
            continue
        segment, time, value = candidates[quantity]
        if side == -1:
            excess = limit - value
        elif side == 1:
            excess = value - limit
        else:
            excess = np.abs(value) - limit
        scale = max(1.0, abs(limit))
        if excess.max() <= _SLACK * scale:
            continue
        # the first candidate at the worst excess, to rounding (where a waypoint ends one
        # segment and starts the next, the segment that ends there)
        worst = int(np.argmax(excess >= excess.max() - _ROUNDING * scale))
        j, value, t = segment[worst], value[worst], time[worst]
        unit = _UNITS[quantity]
        parts.append(f'{limit_name} {limit:.4g} {unit} exceeded by {excess[worst]:.4g} {unit} '
                     f'on the segment {path.labels[j]} -> {path.labels[j + 1]} '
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
    return _path_plan(spec, path.polynomial, impulses if shaped else None, info)


def segments_plan(spec, times, coefficients, impulses=None, info=None):
    """A Plan of polynomial segments, convolved with ``impulses`` = (times, amplitudes).

    ``times``: the segment boundaries from 0 (s); ``coefficients[j]``: the positions (m)
    on segment j as monomial coefficients in ``u = (t - times[j]) / (times[j + 1] -
    times[j])`` in [0, 1].  ``spec`` gives what a Plan reads (method, start, target,
    distance, omega_n, damping, duration, smoothing = 0).  The residual is relative to a
    step of the largest excursion from the start.
    """
    times = np.asarray(times, dtype=float)
    rows = np.asarray(coefficients, dtype=float)
    # c_k u^k = (c_k / h_j^k) (t - t_j)^k; a PPoly lists the highest power first
    per_second = rows / np.diff(times)[:, None] ** np.arange(rows.shape[1])
    return _path_plan(spec, PPoly(per_second.T[::-1], times), impulses, info)


def _path_plan(spec, path, impulses, info):
    """``segments_plan`` for ``path``, a PPoly of the position (m) over the time from 0 (s)."""
    duration = float(path.x[-1])
    # the row of a PPoly's coefficients multiplies this power of (t - t_j)
    powers = np.arange(path.c.shape[0] - 1, -1, -1)[:, None]
    normalised = path.c * duration ** powers
    normalised[-1] -= spec.start
    scale = float(max(np.max(np.abs(normalised[-1])), abs(spec.distance)))
    profile = PiecewisePolynomial(PPoly.construct_fast(normalised / scale, path.x / duration))
    delays, amplitudes = (np.zeros(1), np.ones(1)) if impulses is None else impulses
    pieces = [Piece(profile, scale * float(a), float(t), duration)
              for a, t in zip(amplitudes, delays)]
    info = dict(info or {}, reference_distance=scale)
    return Plan(spec, PlanParts(pieces, impulses=impulses, info=info, smoothing=0.0,
                                reference_distance=scale))
