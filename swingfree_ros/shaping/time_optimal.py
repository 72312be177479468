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

"""The time-optimal swing-free profile under velocity and acceleration limits (the LP).

A linear program over a piecewise-constant acceleration on a uniform grid of N intervals
(scipy HiGHS), bisected on the duration.  Its constraints are linear in the
accelerations u_k.  With λ = ωn(ζ + i√(1−ζ²)), the swing left after the move is
proportional to C(λ) = ∫ y''(s) e^{λs} ds (the impulse response of paper eq. 13
integrated against the reference acceleration), so

* zero residual:             C(λ) = 0                       (2 real equalities);
* zero residual and slope:   C(λ) = 0 and ∂C/∂ωn = 0        (4 equalities, ZVD-like);
* tolerance band:            e^{−σT}|C(λ_j)|/(ωd_j Y) ≤ tol at frequencies across the band,
  each modulus bounded by a circumscribed 16-gon.

The returned profile's residual is then checked with
:func:`swingfree_ros.shaping.residual.residual_from_transform`, the project's one
definition; a band that fails the check is re-solved tighter.  :func:`optimal_parts`
returns the profile as ``PlanParts``, which ``moves.Plan`` (or ``plan_move`` with a
``fastest`` method) makes a move of.  The method registry
(:mod:`swingfree_ros.shaping.methods`) loads this module only when a ``fastest`` move is
planned; the comparison of every method against this optimum is
:mod:`swingfree_ros.estimation.method_comparison`.
"""
from dataclasses import dataclass
import math

import numpy as np
from scipy import sparse
from scipy.optimize import linprog

from swingfree_ros.foundation.validation import damping_ratio, positive_number
from swingfree_ros.shaping.impulse import shaper
from swingfree_ros.shaping.parts import (
    DURATION_RANGE_S, MoveRejected, Piece, PlanParts, require_speed_limits)
from swingfree_ros.shaping.profiles import Profile
from swingfree_ros.shaping.residual import residual_from_transform

#: LP grid intervals at the ZV-shaped rigid duration (duration resolution ≈ 0.2-0.4 %).
GRID = 256
#: Work bounds of one time-optimal search.  The LP's cost grows faster than its size:
#: timed with time_optimal for the paper's move, 256 intervals take 0.65 s (8 solves),
#: 1024 take 0.6-7 s (11 solves), 4096 take 84 s (12 solves, about 7 s each).  The grid
#: is at most MAX_GRID; the search for a feasible duration stops at MAX_LP_INTERVALS
#: (four times the largest grid; the default grid never gets there: at most about
#: 13 times 256 intervals, at Tr + 6 tn).
MAX_GRID = 1024
MAX_LP_INTERVALS = 4096
_POLYGON = 16


def rigid_time(distance, vmax, amax):
    """Rigid time-optimal duration: 2√(Y/a), or Y/v + v/a once the velocity limit is reached."""
    distance = abs(float(distance))
    _check_positive(vmax=vmax, amax=amax)
    if distance <= vmax ** 2 / amax:
        return 2.0 * np.sqrt(distance / amax)
    return distance / vmax + vmax / amax


def _check_positive(**values):
    for name, value in values.items():
        positive_number(name, value, 'a finite number > 0')


@dataclass(frozen=True)
class Robustness:
    """What "swing-free" must mean: ``zero`` residual, ``zv``-like; ``zvd``: zero residual
    and zero slope w.r.t. ωn; ``band``: residual ≤ ``tolerance`` for ω'/ωn within ±``band``."""

    kind: str = 'zv'
    band: float = 0.0
    tolerance: float = 0.05

    def __post_init__(self):
        if self.kind not in ('zv', 'zvd', 'band'):
            raise ValueError(f"robustness must be 'zv', 'zvd' or 'band:<percent>', "
                             f'got {self.kind!r}')
        if self.kind == 'band' and not 0.0 < self.band < 0.5:
            raise ValueError(f'robustness band must be in (0, 50) %, got {100 * self.band:g} %')
        if not 0.0 < self.tolerance < 1.0:
            raise ValueError(f'residual tolerance must be in (0, 1), got {self.tolerance}')

    @classmethod
    def parse(cls, text, tolerance=0.05):
        """``zv`` | ``zvd`` | ``band:5%`` (or ``band:0.05``)."""
        text = str(text).strip().lower()
        if text.startswith('band:'):
            return cls('band', band=parse_fraction(text[5:], 'robustness band'),
                       tolerance=tolerance)
        return cls(text, tolerance=tolerance)

    def label(self):
        return f'band ±{100 * self.band:g} % ≤ {100 * self.tolerance:g} %' \
            if self.kind == 'band' else self.kind

    def ratios(self, count=9):
        """Frequency ratios ω'/ωn where the band constraint is imposed."""
        return np.linspace(1.0 - self.band, 1.0 + self.band, count)


def parse_fraction(text, name):
    """'10%' → 0.1, '0.1' → 0.1; a clear ValueError otherwise."""
    raw = str(text).strip()
    try:
        value = float(raw[:-1]) / 100.0 if raw.endswith('%') else float(raw)
    except ValueError:
        raise ValueError(f'{name} must be a number or a percentage like 10%, got {text!r}') \
            from None
    if not np.isfinite(value) or value < 0:
        raise ValueError(f'{name} must be >= 0, got {text!r}')
    return value


def shaped_rigid_time(distance, vmax, amax, omega_n, zeta=0.0, robustness='zv'):
    """Tr plus the length of the ZV (π/ωd) or ZVD (2π/ωd) impulse sequence."""
    kind = robustness.kind if isinstance(robustness, Robustness) else robustness
    if kind not in ('zv', 'zvd'):
        raise ValueError(f"shaped rigid optimum needs robustness 'zv' or 'zvd', got {kind!r}")
    return rigid_time(distance, vmax, amax) + float(shaper(kind, omega_n, zeta)[1][-1])


def damped_frequency(omega_n, zeta):
    """ωd = ωn √(1 − ζ²) with both checked."""
    _check_positive(omega_n=omega_n)
    damping_ratio(zeta, 'damping ratio zeta')
    return omega_n * np.sqrt(1.0 - zeta ** 2)


def _residual_rows(edges, omega_n, zeta, derivative=False):
    """Complex row r with C(λ) = r·u for a piecewise-constant u on the given edges."""
    mu = zeta + 1j * np.sqrt(1.0 - zeta ** 2)
    lam = omega_n * mu
    e = np.exp(lam * edges)
    if not derivative:
        return (e[1:] - e[:-1]) / lam
    # ∂/∂ωn ∫ e^{λs} ds = μ ∫ s e^{λs} ds = μ [e^{λs} (s/λ − 1/λ²)]
    primitive = e * (edges / lam - 1.0 / lam ** 2)
    return mu * (primitive[1:] - primitive[:-1])


def _dyadic_step(duration, grid):
    """A power-of-two grid step near duration/grid.

    Grid times j·h are then exact binary fractions: a sample at a grid time lands exactly
    on a node of the profile's interval lookup.
    """
    return float(2.0 ** np.floor(np.log2(duration / grid)))


@dataclass(frozen=True)
class OptimalProfile:
    """Piecewise-constant acceleration ``accel[k]`` on ``[k h, (k+1) h)``; ``distance`` signed."""

    step: float
    accel: np.ndarray
    distance: float
    robustness: Robustness
    lp_solves: int

    @property
    def duration(self):
        return self.step * self.accel.size


def _solve(n, h, y, omega_n, zeta, vmax, amax, robustness, band_tol, span=(None, None)):
    """LP over u_0..u_{n-1}, v_1..v_{n-1}, x_1..x_{n-1}: an acceleration sequence or None.

    ``span`` bounds the position relative to the start (the stroke), None = free.
    """
    m = n - 1
    j = np.arange(n)
    inner = np.arange(1, n)
    # v_{j+1} − v_j − h u_j = 0 and x_{j+1} − x_j − h v_j − h²/2 u_j = 0, j = 0..n−1,
    # with v_0 = v_n = 0, x_0 = 0, x_n = y
    rows = np.concatenate([j, inner - 1, inner,
                           n + j, n + inner, n + inner, n + inner - 1])
    cols = np.concatenate([j, n + inner - 1, n + inner - 1,
                           j, n + inner - 1, n + m + inner - 1, n + m + inner - 1])
    vals = np.concatenate([np.full(n, -h), np.ones(m), -np.ones(m),
                           np.full(n, -0.5 * h * h), np.full(m, -h), -np.ones(m), np.ones(m)])
    dynamics = sparse.csr_matrix((vals, (rows, cols)), shape=(2 * n, n + 2 * m))
    rhs = np.zeros(2 * n)
    rhs[2 * n - 1] = -y
    eq_rows, eq_rhs = [], []
    edges = np.arange(n + 1) * h
    if robustness.kind in ('zv', 'zvd'):
        residual_rows = [_residual_rows(edges, omega_n, zeta)]
        if robustness.kind == 'zvd':
            residual_rows.append(_residual_rows(edges, omega_n, zeta, derivative=True))
        for row in residual_rows:
            row = row / np.max(np.abs(row))
            for part in (row.real, row.imag):
                eq_rows.append(np.concatenate([part, np.zeros(2 * m)]))
                eq_rhs.append(0.0)
    a_eq = sparse.vstack([dynamics] + ([sparse.csr_matrix(np.vstack(eq_rows))] if eq_rows
                                       else []))
    b_eq = np.concatenate([rhs, eq_rhs])
    a_ub = b_ub = None
    if robustness.kind == 'band':
        phis = 2.0 * np.pi * np.arange(_POLYGON) / _POLYGON
        blocks, bounds = [], []
        for ratio in robustness.ratios():
            w = omega_n * ratio
            row = _residual_rows(edges, w, zeta)
            scale = np.max(np.abs(row))
            # residual = e^{−ζωT} |C| / (ω |Y|) ≤ tol, |C| by a circumscribed polygon
            limit = band_tol * y * w * np.exp(zeta * w * n * h) * np.cos(np.pi / _POLYGON)
            blocks.append((np.outer(np.cos(phis), row.real)
                           + np.outer(np.sin(phis), row.imag)) / scale)
            bounds.append(np.full(_POLYGON, limit / scale))
        a_ub = sparse.hstack([sparse.csr_matrix(np.vstack(blocks)),
                              sparse.csr_matrix((len(blocks) * _POLYGON, 2 * m))])
        b_ub = np.concatenate(bounds)
    bounds = [(-amax, amax)] * n + [(-vmax, vmax)] * m + [span] * m
    result = linprog(np.zeros(n + 2 * m), A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq,
                     bounds=bounds, method='highs',
                     options={'primal_feasibility_tolerance': 1e-10})
    return result.x[:n] if result.status == 0 else None


def time_optimal(distance, omega_n, zeta, vmax, amax, robustness='zv', grid=GRID,
                 band_tol=None, span=(None, None)):
    """Shortest swing-free move on a power-of-two grid of about ``grid`` intervals.

    ``vmax`` bounds the speed (both directions: a short optimal move may back up first,
    as the paper's ramp-on-cycloid does for τ < tn); ``span`` = (low, high) bounds the
    position relative to the start (the stroke; None = free).  The grid step is fixed
    first (from the ZV-shaped rigid duration), then the interval count is bisected, so
    the duration is optimal to one grid step (≈ 0.3 % at the default grid).
    """
    robustness = robustness if isinstance(robustness, Robustness) else \
        Robustness.parse(robustness)
    _check_positive(distance=abs(distance), vmax=vmax, amax=amax)
    tn = 2.0 * np.pi / damped_frequency(omega_n, zeta)
    if not 16 <= grid <= MAX_GRID:
        raise ValueError(f'grid must have 16..{MAX_GRID} intervals, got {grid}')
    y = abs(float(distance))
    tr = rigid_time(y, vmax, amax)
    if tr + tn > DURATION_RANGE_S[1]:
        raise ValueError(f'the rigid optimum Tr = {tr:.4g} s plus a swing period {tn:.4g} s '
                         f'is longer than the longest move, {DURATION_RANGE_S[1]:g} s')
    h = _dyadic_step(tr + 0.5 * tn, grid)
    # a sliver below the limits, so rounding in the plan never reads as a violation
    v_lp, a_lp = vmax * (1.0 - _MARGIN), amax * (1.0 - _MARGIN)
    tol = robustness.tolerance if band_tol is None else band_tol

    sign = 1.0 if distance > 0 else -1.0
    low, high = (None if b is None else sign * b for b in span)
    if sign < 0:
        low, high = high, low
    if (low is not None and low > 0.0) or (high is not None and high < y):
        raise ValueError(f'the position span {span} must contain the start (0) and the '
                         f'distance {distance}')
    # between grid nodes the position can overshoot the nodes by at most a h²/8
    slack = _SLACK + amax * h * h / 8.0
    bounds = (None if low is None else low + slack, None if high is None else high - slack)

    def solve(n):
        return _solve(n, h, y, omega_n, zeta, v_lp, a_lp, robustness, tol, bounds)

    lo = int(np.ceil(tr / h)) - 1                      # shorter than Tr: infeasible
    hi = int(np.ceil((tr + (1.0 if robustness.kind == 'zvd' else 0.5) * tn) / h)) + 1
    solves, best = 1, solve(hi)
    while best is None:
        if hi * h > tr + 6.0 * tn:
            raise ValueError(f'no swing-free move found up to {hi * h:.3f} s for '
                             f'{robustness.label()}')
        lo, hi = hi, hi + int(np.ceil(0.25 * tn / h))
        if hi > MAX_LP_INTERVALS:
            raise ValueError(f'no swing-free move found within {MAX_LP_INTERVALS} LP '
                             f'intervals ({lo * h:.3f} s) for {robustness.label()}; a '
                             'smaller grid searches longer moves')
        solves += 1
        best = solve(hi)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        solves += 1
        u = solve(mid)
        if u is None:
            lo = mid
        else:
            hi, best = mid, u
    return OptimalProfile(h, sign * best, sign * y, robustness, solves)


_MARGIN = 1e-6
_SLACK = 1e-9       # m kept off a stroke end (rounding)


class PiecewiseAcceleration(Profile):
    """Normalised rest-to-rest profile (unit distance, unit duration) with a piecewise-
    constant acceleration on n equal intervals: the LP's solution as one shaping piece.

    Sampling is a lookup (the shaper node samples it every servo tick); the velocity
    transform is closed-form per interval, so the residual definition applies unchanged.
    """

    name = 'piecewise_acceleration'
    description = 'piecewise-constant acceleration (time-optimal LP)'

    def __init__(self, accel):
        accel = np.asarray(accel, dtype=float)
        n = accel.size
        h = 1.0 / n
        accel = accel - np.mean(accel)                 # end velocity exactly 0
        vel = np.concatenate([[0.0], np.cumsum(accel) * h])
        pos = np.concatenate([[0.0], np.cumsum(vel[:-1] * h + 0.5 * accel * h * h)])
        # a hair short of 1, so start + distance · p never rounds past a stroke end
        scale = (1.0 - 1e-12) / pos[-1]
        self.n, self.h = n, h
        self.a, self.v, self.p = accel * scale, vel * scale, pos * scale
        self.integral_nodes = np.concatenate([[0.0], np.cumsum(
            self.p[:-1] * h + self.v[:-1] * h * h / 2 + self.a * h ** 3 / 6)])

    def _split(self, x):
        x = np.asarray(x, dtype=float)
        k = np.clip((x * self.n).astype(int), 0, self.n - 1)
        return k, x - k * self.h

    def position(self, x):
        k, tau = self._split(x)
        return self.p[k] + self.v[k] * tau + 0.5 * self.a[k] * tau ** 2

    def velocity(self, x):
        k, tau = self._split(x)
        return self.v[k] + self.a[k] * tau

    def acceleration(self, x):
        k, _ = self._split(x)
        return self.a[k]

    def integral(self, x):
        k, tau = self._split(x)
        return (self.integral_nodes[k] + self.p[k] * tau + self.v[k] * tau ** 2 / 2
                + self.a[k] * tau ** 3 / 6)

    def _needs_quadrature(self, s):
        return np.zeros(np.shape(s), dtype=bool)     # the closed form is exact here

    def _closed_laplace(self, s):
        """Σ_k e^{−s x_k} h [v_k g(q) + a_k h f(q)], q = s h, per interval of
        ∫ (v_k + a_k (x − x_k)) e^{−sx} dx, with g = (1 − e^{−q})/q and
        f = (1 − e^{−q} − q e^{−q})/q² (its series near 0, where it cancels)."""
        s = np.asarray(s, dtype=complex)
        q = s * self.h
        g = -np.expm1(-q) / q
        small = np.abs(q) < 0.1
        qs = np.where(small, q, 0.0)
        series = sum((-qs) ** n * (n + 1) / math.factorial(n + 2) for n in range(10))
        qb = np.where(small, 1.0, q)
        f = np.where(small, series, (-np.expm1(-qb) - qb * np.exp(-qb)) / qb ** 2)
        x = np.arange(self.n) * self.h
        kernel = np.exp(-s[..., None] * x)
        return self.h * (g * (kernel @ self.v[:-1]) + self.h * f * (kernel @ self.a))


def optimal_parts(spec, limits, robustness='zv', grid=GRID):
    """PlanParts of the time-optimal swing-free move of ``spec`` (distance, ωn, ζ) under
    ``limits``: one piece, the LP's profile (what the registry's ``fastest`` methods build).

    A band requirement is checked with the residual over the whole band and re-solved with
    a tighter tolerance until it passes.
    """
    robustness = robustness if isinstance(robustness, Robustness) else \
        Robustness.parse(robustness, spec.tolerance)
    require_speed_limits(limits, 'the time-optimal move')
    if spec.smoothing > 0.0:
        raise MoveRejected('the time-optimal move has bounded acceleration already; '
                           f'smoothing must be 0, got {spec.smoothing}')
    tolerance = robustness.tolerance
    ratios = np.linspace(1.0 - robustness.band, 1.0 + robustness.band, 201)
    for _ in range(8):
        span = tuple(None if p is None else p - spec.start
                     for p in (limits.min_position, limits.max_position))
        profile = time_optimal(spec.distance, spec.omega_n, spec.damping,
                               limits.max_velocity, limits.max_acceleration, robustness,
                               grid, band_tol=tolerance, span=span)
        shape = PiecewiseAcceleration(profile.accel * profile.duration ** 2 / profile.distance)
        info = {'robustness': robustness.label(), 'lp_grid_step': profile.step,
                'lp_intervals': int(profile.accel.size), 'lp_solves': profile.lp_solves}
        parts = PlanParts([Piece(shape, spec.distance, 0.0, profile.duration)], info=info,
                          smoothing=0.0)
        if robustness.kind != 'band':
            return parts
        # the residual of the one piece, as the Plan of these parts will report it
        worst = float(np.max(residual_from_transform(
            lambda p: spec.distance * shape.laplace(p * profile.duration), profile.duration,
            spec.distance, ratios * spec.omega_n, spec.damping)))
        if worst <= robustness.tolerance:
            return parts
        tolerance *= 0.98 * robustness.tolerance / worst
    raise MoveRejected(f'could not meet {robustness.label()} (worst {100 * worst:.2f} %)')
