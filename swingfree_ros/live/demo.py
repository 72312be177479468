"""The ROS demo (`swingfree demo`): the paper's move with each method on the live graph.

The graph (shaper, simulated axis, controller, recorder) is started through
swingfree_ros.process_group on a private loopback domain, as `swingfree bringup`
does; each method's move is requested through the shaper's interface and measured
on the live topics (swingfree_ros.metrics).  Then the identification part: a ZV move
planned with a swing period 20 % off, the shaper's identify service, and the move
re-planned with the identified values.

rclpy (through swingfree_ros.live.client) is imported only when the demo runs, so
the `swingfree` command line can read this module's defaults without ROS.
"""
import math
import os
from pathlib import Path
import tempfile

from swingfree_ros import ros_env
from swingfree_ros.process_group import GRAPH_NODES, ProcessGroup, start_graph
from swingfree_ros.rig import RigParams
from swingfree_ros.shaping import select_methods, SHAPERS, shaper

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


def ros_move_duration(method, duration, period):
    """Total time of ``method`` in the ROS demo: shapers keep the base time ``duration -
    tn/2`` of the paper's ZV case (as ``paper_move_plan`` does when a shaper is too long),
    so e.g. ZVD and EI take 1.4 + 1.1 s instead of leaving 0.4 s for the base."""
    if method not in SHAPERS:
        return float(duration)
    return float(shaper(method, 2 * math.pi / period)[1][-1] + duration - period / 2)


def _demo_move(client, method, distance, duration, period, settle):
    """One move on the live graph; a row of the table (or the refusal)."""
    from swingfree_ros.live.client import recording_metrics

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


# The identification part: the shaper is told a swing period this many times the demo's,
# and the re-planned move must leave less than this share of the unshaped cycloid's residual.
IDENTIFY_PERIOD_FACTOR = 1.2
IDENTIFY_TARGET_SHARE = 0.05
_IDENTIFICATION = 'identification'     # the item of the demo's queue after the methods


def _demo_identification(client, rows, distance, duration, period, settle, progress):
    """The identification check on the live graph: ZV with a wrong period, the shaper's
    identify service, ZV re-planned with the identified values; residuals as shares of the
    unshaped cycloid's (the table's, else a cycloid move run here last)."""
    from swingfree_ros.live.client import identify_and_replan, share_of_unshaped

    wrong_period = IDENTIFY_PERIOD_FACTOR * period
    rig_period = RigParams.default().pendulum.period_s
    progress(f'identification: zv planned with period {wrong_period:.3f} s '
             f'({100 * (wrong_period / rig_period - 1):+.0f} % vs the rig\'s {rig_period:.3f} s),'
             ' then the shaper\'s identify, then zv re-planned with the identified values')
    before = client.health()
    seq = identify_and_replan(
        client, {'method': 'zv', 'period_s': wrong_period, 'omega_n_rad_s': 0.0,
                 'duration_s': ros_move_duration('zv', duration, wrong_period)},
        distance, settle)
    success, message = seq['identify']
    progress(f'  identify: {message}')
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
        'success': success, 'message': message,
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
    methods = select_methods(methods)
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
    from swingfree_ros.live.client import ShaperClient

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
