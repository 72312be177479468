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

"""`swingfree bringup`: start the ROS graph without `ros2 launch`.

Each node runs as its own process (``python -m swingfree_ros.ros.nodes.<node> --ros-args
--params-file ...``) in the loopback ROS environment of swingfree_ros.ros.environment, with
one log file per node; ``--composed`` runs the servo nodes in one servo_container
process instead.  Ctrl-C, SIGTERM or SIGHUP stops every node by PID (SIGINT,
then SIGTERM, then SIGKILL) and the exit codes are reported.  If a node dies, the rest
are stopped too: a graph without its controller or sim is not safe to keep running.

On a real rig (``--no-sim``: the rig's driver publishes joint_states, docs/driver.md)
the nodes join the driver's domain with the LAN settings unless ``--loopback`` keeps
them on this computer; ``--no-controller`` and ``--no-record`` leave those out too, as
the launch file's ``sim``, ``controller`` and ``record`` arguments do
(graph.graph_nodes).
"""
import argparse
import json
import os
import signal
import sys
import time
from pathlib import Path

from swingfree_ros.foundation import graph

from swingfree_ros.ros import environment as ros_env
from swingfree_ros.ros.nodes.parameters import SERVO_PRIORITY
from swingfree_ros.foundation.signals import Interrupted
from swingfree_ros.foundation.graph import GRAPH_NODES
from swingfree_ros.ros.launcher import describe_exit, ProcessGroup, rt_priority_if_permitted, \
    start_graph
from swingfree_ros.ros.nodes.parameter_file import check_params_file, default_params_file
from swingfree_ros.rig import hard_limits, load_rig, RigParams


# Longest --duration: a week; a longer run leaves the option out and is stopped by a signal.
MAX_DURATION_S = 7 * 24 * 3600.0


def register(subparsers):
    names = [spec.name for spec in GRAPH_NODES]
    parser = subparsers.add_parser(
        'bringup', help='start the ROS nodes as separate processes (no ros2 launch needed)',
        description='Start the swingfree ROS graph (' + ', '.join(names) + ') as separate '
                    'processes on a private loopback DDS domain; Ctrl-C stops them.')
    parser.add_argument('--params', type=Path, default=None, metavar='YAML',
                        help='ROS parameter file (default: the installed config/swingfree.yaml)')
    parser.add_argument('--rate', type=float, default=None, metavar='HZ',
                        help='servo rate for every node (overrides the parameter file)')
    parser.add_argument('--log-dir', type=Path, default=None, metavar='DIR',
                        help='where the node logs go (default: $ROS_LOG_DIR or ~/.ros/log, '
                             'subdirectory swingfree_bringup_<time>)')
    parser.add_argument('--domain-id', type=int, default=None, metavar='N',
                        help='ROS_DOMAIN_ID (default: a free private one)')
    parser.add_argument('--namespace', default='/', metavar='NS',
                        help='run the rig under this ROS namespace, e.g. /crane_a (every '
                             'topic and service then resolves under it; default: /)')
    parser.add_argument('--nodes', default=','.join(names), metavar='LIST',
                        help=f'comma-separated nodes to start (default: {",".join(names)})')
    parser.add_argument('--duration', type=float, default=None, metavar='S',
                        help='stop by itself after S seconds (scripts, tests)')
    parser.add_argument('--rt-priority', type=int, default=None, metavar='P',
                        help='SCHED_FIFO priority P of every node (0 = normal scheduling); '
                             'default: the nodes\' rt_priority parameters (50 for the servo '
                             'nodes where permitted, else normal scheduling, logged)')
    parser.add_argument('--composed', action='store_true',
                        help='run the servo nodes (axis_sim_node, controller_node, '
                             'shaper_node; those started) in one servo_container process: '
                             'fewer wake-ups per servo period, but a crash takes them together')
    rig = parser.add_argument_group('the rig')
    rig.add_argument('--sim', action=argparse.BooleanOptionalAction, default=True,
                     help='start the simulated axis (default); --no-sim on a real rig, whose '
                          'driver publishes joint_states (docs/driver.md)')
    rig.add_argument('--controller', action=argparse.BooleanOptionalAction, default=True,
                     help="start the package's position controller (default)")
    rig.add_argument('--record', action=argparse.BooleanOptionalAction, default=True,
                     help='start the recorder (default)')
    rig.add_argument('--rig', type=Path, default=None, metavar='YAML',
                     help="the rig file of every node that reads one (rig_file; default: the "
                          "parameter file's, config/rig_default.yaml unless it says otherwise)")
    rig.add_argument('--bag-dir', type=Path, default=None, metavar='DIR',
                     help="the recorder's new bag directory (bag_dir; default: "
                          'bags/swingfree_<UTC time>)')
    rig.add_argument('--use-sim-time', action='store_true',
                     help='every node takes its time from /clock (the simulated axis '
                          'publishes it, if it runs)')
    rig.add_argument('--loopback', action=argparse.BooleanOptionalAction, default=None,
                     help='keep DDS on this computer (default with the simulated axis); '
                          '--no-loopback: discovery on the LAN, no loopback profile (default '
                          'with --no-sim), in the domain of --domain-id or $ROS_DOMAIN_ID')
    parser.add_argument('--json', action='store_true',
                        help='print the start-up information and the exit codes as JSON lines')
    parser.set_defaults(func=_run)


def _select_nodes(text):
    by_name = {spec.name: spec for spec in GRAPH_NODES}
    chosen = [name.strip() for name in text.split(',') if name.strip()]
    unknown = [name for name in chosen if name not in by_name]
    if unknown or not chosen:
        raise ValueError(f'--nodes: unknown node(s) {", ".join(unknown) or "(none given)"}; '
                         f'choose from {", ".join(by_name)}')
    return [by_name[name] for name in chosen]


def _default_log_dir():
    base = Path(os.environ.get('ROS_LOG_DIR') or Path.home() / '.ros' / 'log')
    return base / time.strftime(f'swingfree_bringup_%Y%m%d-%H%M%S_{os.getpid()}')


def _rig_nodes(args):
    """The nodes of --nodes that --sim, --controller and --record leave in."""
    wanted = graph.graph_nodes(args.sim, args.controller, args.record)
    nodes = [spec for spec in _select_nodes(args.nodes) if spec in wanted]
    if not nodes:
        raise ValueError('no node left to start: --nodes and --no-sim/--no-controller/'
                         '--no-record leave out every one')
    return nodes


def _rig_overrides(args, nodes):
    """{param: value} and {node: {param: value}} of the rig options for ``nodes``."""
    names = {spec.name for spec in nodes}
    overrides = {'servo_rate_hz': float(args.rate)} if args.rate is not None else {}
    if args.rig is not None:
        rig_file = args.rig.resolve()
        try:
            rig = load_rig(rig_file)
            hard_limits(rig)
        except (ValueError, OSError) as error:
            raise ValueError(f'--rig: {error}') from None
        if graph.AXIS_SIM_NODE in names and not isinstance(rig, RigParams):
            raise ValueError(f'--rig: {rig_file} holds limits only, no hydraulic model to '
                             'simulate: give --no-sim (a real rig) or a full rig file')
        overrides['rig_file'] = str(rig_file)
    if args.bag_dir is not None:
        if graph.RECORDER_NODE not in names:
            raise ValueError('--bag-dir: no recorder is started (--no-record or --nodes)')
        if args.bag_dir.exists():
            raise ValueError(f'--bag-dir: {args.bag_dir} exists; the recorder writes a new '
                             'bag directory')
        overrides[graph.RECORDER_NODE] = {'bag_dir': str(args.bag_dir.resolve())}
    if args.use_sim_time:
        overrides['use_sim_time'] = True
        if graph.AXIS_SIM_NODE in names:
            overrides[graph.AXIS_SIM_NODE] = {'publish_clock': True}
    return overrides


def _environment(args):
    """(domain id, reserved by this command, loopback, the nodes' environment)."""
    loopback = args.sim if args.loopback is None else args.loopback
    if args.domain_id is not None:
        domain_id, reserved = ros_env.validate_domain_id(args.domain_id), False
    elif loopback:
        domain_id, reserved = ros_env.allocate_domain_id(), True
    else:
        text = os.environ.get('ROS_DOMAIN_ID', '0') or '0'
        try:
            domain_id = ros_env.validate_domain_id(int(text))
        except ValueError:
            raise ValueError(f'$ROS_DOMAIN_ID: must be an integer in 0..232, got {text!r} '
                             '(or give --domain-id)') from None
        reserved = False
    make = ros_env.ros_environment if loopback else ros_env.lan_environment
    return domain_id, reserved, loopback, make(domain_id)


def _run(args):
    nodes = _rig_nodes(args)
    try:
        namespace = graph.normalize_namespace(args.namespace)
    except ValueError as error:
        raise ValueError(f'--namespace: {error}') from None
    if args.rate is not None and not 10.0 <= args.rate <= 2000.0:
        raise ValueError(f'--rate must be in 10..2000 Hz, got {args.rate:g}')
    if args.rt_priority is not None and not 0 <= args.rt_priority <= 99:
        raise ValueError(f'--rt-priority must be in 0..99, got {args.rt_priority}')
    if args.duration is not None and not 0.0 < args.duration <= MAX_DURATION_S:
        raise ValueError(f'--duration must be in (0, {MAX_DURATION_S:g}] s, got '
                         f'{args.duration:g} (leave it out to run until stopped)')
    try:
        params = check_params_file(default_params_file() if args.params is None
                                   else args.params)
    except ValueError as error:
        raise ValueError(f'--params: {error}') from None
    overrides = _rig_overrides(args, nodes)
    domain_id, reserved, loopback, env = _environment(args)
    log_dir = args.log_dir or _default_log_dir()

    # the `swingfree` entry point turns SIGINT, SIGTERM and SIGHUP into Interrupted
    # (foundation.signals.unwind_on_signals): here that is the normal way to stop
    failed, stopped_by = None, None
    try:
        group = ProcessGroup(env, log_dir, args.rt_priority)
    except BaseException:
        if reserved:
            ros_env.release_domain_id(domain_id)
        raise
    try:
        children = start_graph(group, params, nodes, overrides, namespace,
                               composed=args.composed)
        _report_start(args, domain_id, loopback, namespace, params, log_dir, children)
        deadline = None if args.duration is None else time.monotonic() + args.duration
        while deadline is None or time.monotonic() < deadline:
            exited = group.exited()
            if exited:
                failed = exited
                break
            time.sleep(0.1)
    except Interrupted as stop:
        stopped_by = stop.signum
    finally:
        codes = group.stop()
        if reserved:
            ros_env.release_domain_id(domain_id)
    _report_stop(args, codes, failed, stopped_by)
    if failed:
        print('swingfree bringup: error: node(s) exited: '
              + ', '.join(f'{name} ({describe_exit(code)}, log {group.child(name).log_path})'
                          for name, code in failed), file=sys.stderr)
    return 1 if failed or any(code != 0 for code in codes.values()) else 0


def _report_start(args, domain_id, loopback, namespace, params, log_dir, children):
    if args.json:
        print(json.dumps({'event': 'started', 'domain_id': domain_id,
                          'network': 'loopback' if loopback else 'lan',
                          'namespace': namespace, 'params': str(params),
                          'log_dir': str(log_dir),
                          'nodes': {c.name: {'pid': c.pid, 'log': str(c.log_path)}
                                    for c in children}}), flush=True)
        return
    if loopback:
        print(f'ROS_DOMAIN_ID={domain_id} (loopback only: ROS_AUTOMATIC_DISCOVERY_RANGE='
              f'LOCALHOST, {ros_env.PROFILE_FILE})')
    else:
        print(f'ROS_DOMAIN_ID={domain_id} (LAN: ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET, no '
              'loopback profile)')
    print(f'namespace: {namespace}')
    print(f'parameters: {params}')
    print(_scheduling(args.rt_priority))
    for child in children:
        print(f'  {child.name:<16} pid {child.pid:<8} log {child.log_path}')
    print('Ctrl-C stops all nodes.', flush=True)


def _scheduling(priority):
    """One line on how the nodes will be scheduled."""
    wanted = SERVO_PRIORITY.default if priority is None else priority
    normal = 'normal scheduling with their fair_slice_us time slice (default 100 µs)'
    if not wanted:
        return f'scheduling: {normal} (--rt-priority 0)'
    if rt_priority_if_permitted(wanted):
        return f'scheduling: SCHED_FIFO priority {wanted} for the servo nodes'
    return (f'scheduling: SCHED_FIFO {wanted} not permitted here (needs root, CAP_SYS_NICE or '
            f'an rtprio limit): the nodes run with {normal}')


def _report_stop(args, codes, failed, signum):
    reason = (f'{signal.Signals(signum).name} received' if signum else
              'node(s) exited: ' + ', '.join(f'{n} ({describe_exit(c)})' for n, c in failed)
              if failed else 'duration elapsed')
    if args.json:
        print(json.dumps({'event': 'stopped', 'reason': reason, 'exit_codes': codes}), flush=True)
        return
    print(f'stopping ({reason}); exit codes:')
    for name, code in codes.items():
        print(f'  {name:<16} {describe_exit(code)}')
