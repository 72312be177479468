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

"""Shaper recommendation: ranking by worst-case residual over the frequency uncertainty."""
import numpy as np
import pytest

from swingfree_ros.estimation.analysis import residual_vs_ratio
from swingfree_ros.estimation.recommendation import recommend
from swingfree_ros.shaping import Limits, MoveSpec, plan_move

PAPER = MoveSpec('zv', duration=1.8, distance=0.3, period=1.4, start=0.15)
FEW = ['cycloid', 'zv', 'zvd', 'ei', 'ramp_cycloid', 'zvdd']


def test_ten_percent_uncertainty_picks_zvd_at_the_paper_move():
    rec = recommend(PAPER, uncertainty=0.1, methods=FEW)
    assert rec.choice == 'zvd'
    best = rec.ranked[0]
    plan = plan_move(PAPER.replace(method='zvd'))
    assert best.worst_residual == pytest.approx(
        np.max(residual_vs_ratio(plan, np.linspace(0.9, 1.1, 201))))
    assert best.meets_tolerance and 'zvd' in rec.reason
    # ZV is exact at the design frequency but not robust enough for ±10 %
    zv = next(s for s in rec.ranked if s.method == 'zv')
    assert zv.design_residual < 1e-9 and not zv.meets_tolerance
    assert [s.meets_tolerance for s in rec.ranked] == sorted(
        [s.meets_tolerance for s in rec.ranked], reverse=True)
    refused = dict(rec.refused)
    assert 'zvdd' not in refused   # lengthened instead: needs more than 1.8 s
    zvdd = next(s for s in rec.ranked if s.method == 'zvdd')
    assert zvdd.extra_time > 0.3


def test_twenty_percent_uncertainty_picks_ei():
    rec = recommend(PAPER, uncertainty=0.2, methods=FEW)
    assert rec.choice == 'ei'
    assert rec.ranked[0].worst_residual <= 0.05


def test_limits_are_never_broken():
    limits = Limits(0.0, 0.6, 0.3, 3.0)
    rec = recommend(PAPER, limits, uncertainty=0.1, methods=FEW + ['fastest_zvd'])
    for scored in rec.ranked:
        assert scored.peak_velocity <= 0.3 + 1e-12
        assert scored.peak_acceleration <= 3.0 + 1e-12
    ramp = next(s for s in rec.ranked if s.method == 'ramp_cycloid')
    assert 'smoothing' in ramp.note
    lp = next(s for s in rec.ranked if s.method == 'fastest_zvd')
    assert lp.extra_time < 0.0        # the LP needs less than the requested 1.8 s here
    assert rec.choice == 'fastest_zvd'


def test_fastest_needs_limits():
    rec = recommend(PAPER, uncertainty=0.1, methods=['zv', 'fastest'])
    assert [m for m, _ in rec.refused] == ['fastest']


def test_hopeless_requirement_names_the_most_robust():
    rec = recommend(PAPER, uncertainty=0.45, tolerance=0.01, methods=FEW)
    assert not rec.ranked[0].meets_tolerance
    assert 'no method keeps' in rec.reason and rec.choice in rec.reason


@pytest.mark.parametrize('kwargs, match', [
    (dict(uncertainty=0.6), 'uncertainty'), (dict(tolerance=0.0), 'tolerance'),
    (dict(methods=['nope']), 'unknown method'),
])
def test_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        recommend(PAPER, **kwargs)
