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

"""The ROS demo's result (swingfree_ros.ros.live.demo.ros_demo) as tables on stdout.

One table of the methods' moves, then the goals part and the identification part if
they ran; a row measured while the machine was overloaded (model time dropped, watchdog
trips) is named with a warning, as its figures are not representative.
"""
import math


def print_ros_table(result):
    print(f"\nROS graph, paper's move: {result['distance']} m, {result['duration']} s (shapers:"
          f" base {result['duration'] - result['period'] / 2:.1f} s + shaper), swing period "
          f"{result['period']} s. Measured on the swing potentiometer after the move; "
          'residual in % of an unshaped step.')
    print(f"{'method':<13} {'total s':>7} {'planned':>8} {'measured':>9} {'residual':>9} "
          f"{'peak':>7} {'track':>7} {'final':>7}")
    print(f"{'':<13} {'':>7} {'res %':>8} {'res %':>9} {'deg':>9} {'deg':>7} "
          f"{'mm':>7} {'mm':>7}")
    for row in result['rows']:
        if 'error' in row:
            print(f"{row['method']:<13} refused: {row['error']}")
            continue
        print(f"{row['method']:<13} {row['duration']:7.3f} "
              f"{100 * row['planned_residual']:8.2f} {100 * row['residual_relative']:9.2f} "
              f"{row['residual_swing_deg']:9.3f} {row['peak_swing_deg']:7.2f} "
              f"{1e3 * row['max_tracking_error_m']:7.2f} "
              f"{1e3 * row['final_position_error_m']:7.2f}")
    for row in result['rows']:
        if row.get('sim_dropped_s', 0.0) > 0.0 or row.get('watchdog_trips', 0) > 0:
            print(f"warning: during {row['method']} the simulated axis dropped "
                  f"{row['sim_dropped_s']:.3f} s of real time and the controller's watchdog "
                  f"tripped {row['watchdog_trips']} times (CPU overload); its figures are not "
                  'representative')
    if result.get('goals') is not None:
        print_goals(result['goals'])
    if result['identification'] is not None:
        print_identification(result['identification'])
    print(f"node logs: {result['log_dir']}")


def print_goals(goals):
    """The goals part: unshaped vs shaped residual of the goal and of the operator."""
    path = ' -> '.join(f'{q:.2f}' for _, q in goals['path'])
    times = ', '.join(f'{t:g}' for t, _ in goals['path'])
    script = ', '.join(f'{v:+.2f} m/s for {t:g} s' if v else f'0 for {t:g} s'
                       for t, v in goals['operator_script'])
    print(f"\nGoals, each from rest at {goals['start']:.2f} m; residual: the free swing after "
          'the motion.')
    print(f"  multi-waypoint goal on the shaper's joint_trajectory: {goals['start']:.2f} -> "
          f'{path} m at {times} s (positions only)')
    print(f"  operator commands on its velocity_command every {goals['operator_period_s']:g} s: "
          f'{script}, then silence')
    print(f"{'':<20} {'shaping':<18} {'total s':>7} {'peak':>7} {'residual':>9} "
          f"{'share of':>9} {'track':>7}")
    print(f"{'':<20} {'':<18} {'':>7} {'deg':>7} {'deg':>9} {'unshaped':>9} {'mm':>7}")
    for label, rows in (('multi-waypoint goal', goals['trajectory']),
                        ('operator commands', goals['operator'])):
        for row in rows:
            name = row['shaping'] + (' (unshaped)' if row['shaping'] == 'cycloid' else '')
            if 'error' in row:
                print(f"{label:<20} {name:<18} refused: {row['error']}")
            else:
                share = row.get('share_of_unshaped')
                share = '' if share is None else f'{100 * share:8.2f}%'
                print(f"{label:<20} {name:<18} {row['duration']:7.3f} "
                      f"{row['peak_swing_deg']:7.2f} {row['residual_swing_deg']:9.3f} "
                      f"{share:>9} {1e3 * row['max_tracking_error_m']:7.2f}")
            label = ''
    for rows in (goals['trajectory'], goals['operator']):
        for row in rows:
            if row.get('sim_dropped_s', 0.0) > 0.0 or row.get('watchdog_trips', 0) > 0:
                print(f"warning: during {row['shaping']} the simulated axis dropped "
                      f"{row['sim_dropped_s']:.3f} s of real time and the controller's "
                      f"watchdog tripped {row['watchdog_trips']} times (CPU overload)")


def print_identification(ident):
    """The identification part: the service's answer and the residuals before/after."""
    print(f"\nIdentification: the shaper is told a swing period of "
          f"{ident['assumed_period_s']:.3f} s, the rig's is {ident['rig_period_s']:.3f} s "
          f"({100 * (ident['assumed_period_s'] / ident['rig_period_s'] - 1):+.1f} %).")
    if ident['omega_n_rad_s'] is not None:
        rig_omega = 2 * math.pi / ident['rig_period_s']
        print(f"identify: ωn = {ident['omega_n_rad_s']:.4f} ± "
              f"{ident['omega_n_std_rad_s']:.4f} rad/s (rig {rig_omega:.4f}), "
              f"ζ = {ident['damping']:.4f} ± {ident['damping_std']:.4f}")
    if not ident['success']:
        print(f"identify refused: {ident['message']}")
    unshaped = ident['unshaped']
    print(f"{'move':<37} {'ωn':>7} {'residual':>9} {'share of':>9}")
    print(f"{'':<37} {'rad/s':>7} {'deg':>9} {'unshaped':>9}")
    lines = [('zv, wrong ωn', ident['wrong']),
             ('zv, re-planned with identified ωn, ζ', ident['identified'])]
    for label, row in lines:
        if row is None:
            print(f'{label:<37} not run: the identification was refused')
            continue
        print(f"{label:<37} {row['omega_n_rad_s']:7.4f} {row['residual_swing_deg']:9.3f} "
              f"{100 * row['share_of_unshaped']:8.2f}%")
    print(f"{'cycloid (unshaped, ' + unshaped['source'] + ')':<37} {'':>7} "
          f"{unshaped['residual_swing_deg']:9.3f} {100.0:8.2f}%")
    target = 100 * ident['target_share']
    if ident['identified'] is None:
        print(f'FAIL: no re-planned move (identification refused); target < {target:g} %')
    else:
        share = 100 * ident['identified']['share_of_unshaped']
        print(f"{'PASS' if ident['passed'] else 'FAIL'}: after one identification move the "
              f'residual is {share:.2f} % of the unshaped cycloid\'s (target < {target:g} %)')
    if ident['sim_dropped_s'] > 0.0 or ident['watchdog_trips'] > 0:
        print(f"warning: during the identification the simulated axis dropped "
              f"{ident['sim_dropped_s']:.3f} s of real time and the controller's watchdog "
              f"tripped {ident['watchdog_trips']} times (CPU overload)")
