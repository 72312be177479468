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

"""The offline demo (`swingfree demo --offline`): the paper's move planned with every method.

Plans the move (0.3 m in 1.8 s, swing period 1.4 s) with each method, compares the
residual at and beside the design frequency, the 5 % band and the peaks, and plots
the references and the robustness curves.  The time-optimal methods choose their own
duration within limits; the demo gives them the default rig's (the rig the ROS demo
simulates, :func:`demo_limits`).  No ROS here.
"""
import math
from pathlib import Path

import numpy as np

from swingfree_ros.estimation import analysis
from swingfree_ros.rig import axis_limits, RigParams
from swingfree_ros.shaping import (
    METHODS, SHAPERS, MoveRejected, MoveSpec, method as registered, plan_move, shaper)

RATIOS = np.linspace(0.5, 1.5, 201)
# Plotted (the table has every method): the paper's two methods, the unshaped move and
# a few robust/fast ones, few enough to tell apart.
PLOTTED = ('cycloid', 'ramp_cycloid', 'ramp_custom', 'zv', 'zvd', 'ei', 'ei2', 'fastest')


def demo_limits(distance):
    """Limits of the demo's time-optimal moves: the default rig's, for this move's direction."""
    return axis_limits(RigParams.default()).for_move(distance)


def paper_move_plan(method, distance, duration, period, limits=None):
    """The method's plan for the move; a shaper too long for ``duration`` keeps the base
    time ``duration - tn/2`` of the paper's ZV case instead (e.g. ZVDD: 2.1 + 1.1 s).

    ``limits`` are those a limits-aware method (``fastest``) plans within; the others
    are compared at the requested duration, unlimited."""
    extra = {'y1': 0.5 * distance} if method == 'ramp_custom' else {}
    spec = MoveSpec(method, duration, distance=distance, period=period, **extra)
    try:
        return plan_move(spec, limits if registered(method).limits_aware else None)
    except MoveRejected:
        if method not in SHAPERS:
            raise
        length = shaper(method, spec.omega_n)[1][-1]
        return plan_move(spec.replace(duration=length + duration - period / 2))


def offline_demo(out_dir='out/demo', distance=0.3, duration=1.8, period=1.4, plots=True):
    """Plan the move with every method; return rows of the comparison (and write plots)."""
    plans, rows = {}, []
    limits = demo_limits(distance)
    for method in METHODS:
        try:
            plan = paper_move_plan(method, distance, duration, period, limits)
        except ValueError as error:
            rows.append({'method': method, 'error': str(error)})
            continue
        plans[method] = plan
        at = analysis.residual_vs_ratio(plan, [1.0, 0.9, 1.1])
        low, high = analysis.plan_band_width(plan)
        rows.append({
            'method': method, 'duration': plan.duration,
            'residual': float(at[0]), 'residual_0.9': float(at[1]),
            'residual_1.1': float(at[2]),
            'band_5pct': None if math.isnan(low) else [low, high],
            'peak_velocity': plan.peak_velocity,
            'peak_acceleration': (None if math.isinf(plan.peak_acceleration)
                                  else plan.peak_acceleration),
            'swing_deg_at_0.9': float(
                analysis.swing_amplitude_deg(at[1], distance, plan.omega_n)),
        })
    shown = {n: p for n, p in plans.items() if n in PLOTTED}
    files = _plots(shown, Path(out_dir)) if plots else []
    return {'distance': distance, 'duration': duration, 'period': period, 'rows': rows,
            'files': [str(f) for f in files]}


def _plots(plans, out):
    from swingfree_ros.foundation.plots import pyplot
    plt = pyplot()
    out.mkdir(parents=True, exist_ok=True)
    t_end = max(p.duration for p in plans.values()) + 0.2
    t = np.linspace(0.0, t_end, 1500)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for name, plan in plans.items():
        pos, vel, _ = plan.sample(t)
        ax1.plot(t, pos, label=name, lw=1.2)
        ax2.plot(t, vel, lw=1.2)
    ax1.set_ylabel('position (m)')
    ax2.set_ylabel('velocity (m/s)')
    ax2.set_xlabel('time (s)')
    ax1.legend(fontsize=7, ncol=3)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    ax1.set_title('Shaped references for the paper\'s move (ramps step the velocity)',
                  fontsize=10)
    fig.tight_layout()
    trajectories = out / 'trajectories.png'
    fig.savefig(trajectories, dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for name, plan in plans.items():
        ax.plot(RATIOS, 100 * analysis.residual_vs_ratio(plan, RATIOS),
                label=f'{name} ({plan.duration:.2f} s)', lw=1.2)
    ax.axhline(5.0, color='0.5', lw=0.8, ls='--')
    ax.set_xlabel("frequency ratio ω'/ωn")
    ax.set_ylabel('residual swing (% of unshaped step)')
    ax.set_ylim(0, 80)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    robustness = out / 'robustness.png'
    fig.savefig(robustness, dpi=110)
    plt.close(fig)
    return [trajectories, robustness]


def print_demo_table(result):
    print(f"Move: {result['distance']} m in {result['duration']} s, swing period "
          f"{result['period']} s (Alici, Kapucu & Baysec 2000). Residual = swing left after "
          'the move, % of an unshaped step.')
    print(f"{'method':<13} {'total s':>7} {'res@1':>7} {'res@0.9':>8} {'res@1.1':>8} "
          f"{'5 % band':>13} {'v max':>6} {'a max':>7}")
    for row in result['rows']:
        if 'error' in row:
            print(f"{row['method']:<13} not planned: {row['error']}")
            continue
        band = row['band_5pct']
        band = '-' if band is None else f'{band[0]:.3f}-{band[1]:.3f}'
        acc = 'steps' if row['peak_acceleration'] is None else f"{row['peak_acceleration']:.2f}"
        print(f"{row['method']:<13} {row['duration']:7.3f} {100 * row['residual']:6.2f}% "
              f"{100 * row['residual_0.9']:7.2f}% {100 * row['residual_1.1']:7.2f}% "
              f"{band:>13} {row['peak_velocity']:6.3f} {acc:>7}")
    for path in result['files']:
        print(f'wrote {path}')
