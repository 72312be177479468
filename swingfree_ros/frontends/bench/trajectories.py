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

"""Speed of trajectory planning (4 and 20 waypoints) and of the online shaper's servo tick."""
import math
import time

import numpy as np

from swingfree_ros.estimation import analysis
from swingfree_ros.frontends.bench.shaping import median_time
from swingfree_ros.shaping import Limits
from swingfree_ros.shaping.online import OnlineShaper
from swingfree_ros.shaping.trajectory import TrajectorySpec, plan_trajectory

DESCRIPTION = 'plan a 4- and a 20-waypoint trajectory; online shaper cost per servo tick'
_LIMITS = Limits(0.0, 0.6, 0.3, 3.0)
_PERIOD = 1.4
_TICKS = 100000


def waypoints(count):
    """``count`` position-only waypoints 0.8 s apart, reversing now and then, in the stroke."""
    return [(0.8 * (k + 1), round(0.3 + 0.2 * math.sin(0.9 * (k + 1)), 4))
            for k in range(count)]


def run(args):
    ratios = np.linspace(0.5, 1.5, 1000)
    print(f'plan a trajectory (positions only, 0.8 s apart, tn {_PERIOD} s, limits checked); '
          'medians:')
    print(f"  {'method':<8} {'points':>6} {'plan':>10} {'+ peaks':>10} {'residual':>10} "
          f"{'sweep 1000':>11} {'reps':>5}")
    for count in (4, 20):
        points = waypoints(count)
        for method in ('cycloid', 'zv', 'zvd', 'ei'):
            spec = TrajectorySpec(method, points, start=0.3, period=_PERIOD)
            planned, reps = median_time(lambda: plan_trajectory(spec, _LIMITS))

            def with_peaks():
                plan = plan_trajectory(spec, _LIMITS)
                return plan.peak_velocity, plan.peak_acceleration

            peaks, _ = median_time(with_peaks)
            plan = plan_trajectory(spec, _LIMITS)
            residual, _ = median_time(plan.residual)
            swept, _ = median_time(lambda: analysis.residual_vs_ratio(plan, ratios))
            print(f'  {method:<8} {count:6d} {1e3 * planned:8.3f}ms {1e3 * peaks:8.3f}ms '
                  f'{1e3 * residual:8.3f}ms {1e3 * swept:9.3f}ms {reps:5d}')
    print(f'online shaper, one tick (500 Hz, a new command every 25 ticks), mean of {_TICKS}:')
    for method in ('cycloid', 'zv', 'zvd', 'ei3'):
        online = OnlineShaper(method, 2 * math.pi / _PERIOD, _LIMITS, 500.0, 0.3)
        tick, command = online.tick, online.command
        t, velocity = 0.0, 0.1
        start = time.perf_counter()
        for k in range(_TICKS):
            t += 0.002
            if k % 25 == 0:
                velocity = -velocity if k % 2000 == 0 else velocity
                command(velocity, t)
            tick(t)
        elapsed = (time.perf_counter() - start) / _TICKS
        print(f'  {method:<8} {len(online.taps):2d} taps  {1e6 * elapsed:6.2f} us/tick '
              f'(loop and commands included)')
