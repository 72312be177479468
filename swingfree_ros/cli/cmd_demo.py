"""`swingfree demo`: the paper's move with each method on the ROS graph (default) or offline.

``offline_demo`` (plan, compare, plot) and ``print_demo_table`` are the offline path,
``swingfree demo --offline``; ``ros_demo`` runs the real nodes and measures on the live topics,
then a ZV move planned with a swing period 20 % off, /shaper/identify and the move
re-planned with the identified values.
"""
import json
import math
import os
from pathlib import Path
import subprocess
import sys
import tempfile

import numpy as np

from swingfree_ros import analysis, ros_env
from swingfree_ros.process_group import GRAPH_NODES, ProcessGroup, start_graph
from swingfree_ros.rig import RigParams
from swingfree_ros.shaping import METHODS, SHAPERS, MoveRejected, MoveSpec, plan_move, shaper

RATIOS = np.linspace(0.5, 1.5, 201)
# Plotted (the table has every method): the paper's two methods, the unshaped move and
# a few robust/fast ones, few enough to tell apart.
PLOTTED = ('cycloid', 'ramp_cycloid', 'ramp_custom', 'zv', 'zvd', 'ei', 'ei2', 'fastest')


def paper_move_plan(method, distance, duration, period):
    """The method's plan for the move; a shaper too long for ``duration`` keeps the base
    time ``duration - tn/2`` of the paper's ZV case instead (e.g. ZVDD: 2.1 + 1.1 s)."""
    extra = {'y1': 0.5 * distance} if method == 'ramp_custom' else {}
    spec = MoveSpec(method, duration, distance=distance, period=period, **extra)
    try:
        return plan_move(spec)
    except MoveRejected:
        if method not in SHAPERS:
            raise
        length = shaper(method, spec.omega_n)[1][-1]
        return plan_move(spec.replace(duration=length + duration - period / 2))


def offline_demo(out_dir='out/demo', distance=0.3, duration=1.8, period=1.4, plots=True):
    """Plan the move with every method; return rows of the comparison (and write plots)."""
    plans, rows = {}, []
    for method in METHODS:
        try:
            plan = paper_move_plan(method, distance, duration, period)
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
    from swingfree_ros.reports.plots import pyplot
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


# The ROS demo: the real graph (shaper, simulated axis, controller) over loopback DDS.
ROS_METHODS = ('ramp_cycloid', 'zv', 'zvd', 'ei', 'ramp_custom', 'cycloid')
# The rig's pendulum is undamped: a move that leaves more residual than this would
# spoil the next measurement, so the next method gets a freshly started graph.
CARRY_OVER = 0.02
DEMO_RECORD = ('joint_states', 'setpoint')    # what the table needs; each costs CPU
# SCHED_FIFO priority of the demo's nodes where permitted: other load on the machine
# then does not starve the real-time graph (measured here: tracking errors of cm and
# residuals of 5-80 % under load without it, < 2 mm and the planned residuals with it).
DEMO_RT_PRIORITY = 50
# The shaper, the simulated axis and the controller; GRAPH_NODES adds the recorder.
CONTROL_NODES = [spec for spec in GRAPH_NODES if spec.name != 'recorder_node']


def rt_priority_if_permitted(priority):
    """``priority`` if processes started from here may run under SCHED_FIFO, else 0.

    Probed on a short-lived child, as ProcessGroup sets it on its children.
    """
    child = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(1)'])
    try:
        os.sched_setscheduler(child.pid, os.SCHED_FIFO, os.sched_param(priority))
        return priority
    except (PermissionError, OSError):
        return 0
    finally:
        child.kill()
        child.wait()


def ros_move_duration(method, duration, period):
    """Total time of ``method`` in the ROS demo: shapers keep the base time ``duration -
    tn/2`` of the paper's ZV case (as ``paper_move_plan`` does when a shaper is too long),
    so e.g. ZVD and EI take 1.4 + 1.1 s instead of leaving 0.4 s for the base."""
    if method not in SHAPERS:
        return float(duration)
    return float(shaper(method, 2 * math.pi / period)[1][-1] + duration - period / 2)


def _demo_move(client, method, distance, duration, period, settle):
    """One move on the live graph; a row of the table (or the refusal)."""
    from swingfree_ros.nodes.client import recording_metrics

    start = client.latest['setpoint'][1]
    target = client.target_for(distance)
    values = {'method': method, 'target_m': target, 'period_s': float(period),
              'omega_n_rad_s': 0.0, 'y1_m': 0.5 * (target - start),
              'duration_s': ros_move_duration(method, duration, period)}
    before = client.health()
    try:
        move, recording = client.run_move(values, settle=settle)
    except ValueError as error:
        return {'method': method, 'error': str(error)}
    figures = recording_metrics(move, recording)
    return {'method': method, 'move_id': move['move_id'], 'start': move['start'],
            'target': move['target'], 'duration': move['duration'],
            'planned_residual': move['residual_at_design'],
            **{k: v - before[k] for k, v in client.health().items()}, **figures}


# Identification part: the shaper is told a swing period this many times the demo's before
# identifying, and the re-planned move must leave less than this share of the unshaped
# cycloid's residual.
IDENTIFY_PERIOD_FACTOR = 1.2
IDENTIFY_TARGET_SHARE = 0.05
_IDENTIFICATION = 'identification'     # the item of the demo's queue after the methods


def _demo_identification(client, rows, distance, duration, period, settle, progress):
    """The identification check on the live graph: ZV with a wrong period, /shaper/identify, ZV
    re-planned with the identified values; residuals as shares of the unshaped cycloid's
    (the table's, else a cycloid move run here last)."""
    from swingfree_ros.nodes.client import identify_and_replan, share_of_unshaped

    wrong_period = IDENTIFY_PERIOD_FACTOR * period
    rig_period = RigParams.default().pendulum.period_s
    progress(f'identification: zv planned with period {wrong_period:.3f} s '
             f'({100 * (wrong_period / rig_period - 1):+.0f} % vs the rig\'s {rig_period:.3f} s),'
             ' then /shaper/identify, then zv re-planned with the identified values')
    before = client.health()
    seq = identify_and_replan(
        client, {'method': 'zv', 'period_s': wrong_period, 'omega_n_rad_s': 0.0,
                 'duration_s': ros_move_duration('zv', duration, wrong_period)},
        distance, settle)
    for refused in seq['refused']:
        progress(f'  /shaper/identify (repeated): {refused}')
    success, message = seq['identify']
    progress(f'  /shaper/identify: {message}')
    unshaped = next((r for r in rows if r['method'] == 'cycloid' and 'error' not in r), None)
    source = 'table'
    if unshaped is None:
        unshaped, source = _demo_move(client, 'cycloid', distance, duration, period,
                                      settle), 'measured here'
        if 'error' in unshaped:
            raise ValueError(f'the unshaped cycloid move was refused: {unshaped["error"]}')
    status = seq['diagnostics']

    def measured(pair):
        move, figures = pair
        return {'move_id': move['move_id'], 'duration': move['duration'],
                'omega_n_rad_s': move['omega_n'], 'damping': move['parameters']['damping'],
                'residual_swing_deg': figures['residual_swing_deg'],
                'share_of_unshaped': share_of_unshaped(figures, unshaped),
                'max_tracking_error_m': figures['max_tracking_error_m']}
    result = {
        'assumed_period_s': wrong_period, 'rig_period_s': rig_period,
        'success': success, 'message': message, 'attempts': 1 + len(seq['refused']),
        'omega_n_rad_s': status.get('identified_omega_n_rad_s'),
        'omega_n_std_rad_s': status.get('identified_omega_n_std_rad_s'),
        'damping': status.get('identified_damping'),
        'damping_std': status.get('identified_damping_std'),
        'wrong': measured(seq['wrong']),
        'identified': None if seq['identified'] is None else measured(seq['identified']),
        'unshaped': {'source': source, 'move_id': unshaped['move_id'],
                     'residual_swing_deg': unshaped['residual_swing_deg']},
        'target_share': IDENTIFY_TARGET_SHARE,
        **{k: v - before[k] for k, v in client.health().items()},
    }
    result['passed'] = (result['identified'] is not None and
                        result['identified']['share_of_unshaped'] < IDENTIFY_TARGET_SHARE)
    return result


def ros_demo(methods=ROS_METHODS, distance=0.3, duration=1.8, period=1.4, rate_hz=None,
             settle=3.0, log_dir=None, progress=print, record=True, rt_priority=0,
             identify=True):
    """Run one move per method on the ROS graph, then (``identify``) the identification
    part; rows of measured figures and the identification's.

    The graph is started through swingfree_ros.process_group on a private loopback
    domain (swingfree_ros.ros_env), as `swingfree bringup` does, with the recorder
    (bags as its parameters say) unless ``record`` is false, the nodes under SCHED_FIFO
    if ``rt_priority`` > 0; the figures come from the live topics via
    swingfree_ros.metrics (recording_metrics).
    """
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        raise ValueError(f'unknown method(s) {", ".join(unknown)}; choose from '
                         f'{", ".join(METHODS)}')
    domain_id = ros_env.allocate_domain_id()
    env = ros_env.ros_environment(domain_id)
    log_dir = Path(log_dir) if log_dir else Path(tempfile.mkdtemp(prefix='swingfree_demo_'))
    overrides = {} if rate_hz is None else {'servo_rate_hz': float(rate_hz)}
    saved = dict(os.environ)
    os.environ.clear()
    os.environ.update(env)      # the in-process client joins the same private domain
    queue = list(methods) + ([_IDENTIFICATION] if identify else [])
    try:
        rows, identification = _run_methods(
            env, GRAPH_NODES if record else CONTROL_NODES, queue, overrides, log_dir,
            progress, (distance, duration, period, settle), rt_priority)
    finally:
        os.environ.clear()
        os.environ.update(saved)
        ros_env.release_domain_id(domain_id)
    return {'distance': distance, 'duration': duration, 'period': period,
            'domain_id': domain_id, 'log_dir': str(log_dir), 'rows': rows,
            'identification': identification}


def _run_methods(env, nodes, pending, overrides, log_dir, progress, move, rt_priority):
    """Rows of the methods in ``pending`` and the identification's result (if queued),
    restarting the graph after a swinging move."""
    from swingfree_ros.nodes.client import ShaperClient   # rclpy only for the ROS demo

    rows, identification, graphs = [], None, 0
    while pending:
        graphs += 1
        with ProcessGroup(env, log_dir / f'graph{graphs}', rt_priority) as group:
            children = start_graph(group, nodes=nodes, overrides=overrides)
            scheduling = f'SCHED_FIFO {rt_priority}' if rt_priority else 'normal scheduling'
            progress(f'graph {graphs}: ' + ', '.join(f'{c.name} (pid {c.pid})' for c in children)
                     + f'; {scheduling}; ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}, '
                       f'logs in {group.log_dir}')
            with ShaperClient('swingfree_demo', record=DEMO_RECORD) as client:
                client.wait_for_graph(timeout=60.0)
                while pending:
                    item = pending.pop(0)
                    if item == _IDENTIFICATION:
                        identification = _demo_identification(client, rows, *move, progress)
                        continue
                    row = _demo_move(client, item, *move)
                    rows.append(row)
                    progress(_progress_line(row))
                    if row.get('residual_relative', 0.0) > CARRY_OVER and pending:
                        progress(f'  swing left ({100 * row["residual_relative"]:.1f} %): '
                                 'restarting the graph for the next method')
                        break
            codes = group.stop()
        failed = {name: code for name, code in codes.items() if code != 0}
        if failed:
            raise OSError(f'node(s) exited abnormally: {failed}; logs in {group.log_dir}')
    return rows, identification


def _progress_line(row):
    if 'error' in row:
        return f"{row['method']}: refused: {row['error']}"
    return (f"{row['method']}: {row['start']:.3f} -> {row['target']:.3f} m in "
            f"{row['duration']:.3f} s, residual {100 * row['residual_relative']:.2f} % "
            f"({row['residual_swing_deg']:.2f} deg)")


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
    if result['identification'] is not None:
        print_identification(result['identification'])
    print(f"node logs: {result['log_dir']}")


def print_identification(ident):
    """The identification part: the service's answer and the residuals before/after."""
    print(f"\nIdentification: the shaper is told a swing period of "
          f"{ident['assumed_period_s']:.3f} s, the rig's is {ident['rig_period_s']:.3f} s "
          f"({100 * (ident['assumed_period_s'] / ident['rig_period_s'] - 1):+.1f} %).")
    if ident['omega_n_rad_s'] is not None:
        rig_omega = 2 * math.pi / ident['rig_period_s']
        print(f"/shaper/identify: ωn = {ident['omega_n_rad_s']:.4f} ± "
              f"{ident['omega_n_std_rad_s']:.4f} rad/s (rig {rig_omega:.4f}), "
              f"ζ = {ident['damping']:.4f} ± {ident['damping_std']:.4f}")
    if ident['attempts'] > 1:
        print(f"(identification moves: {ident['attempts']}; the shaper did not trust the "
              f"recording of the first {ident['attempts'] - 1})")
    if not ident['success']:
        print(f"/shaper/identify refused: {ident['message']}")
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


def _run(args):
    if args.offline:
        result = offline_demo(args.out)
        if args.json:
            print(json.dumps(result, indent=2))
        else:
            print_demo_table(result)
        return
    if args.rate is not None and not 10.0 <= args.rate <= 2000.0:
        raise ValueError(f'--rate must be in 10..2000 Hz, got {args.rate:g}')
    if args.settle < 1.8:
        raise ValueError(f'--settle must be >= 1.8 s (one swing period after the fit start), '
                         f'got {args.settle:g}')
    result = ros_demo(args.methods.split(','), rate_hz=args.rate, settle=args.settle,
                      log_dir=args.log_dir, record=not args.no_record,
                      identify=not args.no_identify,
                      rt_priority=(rt_priority_if_permitted(DEMO_RT_PRIORITY)
                                   if args.rt_priority is None else args.rt_priority),
                      progress=(lambda line: None) if args.json
                      else (lambda line: print(line, flush=True)))
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print_ros_table(result)


def register(subparsers):
    parser = subparsers.add_parser(
        'demo', help='run the paper\'s move with each method on the ROS graph and compare',
        description='ROS demo: starts the shaper, simulated axis and controller nodes on a '
                    'private loopback DDS domain, runs the paper\'s 0.3 m / 1.8 s move '
                    '(swing period 1.4 s) once per method through /shaper/start_move, and '
                    'prints the residual swing measured on the live topics; then a zv move '
                    'planned with a period 20 % too long, /shaper/identify and the zv move '
                    're-planned with the identified values (--no-identify: skip). --offline: '
                    'plan every method without ROS, print the table and write plots.')
    parser.add_argument('--offline', action='store_true',
                        help='the offline demo (no ROS): every method planned and plotted')
    parser.add_argument('--methods', default=','.join(ROS_METHODS), metavar='LIST',
                        help=f'ROS demo: comma-separated methods (default: '
                             f'{",".join(ROS_METHODS)})')
    parser.add_argument('--rate', type=float, default=None, metavar='HZ',
                        help='ROS demo: servo rate of every node (default: config/swingfree.yaml)')
    parser.add_argument('--settle', type=float, default=3.0, metavar='S',
                        help='ROS demo: recording time after each move (s, default 3)')
    parser.add_argument('--log-dir', default=None, metavar='DIR',
                        help='ROS demo: node logs (default: a new temporary directory)')
    parser.add_argument('--rt-priority', type=int, default=None, metavar='N',
                        help=f'ROS demo: run the nodes under SCHED_FIFO priority N (1..99; needs '
                             f'root or CAP_SYS_NICE), as servo loops run; 0 = normal scheduling; '
                             f'default {DEMO_RT_PRIORITY} where permitted, else 0')
    parser.add_argument('--no-record', action='store_true',
                        help='ROS demo: without recorder_node (by default it writes bags as '
                             'config/swingfree.yaml says: bags/swingfree_<UTC time>)')
    parser.add_argument('--no-identify', action='store_true',
                        help='ROS demo: skip the identification part (zv with a swing period '
                             f'{IDENTIFY_PERIOD_FACTOR:g} x too long, /shaper/identify, zv '
                             're-planned with the identified values)')
    parser.add_argument('--out', default='out/demo', metavar='DIR',
                        help='--offline: plot directory, default out/demo')
    parser.add_argument('--json', action='store_true', help='print JSON')
    parser.set_defaults(func=_run)
