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

"""The shortest swing-free move under the axis' velocity and acceleration limits, compared.

Yardsticks (docs/design.md §3, "The physical limit"):

* the rigid optimum ``Tr`` — bang-bang (or trapezoid when the velocity limit is hit),
  the fastest move of all, swing-free only by accident;
* the ZV-shaped rigid optimum ``Tr + π/ωd`` (ZVD: ``Tr + 2π/ωd``): convolving the rigid
  optimum with a positive impulse sequence keeps both limits, because the shaped
  acceleration and velocity are convex combinations of shifted copies;
* the numerically time-optimal swing-free profile
  (:mod:`swingfree_ros.shaping.time_optimal`, the LP behind the ``fastest`` methods).

:func:`candidates` makes the move with every method at the shortest duration it can do
under the limits and sets each beside these bounds (``swingfree fastest``).
"""
from dataclasses import dataclass

import numpy as np

from swingfree_ros.estimation.analysis import impulse_residual, residual_vs_ratio
from swingfree_ros.shaping import Limits, MoveSpec, Plan, plan_move, shaper
from swingfree_ros.shaping.parts import require_speed_limits
from swingfree_ros.shaping.time_optimal import (
    damped_frequency, GRID, optimal_parts, rigid_time, Robustness, shaped_rigid_time)


#: ratios ω'/ωn of the comparison tables (docs/beyond.md, ``swingfree fastest``).
RATIOS = (0.9, 1.0, 1.1)
#: impulse shapers compared, each convolved with the cycloid at its shortest feasible length.
SHAPED = ('zv', 'mzv', 'zvd', 'ei', 'zvdd', 'ei2', 'ei3')


@dataclass(frozen=True)
class Candidate:
    """One way to make the move, at the shortest duration it can do under the limits."""

    name: str
    duration: float
    residuals: tuple
    peak_velocity: float
    peak_acceleration: float
    within_limits: bool
    note: str = ''

    def row(self, rigid, optimum):
        """JSON-ready dict with the duration beside Tr and the LP optimum."""
        return {
            'method': self.name, 'duration_s': self.duration,
            'vs_rigid': self.duration / rigid, 'minus_optimum_s': self.duration - optimum,
            'residuals': {f'{r:g}': v for r, v in zip(RATIOS, self.residuals)},
            'peak_velocity': self.peak_velocity,
            'peak_acceleration': None if np.isinf(self.peak_acceleration)
            else self.peak_acceleration,
            'within_limits': self.within_limits, 'note': self.note,
        }


def _from_plan(name, plan, limits, note=''):
    res = tuple(float(r) for r in residual_vs_ratio(plan, RATIOS))
    return Candidate(name, plan.duration, res, plan.peak_velocity, plan.peak_acceleration,
                     not limits.violations(plan), note)


def shortest_plan(spec, limits, low):
    """Shortest plan of ``spec``'s method passing ``limits``: scan up from ``low`` s, bisect.

    A scan, not a plain bisection, because feasibility need not be monotone in the
    duration (the ramp-on-cycloid peak velocity rises again just above τ = tn).
    """
    def passing(duration):
        try:
            plan = plan_move(spec.replace(duration=duration))
        except ValueError:          # MoveRejected, or a duration beyond the plausible range
            return None
        return None if limits.violations(plan) else plan

    previous, duration = low, low
    for _ in range(400):
        plan = passing(duration)
        if plan is not None:
            break
        previous, duration = duration, duration * 1.03
    else:
        return None
    while duration - previous > 1e-4 * duration:
        mid = 0.5 * (previous + duration)
        trial = passing(mid)
        if trial is None:
            previous = mid
        else:
            duration, plan = mid, trial
    return plan


def _rigid_plan(distance, vmax, amax, omega_n, zeta):
    """The rigid optimum as a plan: a pure ramp smoothed over the acceleration time."""
    tr = rigid_time(distance, vmax, amax)
    ramp_time = min(vmax / amax, 0.5 * tr)
    return plan_move(MoveSpec('ramp_custom', duration=tr, distance=distance, y1=0.0,
                              smoothing=ramp_time, omega_n=omega_n, damping=zeta))


def candidates(distance, omega_n, zeta, limits, robustness='zv', grid=GRID):
    """Every candidate of the shortest-move comparison, the LP optimum among them.

    ``limits`` must bound velocity and acceleration (positions are checked if given).
    Returns (Tr, LP-optimal duration, [Candidate]).
    """
    robustness = robustness if isinstance(robustness, Robustness) else \
        Robustness.parse(robustness)
    require_speed_limits(limits, 'the comparison of the shortest moves')
    vmax, amax = limits.max_velocity, limits.max_acceleration
    tr = rigid_time(distance, vmax, amax)
    tn = 2.0 * np.pi / damped_frequency(omega_n, zeta)
    rigid = _rigid_plan(distance, vmax, amax, omega_n, zeta)
    res = tuple(float(r) for r in residual_vs_ratio(rigid, RATIOS))
    # on the limits by construction (the check would trip on rounding)
    rows = [Candidate('rigid optimum (bound)', tr, res, rigid.peak_velocity,
                      rigid.peak_acceleration, True, 'not swing-free')]
    rigid_res = residual_vs_ratio(rigid, RATIOS)
    for name in ('zv', 'zvd'):
        amps, times = shaper(name, omega_n, zeta)
        res = rigid_res * impulse_residual(amps, times, np.asarray(RATIOS) * omega_n, zeta)
        rows.append(Candidate(f'{name}-shaped rigid',
                              shaped_rigid_time(distance, vmax, amax, omega_n, zeta, name),
                              tuple(float(r) for r in res), rigid.peak_velocity,
                              rigid.peak_acceleration, True, 'Tr + shaper'))
    base = dict(distance=distance, omega_n=omega_n, damping=zeta)
    speed_only = Limits(limits.min_position, limits.max_position, vmax)
    plan = shortest_plan(MoveSpec('ramp_cycloid', duration=tr, **base), speed_only,
                         abs(distance) / vmax)
    if plan is not None:
        rows.append(_from_plan('ramp_cycloid', plan, limits,
                               'velocity steps: only the speed limit can be met'))
    best = None
    for fraction in np.linspace(0.02, 0.5, 13):
        spec = MoveSpec('ramp_cycloid', duration=tr + fraction * tn, smoothing=fraction * tn,
                        **base)
        plan = shortest_plan(spec, limits, tr)
        if plan is not None and (best is None or plan.duration < best.duration):
            best = plan
    if best is not None:
        rows.append(_from_plan('ramp_cycloid smoothed', best, limits,
                               f'smoothing {best.smoothing:.3f} s'))
    for name in SHAPED:
        plan = shortest_plan(MoveSpec(name, duration=tr + tn, **base), limits, tr)
        if plan is not None:
            rows.append(_from_plan(f'{name} + cycloid', plan, limits))
    for periods in range(2, 200):
        plan = plan_move(MoveSpec('cycloid', duration=periods * tn, **base))
        if not limits.violations(plan):
            rows.append(_from_plan('cycloid k periods', plan, limits, f'k = {periods}'))
            break
    spec = MoveSpec('fastest', duration=0.0, **base)
    optimum = Plan(spec, optimal_parts(spec, limits, robustness, grid))
    label = 'fastest (LP)' if robustness.kind == 'zv' else f'fastest (LP, {robustness.label()})'
    rows.append(_from_plan(label, optimum, limits,
                           f'grid step {optimum.info["lp_grid_step"]:.4g} s'))
    if robustness.kind == 'zv':
        zvd_plan = Plan(spec, optimal_parts(spec, limits, Robustness('zvd'), grid))
        rows.append(_from_plan('fastest_zvd (LP)', zvd_plan, limits,
                               'zero residual and slope'))
    return tr, optimum.duration, rows
