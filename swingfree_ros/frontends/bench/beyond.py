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

"""Identification and time-optimal planning: how long they take (figures, no assertions).

- identification: :func:`estimate_swing` on 3 s of 1 kHz quantised signal (synthetic
  damped swing through a 12-bit potentiometer model), median of repeats; and one
  closed-loop identification move on the simulated rig (simulation + estimate);
- LP: :func:`time_optimal` for the paper's move (0.3 m, tn = 1.4 s) on the default rig's
  limits, per robustness requirement: wall time of the whole bisection, LP solves,
  grid size, and the duration found.
"""
import math
import time

import numpy as np

from swingfree_ros.frontends.bench import REPEATS
from swingfree_ros.frontends.bench.shaping import median_time
from swingfree_ros.estimation.identification import plan_identification_move
from swingfree_ros.estimation.swing_estimate import estimate_swing
from swingfree_ros.rig import axis_limits, Potentiometers, RigParams
from swingfree_ros.shaping.time_optimal import rigid_time, time_optimal

DESCRIPTION = 'identification (fit, closed-loop move) and time-optimal LP solve times'


def add_arguments(parser):
    group = parser.add_argument_group('beyond')
    group.add_argument('--beyond-repeats', type=REPEATS.argument, default=5, metavar='N',
                       help='repeats per identification figure (default 5)')


def run(args):
    repeats = max(1, getattr(args, 'beyond_repeats', 5))
    rig = RigParams.default()
    pots = Potentiometers(rig, seed=1)
    omega = rig.pendulum.omega_n
    t = np.arange(0.0, 3.0, 1e-3)
    theta = np.radians(4.0) * np.cos(omega * t + 0.3)
    measured = np.array([pots.measure(0.15, th)[1] for th in theta])
    seconds, _ = median_time(lambda: estimate_swing(t, measured), repeats, budget_s=None)
    estimate = estimate_swing(t, measured)
    print(f'estimate_swing, 3000 samples: {1e3 * seconds:.1f} ms (median of {repeats}); '
          f'omega_n error {100 * (estimate.omega_n / omega - 1):+.4f} %')

    from swingfree_ros.servo.control import ControllerGains
    from swingfree_ros.servo.simulation import simulate_closed_loop
    limits = axis_limits(rig)
    start = time.perf_counter()
    plan = plan_identification_move(1.2 * omega, rig.cylinder.start_position_m,
                                    limits.for_move(1.0))
    sim = simulate_closed_loop(plan, rig, ControllerGains.for_rig(rig), settle_s=3.35)
    t_from = sim.move_start + plan.duration + 0.3
    estimate = estimate_swing(sim.t, sim.theta_measured, t_from, t_from + 3.0)
    seconds = time.perf_counter() - start
    print(f'closed-loop identification (guess +20 %, {sim.t[-1]:.2f} s simulated): '
          f'{seconds:.2f} s wall; omega_n error {100 * (estimate.omega_n / omega - 1):+.4f} %, '
          f'trusted {estimate.trusted}')

    lim = limits.for_move(0.3)
    omega_paper = 2 * math.pi / 1.4
    tr = rigid_time(0.3, lim.max_velocity, lim.max_acceleration)
    print(f'LP, 0.3 m, tn 1.4 s, limits {lim.max_velocity:.3f} m/s {lim.max_acceleration:.1f} '
          f'm/s^2, Tr = {tr:.3f} s:')
    for robustness in ('zv', 'zvd', 'band:10%'):
        start = time.perf_counter()
        profile = time_optimal(0.3, omega_paper, 0.0, lim.max_velocity, lim.max_acceleration,
                               robustness)
        seconds = time.perf_counter() - start
        print(f'  {robustness:<9} {seconds:6.3f} s wall, {profile.lp_solves} LP solves '
              f'({1e3 * seconds / profile.lp_solves:.0f} ms each), {profile.accel.size} '
              f'intervals of {1e3 * profile.step:.2f} ms, duration {profile.duration:.3f} s')
