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

"""`swingfree fastest`: the shortest swing-free move under the axis limits, and how close each
method gets to it (rigid bound Tr, ZV-shaped rigid Tr + tn/2, LP time optimum)."""
import json
import math

from swingfree_ros.frontends.cli.cmd_plan import add_rig_limits_argument, rig_limits
from swingfree_ros.estimation.method_comparison import candidates, RATIOS
from swingfree_ros.shaping import Limits
from swingfree_ros.shaping.moves import swing_frequency
from swingfree_ros.shaping.time_optimal import GRID, parse_fraction, Robustness

#: the paper's move (docs/design.md §1) and the sweep of the tables in docs/beyond.md.
PAPER_DISTANCE = 0.3
SWEEP = (0.05, 0.1, 0.3, 0.6, 1.0, 2.0)


def register(subparsers):
    parser = subparsers.add_parser(
        'fastest', help='shortest swing-free move under velocity/acceleration limits',
        description='Compare every way of making the move at the shortest duration it can do '
                    'under the limits with the rigid bound Tr and the time-optimal swing-free '
                    'move (a linear program over piecewise-constant acceleration). The limits '
                    'must be given: --max-velocity and --max-acceleration, or --rig [FILE] '
                    '(half the full-spool speed, force-limited acceleration of that rig); '
                    'positions are not checked (kinematic comparison).')
    parser.add_argument('--distance', type=float, default=PAPER_DISTANCE, metavar='M',
                        help='move distance (m), default 0.3 (the paper)')
    freq = parser.add_mutually_exclusive_group()
    freq.add_argument('--period', type=float, metavar='S', help='swing period (s), default 1.4')
    freq.add_argument('--omega', type=float, metavar='RAD_S', help='swing frequency (rad/s)')
    freq.add_argument('--rope-length', type=float, metavar='M',
                      help="rope length (m, hook to the load's centre) of a point mass")
    parser.add_argument('--damping', type=float, default=0.0, metavar='Z',
                        help='swing damping ratio, default 0')
    parser.add_argument('--max-velocity', '--vmax', type=float, metavar='M_S',
                        help='velocity limit (m/s)')
    parser.add_argument('--max-acceleration', '--amax', type=float, metavar='M_S2',
                        help='acceleration limit (m/s^2)')
    add_rig_limits_argument(parser)
    parser.add_argument('--robustness', default='zv', metavar='R',
                        help='requirement of the LP optimum: zv (zero residual), zvd (zero '
                             'residual and slope), band:5%% (residual <= tolerance over '
                             '±5%%); default zv')
    parser.add_argument('--tolerance', default='5%', metavar='T',
                        help='residual tolerance of a band requirement, default 5%%')
    parser.add_argument('--grid', type=int, default=GRID, metavar='N',
                        help=f'LP intervals at the ZV-shaped rigid duration, default {GRID}')
    parser.add_argument('--table', action='store_true',
                        help=f'the comparison tables: the paper\'s move and {SWEEP[0]:g}-'
                             f'{SWEEP[-1]:g} m moves')
    parser.add_argument('--json', action='store_true', help='print JSON')
    parser.set_defaults(func=_run)


def _limits(args, distance):
    """Speed and acceleration limits only: the comparison is kinematic (no stroke)."""
    limits = rig_limits(args, distance)
    return limits if limits is None else \
        Limits(max_velocity=limits.max_velocity, max_acceleration=limits.max_acceleration)


def comparison(distance, omega, zeta, limits, robustness, grid=GRID):
    """JSON-ready comparison of one move."""
    tr, optimum, rows = candidates(distance, omega, zeta, limits, robustness, grid)
    period = 2 * math.pi / omega
    return {
        'distance': distance, 'omega_n': omega, 'period': period, 'damping': zeta,
        'max_velocity': limits.max_velocity, 'max_acceleration': limits.max_acceleration,
        'robustness': robustness.label(), 'rigid_bound_s': tr,
        'zv_shaped_rigid_s': tr + period / 2, 'time_optimal_s': optimum,
        'ratios': list(RATIOS), 'candidates': [c.row(tr, optimum) for c in rows],
    }


def _run(args):
    if args.omega is not None:
        omega = args.omega
    elif args.rope_length is not None:
        omega = swing_frequency(rope_length=args.rope_length)
    else:
        period = 1.4 if args.period is None else args.period
        if not period > 0:
            raise ValueError(f'--period must be > 0 s, got {period}')
        omega = 2 * math.pi / period
    robustness = Robustness.parse(args.robustness, parse_fraction(args.tolerance, '--tolerance'))
    distances = SWEEP if args.table else (args.distance,)
    if any(d == 0 for d in distances):
        raise ValueError('--distance must be non-zero')
    results = [comparison(d, omega, args.damping, _limits(args, d), robustness, args.grid)
               for d in distances]
    if args.json:
        print(json.dumps(results if args.table else results[0], indent=2))
        return
    for result in results:
        print_comparison(result)
        print()
    if args.table:
        print_sweep(results)


def print_comparison(result):
    """One move: each candidate's duration beside Tr and the LP optimum."""
    ratios = '  '.join(f'res@{r:g}' for r in result['ratios'])
    print(f'move {result["distance"]:g} m, period {result["period"]:.4g} s, damping '
          f'{result["damping"]:g}; limits {result["max_velocity"]:.4g} m/s, '
          f'{result["max_acceleration"]:.4g} m/s²; LP requirement {result["robustness"]}')
    print(f'rigid bound Tr = {result["rigid_bound_s"]:.3f} s, ZV-shaped rigid Tr + tn/2 = '
          f'{result["zv_shaped_rigid_s"]:.3f} s, time-optimal swing-free (LP) = '
          f'{result["time_optimal_s"]:.3f} s')
    header = (f'{"method":<28} {"duration":>8} {"/Tr":>6} {"-LP":>7}  {ratios}  '
              f'{"peak v":>6} {"peak a":>7} ok  note')
    print(header)
    print('-' * len(header))
    for row in result['candidates']:
        res = '  '.join(f'{100 * v:6.2f}%' for v in row['residuals'].values())
        acc = '  steps' if row['peak_acceleration'] is None else f'{row["peak_acceleration"]:7.3f}'
        print(f'{row["method"]:<28} {row["duration_s"]:7.3f}s {row["vs_rigid"]:6.3f} '
              f'{row["minus_optimum_s"]:+6.3f}s  {res}  {row["peak_velocity"]:6.3f} {acc} '
              f'{"yes" if row["within_limits"] else " no"}  {row["note"]}')


def print_sweep(results):
    """Across the sweep: durations (s, /Tr) and residuals (%) at ω'/ωn = 0.9 / 1.0 / 1.1."""
    names = [row['method'] for row in results[0]['candidates']]
    head = ''.join(f'{r["distance"]:>16g} m' for r in results)
    ratios = '/'.join(f'{r:g}' for r in results[0]['ratios'])
    print(f'{"duration s (/Tr)":<28}{head}')
    for name in names:
        print(f'{name:<28}' + ''.join(_cell(result, name, _duration) for result in results))
    print(f'\n{"residual % at " + ratios:<28}{head}')
    for name in names:
        print(f'{name:<28}' + ''.join(_cell(result, name, _residuals) for result in results))


def _duration(row):
    return f'{row["duration_s"]:.3f} ({row["vs_rigid"]:.2f})'


def _residuals(row):
    return '/'.join(f'{100 * v:.1f}' for v in row['residuals'].values())


def _cell(result, name, text):
    row = next((c for c in result['candidates'] if c['method'] == name), None)
    return f'{"-" if row is None else text(row):>18}'
