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

"""Which shaping method to use for a move when the swing frequency is only roughly known.

Every method of the shaping library's registry is planned for the requested move; each is
scored by its worst-case residual (analysis.residual_vs_ratio, the project's one
definition) over the stated frequency uncertainty ω'/ωn ∈ [1 − u, 1 + u], the move time
it needs beyond the requested one under the limits, and its peak velocity and
acceleration.  The recommendation is the shortest move whose worst case stays within
the tolerance (5 %: the paper's "swing-free" threshold, §3.1); ties go to the gentler
acceleration.  If none does, the most robust one is named and the reason given.
"""
from dataclasses import dataclass
import math

import numpy as np

from swingfree_ros.estimation.analysis import residual_vs_ratio
from swingfree_ros.estimation.method_comparison import shortest_plan
from swingfree_ros.shaping import Limits, MoveRejected, method, plan_move, select_methods

#: methods needing inputs a recommendation cannot choose (ramp_custom needs Y1).
SKIP = ('ramp_custom',)
#: frequency ratios sampled across the uncertainty band.
BAND_POINTS = 201
#: corner-smoothing times tried (fractions of the duration) for moves with velocity steps.
SMOOTHING_FRACTIONS = (0.02, 0.05, 0.1, 0.15, 0.2, 0.3)


@dataclass(frozen=True)
class Scored:
    """One method's figures for the requested move."""

    method: str
    duration: float
    extra_time: float
    worst_residual: float
    design_residual: float
    peak_velocity: float
    peak_acceleration: float
    meets_tolerance: bool
    note: str = ''

    def row(self):
        """JSON-ready dict."""
        return {
            'method': self.method, 'duration_s': self.duration, 'extra_time_s': self.extra_time,
            'worst_residual': self.worst_residual, 'design_residual': self.design_residual,
            'peak_velocity': self.peak_velocity,
            'peak_acceleration': None if math.isinf(self.peak_acceleration)
            else self.peak_acceleration,
            'meets_tolerance': self.meets_tolerance, 'note': self.note,
        }


@dataclass(frozen=True)
class Recommendation:
    """Ranked methods (best first), the choice and the reason in words."""

    ranked: tuple
    refused: tuple
    choice: str
    reason: str
    uncertainty: float
    tolerance: float

    def summary(self):
        """JSON-ready dict."""
        return {'choice': self.choice, 'reason': self.reason,
                'uncertainty': self.uncertainty, 'tolerance': self.tolerance,
                'ranked': [s.row() for s in self.ranked],
                'refused': [{'method': m, 'reason': r} for m, r in self.refused]}


def _passes(spec, limits):
    try:
        plan = plan_move(spec)
    except MoveRejected:
        return None
    return None if limits.violations(plan) else plan


def _has_steps(spec):
    try:
        return bool(plan_move(spec).velocity_steps)
    except MoveRejected:
        return False


def _plan_within(spec, limits):
    """(plan, note): the requested plan; else with the least corner smoothing that passes
    (velocity steps); else the shortest longer one that passes the limits."""
    if method(spec.method).limits_aware:
        return plan_move(spec, limits), 'duration chosen by the LP'
    checked = Limits() if limits is None else limits
    plan = _passes(spec, checked)
    if plan is not None:
        return plan, ''
    if limits is not None and spec.smoothing == 0.0 and _has_steps(spec):
        for fraction in SMOOTHING_FRACTIONS:
            smoothed = _passes(spec.replace(smoothing=fraction * spec.duration), limits)
            if smoothed is not None:
                return smoothed, f'smoothing {smoothed.smoothing:.3f} s to bound acceleration'
    plan = shortest_plan(spec, checked, spec.duration)
    if plan is None:
        raise MoveRejected(f'no {spec.method} move of {spec.duration:g} s or longer passes '
                           'the limits')
    return plan, 'lengthened to pass the limits'


def score(spec, limits=None, uncertainty=0.1, tolerance=0.05):
    """:class:`Scored` figures of ``spec``'s method (raises MoveRejected if impossible)."""
    plan, note = _plan_within(spec, limits)
    ratios = np.linspace(1.0 - uncertainty, 1.0 + uncertainty, BAND_POINTS)
    worst = float(np.max(residual_vs_ratio(plan, ratios)))
    if plan.velocity_steps and not note:
        note = 'velocity steps (infinite acceleration): add smoothing for a real axis'
    return Scored(spec.method, plan.duration, plan.duration - spec.duration, worst,
                  float(residual_vs_ratio(plan, [1.0])[0]), plan.peak_velocity,
                  plan.peak_acceleration, worst <= tolerance, note)


def recommend(spec, limits=None, uncertainty=0.1, tolerance=0.05, methods=None):
    """Rank ``methods`` (default: the whole table) for the move of ``spec``.

    ``spec`` gives distance, duration, ωn and ζ (its method is ignored); ``uncertainty``
    is the relative frequency error to be robust to; ``limits`` (shaping Limits) are
    enforced by lengthening a move, never by breaking them.
    """
    if not 0.0 <= uncertainty < 0.5:
        raise ValueError(f'uncertainty must be in [0, 50) %, got {100 * uncertainty:g} %')
    if not 0.0 < tolerance < 1.0:
        raise ValueError(f'tolerance must be in (0, 100) %, got {100 * tolerance:g} %')
    names = [m for m in select_methods(methods) if m not in SKIP]
    scored, refused = [], []
    for name in names:
        try:
            scored.append(score(spec.replace(method=name), limits, uncertainty, tolerance))
        except MoveRejected as error:
            refused.append((name, str(error)))
    if not scored:
        raise ValueError('no method can make this move: '
                         + '; '.join(f'{m}: {r}' for m, r in refused))
    ranked = sorted(scored, key=lambda s: (not s.meets_tolerance,
                                           s.duration if s.meets_tolerance else 0.0,
                                           s.worst_residual, s.peak_acceleration))
    best = ranked[0]
    band = f'±{100 * uncertainty:g} %'
    if best.meets_tolerance:
        reason = (f'{best.method}: the shortest move ({best.duration:.3f} s) whose residual '
                  f'stays within {100 * tolerance:g} % for any frequency error within {band} '
                  f'(worst {100 * best.worst_residual:.2f} %), peak velocity '
                  f'{best.peak_velocity:.3f} m/s, peak acceleration '
                  f'{_acc(best.peak_acceleration)}')
        if best.extra_time > 1e-9:
            reason += f'; it needs {best.extra_time:.3f} s more than requested'
    else:
        reason = (f'no method keeps the residual within {100 * tolerance:g} % over {band} at '
                  f'this duration; {best.method} is the most robust (worst '
                  f'{100 * best.worst_residual:.2f} %): lengthen the move, or identify the '
                  'frequency better (swingfree identify)')
    return Recommendation(tuple(ranked), tuple(refused), best.method, reason, uncertainty,
                          tolerance)


def _acc(value):
    return 'unbounded (velocity steps)' if math.isinf(value) else f'{value:.3f} m/s²'
