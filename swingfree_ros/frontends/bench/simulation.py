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

"""Speed of the simulated rig: per-tick cost, closed-loop real-time factor, sweep time.

The axis runs inside the 1 kHz ROS node in real time, and offline sweeps run many
closed-loop moves; the target is a real-time factor of at least 20 for the full model
at 1 kHz with 4 RK4 substeps.  Medians over repeats; nothing is asserted.
On a shared machine the wall-clock figures fall when other processes run, so the
closed-loop factor is also given per CPU second of this process (``time.process_time``).
"""
import math
import statistics
import time

import numpy as np

from swingfree_ros.frontends.bench import REPEATS
from swingfree_ros.foundation.params import Int
from swingfree_ros.rig import make_axis, MODELS, RigParams
from swingfree_ros.shaping import MoveSpec, plan_move
from swingfree_ros.servo.simulation import simulate_closed_loop

DESCRIPTION = 'rig model: us per 1 kHz tick, closed-loop real-time factor, 100-point sweep'


#: closed-loop runs of the robustness sweep (each 5 s simulated; 100 take about 10 s)
SWEEP_POINTS = Int('sweep_points', 100, '', 'Closed-loop robustness sweep size.', low=2,
                   high=1000)


def add_arguments(parser):
    group = parser.add_argument_group('bench simulation')
    group.add_argument('--sim-repeats', type=REPEATS.argument, default=5, metavar='N',
                       help='closed-loop runs per model (median), default 5')
    group.add_argument('--sweep-points', type=SWEEP_POINTS.argument, default=100, metavar='N',
                       help='closed-loop robustness sweep size, default 100')
    group.add_argument('--sweep-model', default='quasi_static', choices=sorted(MODELS),
                       help='model of the sweep, default quasi_static')


def _tick_cost(rig, model, ticks=3000):
    """Median microseconds of one 1 ms ``axis.step`` under a moving spool command."""
    axis = make_axis(rig, model)
    samples = []
    for _ in range(3):
        axis.reset()
        start = time.perf_counter()
        for k in range(ticks):
            axis.step(0.3 * math.sin(0.01 * k), 1e-3)
        samples.append((time.perf_counter() - start) / ticks * 1e6)
    return statistics.median(samples)


def _paper_plan(method='ramp_cycloid'):
    return plan_move(MoveSpec(method=method, duration=1.8, distance=0.3, start=0.15,
                              period=1.4))


def _rtf(rig, model, repeats):
    """Median real-time factor of the paper move, per wall second and per CPU second."""
    plan = _paper_plan()
    wall, cpu = [], []
    for seed in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = simulate_closed_loop(plan, rig, model=model, seed=seed)
        wall.append(result.t[-1] / (time.perf_counter() - start))
        cpu.append(result.t[-1] / (time.process_time() - start_cpu))
    return statistics.median(wall), min(wall), max(wall), statistics.median(cpu)


def run(args):
    rig = RigParams.default()
    print(f'rig: {rig.substeps_per_tick} RK4 substeps per 1 ms tick; closed loop = pots + '
          'P controller + axis + recording, paper move (ramp_cycloid, 0.3 m, 1.8 s) + 4.2 s')
    for model in ('full', 'linear', 'quasi_static'):
        cost = _tick_cost(rig, model)
        median, low, high, cpu = _rtf(rig, model, max(1, args.sim_repeats))
        print(f'  {model:<12}  axis.step {cost:5.1f} us/tick   closed-loop real-time factor '
              f'{median:5.1f} wall (min {low:.1f}, max {high:.1f}, {args.sim_repeats} runs), '
              f'{cpu:5.1f} per CPU s')
    plan = _paper_plan()
    ratios = np.linspace(0.7, 1.1, max(2, args.sweep_points))
    start, start_cpu = time.perf_counter(), time.process_time()
    residuals = [simulate_closed_loop(plan, rig, model=args.sweep_model,
                                      true_period=plan.spec.period_n / ratio,
                                      settle_s=3.0).metrics()['residual_relative_true']
                 for ratio in ratios]
    elapsed, cpu = time.perf_counter() - start, time.process_time() - start_cpu
    print(f'  sweep: {ratios.size} closed-loop runs ({args.sweep_model}, true/design '
          f'frequency {ratios[0]:.2f}..{ratios[-1]:.2f}) in {elapsed:.1f} s wall, {cpu:.1f} s '
          f'CPU ({elapsed / ratios.size * 1e3:.0f} ms per run); residual '
          f'{100 * min(residuals):.2f}..{100 * max(residuals):.2f} %')
