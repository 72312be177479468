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

"""Speed of the shaping library: planning one move, a 1000-ratio robustness sweep."""
import time

import numpy as np

from swingfree_ros.estimation import analysis
from swingfree_ros.frontends.reports.demo import demo_limits, paper_move_plan
from swingfree_ros.shaping import METHODS

DESCRIPTION = 'plan one move per method; 1000-ratio residual sweep over all methods'
# Enough repetitions for a stable median, bounded in wall time per figure.
_REPEATS = 200
_BUDGET_S = 1.0


def median_time(function, repeats=_REPEATS, budget_s=_BUDGET_S):
    """(median seconds, repetitions) of ``function()``: up to ``repeats`` calls, and only as
    many as fit in ``budget_s`` of wall time (None: no budget) once three have run."""
    times = []
    deadline = float('inf') if budget_s is None else time.perf_counter() + budget_s
    while len(times) < repeats and (len(times) < min(3, repeats)
                                    or time.perf_counter() < deadline):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return float(np.median(times)), len(times)


def run(args):
    move = dict(distance=0.3, duration=1.8, period=1.4, limits=demo_limits(0.3))
    ratios = np.linspace(0.5, 1.5, 1000)
    print('plan one move (0.3 m, 1.8 s, tn 1.4 s; longer shapers 1.1 s + shaper) and sweep '
          'its residual over 1000 ratios; medians:')
    print(f"  {'method':<13} {'plan_move':>11} {'+ peaks':>11} {'sweep':>10} {'reps':>5}")
    plans = {}
    for method in METHODS:
        plan_only, reps = median_time(lambda: paper_move_plan(method, **move))

        def with_peaks():
            plan = paper_move_plan(method, **move)
            return plan.peak_velocity, plan.peak_acceleration

        plan_peaks, _ = median_time(with_peaks)
        plan = plans[method] = paper_move_plan(method, **move)
        swept, _ = median_time(lambda: analysis.residual_vs_ratio(plan, ratios))
        print(f'  {method:<13} {1e3 * plan_only:9.3f}ms {1e3 * plan_peaks:9.3f}ms '
              f'{1e3 * swept:8.3f}ms {reps:5d}')

    def sweep():
        return [analysis.residual_vs_ratio(plan, ratios) for plan in plans.values()]

    elapsed, reps = median_time(sweep)
    print(f'robustness sweep, 1000 ratios x all {len(plans)} methods: {1e3 * elapsed:.2f} ms '
          f'(median of {reps})')
