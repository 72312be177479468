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

"""Rigs under namespaces over real DDS: the parameter file's node sections apply there,
two complete graphs share one domain and move at once without a message crossing over,
a namespaced bag compares, and `swingfree bringup --namespace` puts its nodes there.

The two rigs differ in their true swing period (1.4 s and 1.8 s on the simulated axes),
and each shaper is told its own: a ZV move leaves a residual below 1 % only on the rig
whose period it was planned for, so a measurement, setpoint or command of the other
rig reaching a node would show there as well as in the graph and the counts.
"""
import concurrent.futures
import contextlib
import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from swingfree_ros.foundation import graph
from swingfree_ros.bags.compare import compare_bags
from swingfree_ros.bags.reader import open_bag
from swingfree_ros.estimation.metrics import recording_metrics
from swingfree_ros.ros.live.client import ShaperClient
from swingfree_ros.ros.live.scenarios import run_move
from swingfree_ros.foundation.graph import GRAPH_NODES
from swingfree_ros.ros.launcher import ProcessGroup, start_graph
from swingfree_ros.ros.nodes.parameter_file import default_params_file
from swingfree_ros.rig import RigParams
from swingfree_ros.servo.control import gains_for_rig

#: solo: two rigs run at once here already.
pytestmark = [pytest.mark.dds, pytest.mark.solo]

NODES = {spec.name: spec for spec in GRAPH_NODES}
SERVO_NODES = (graph.AXIS_SIM_NODE, graph.CONTROLLER_NODE, graph.SHAPER_NODE)
# Two rigs are twice the load of one: a lower servo rate keeps both within two cores.
RATE_HZ = 200.0
SETTLE_S = 3.0
WARM_UP_DISTANCE_M = 0.1
TARGET_TOLERANCE_M = 1.5e-3
RIGS = {
    '/rig_a': {'period_s': 1.4, 'distance_m': 0.3, 'duration_s': 2.5, 'record': True},
    '/rig_b': {'period_s': 1.8, 'distance_m': 0.25, 'duration_s': 3.0, 'record': False},
}
#: Topics every rig shares with the domain by design (docs/ros.md).
GLOBAL_TOPICS = {graph.TOPIC_DIAGNOSTICS, '/rosout', '/parameter_events'}


# -- the parameter file under a namespace -------------------------------------------------
def test_the_parameter_file_sections_apply_under_a_namespace(probe, process_group, tmp_path):
    """The package file's layout (/**/<node> keys) reaches a node under a namespace; the
    plain key a ROS parameter file often has would reach only the root namespace's node."""
    config = yaml.safe_load(default_params_file().read_text())
    section = graph.parameter_section(graph.CONTROLLER_NODE)
    default = gains_for_rig(RigParams.default()).kp_per_m      # the rig file's gain
    config[section]['ros__parameters']['kp_per_m'] = default + 1.0
    keyed = tmp_path / 'keyed.yaml'
    keyed.write_text(yaml.safe_dump(config))
    config[graph.CONTROLLER_NODE] = config.pop(section)
    plain = tmp_path / 'plain.yaml'
    plain.write_text(yaml.safe_dump(config))
    probe.watch_diagnostics()
    started = {'keyed': ('/crane_k', keyed), 'plain': ('/crane_p', plain)}
    for name, (namespace, params_file) in started.items():
        process_group.start_node(NODES['controller_node'], params_file, name=name,
                                 namespace=namespace)
    names = {name: graph.resolve(graph.CONTROLLER_NODE, namespace)
             for name, (namespace, _) in started.items()}
    assert probe.spin_until(lambda: set(names.values()) <= set(probe.diagnostics), 90.0), \
        {name: process_group.log_text(name)[-2000:] for name in started}
    gains = {name: probe.diagnostics[full][2]['gain_kp_per_m'] for name, full in names.items()}
    assert gains == {'keyed': default + 1.0, 'plain': default}


# -- two rigs in one domain ---------------------------------------------------------------
def _rig_overrides(namespace, rig, bag_dir):
    overrides = {name: {'servo_rate_hz': RATE_HZ} for name in SERVO_NODES}
    overrides[graph.AXIS_SIM_NODE]['pendulum_period_s'] = rig['period_s']
    if rig['record']:
        overrides[graph.RECORDER_NODE] = {'bag_dir': str(bag_dir)}
    return overrides


def _move(client, recorder, rig, distance_m):
    """A ZV move planned for the rig's own period; (move, recording, metrics)."""
    target = client.target_for(distance_m)
    move, recording = run_move(
        client, recorder,
        {'method': 'zv', 'target_m': target, 'duration_s': rig['duration_s'],
         'period_s': rig['period_s']}, settle=SETTLE_S)
    return move, recording, recording_metrics(move, recording)


def _on_both_at_once(clients, recorders, distance_m=None):
    """_move on every rig at the same moment (one thread per rig), over ``distance_m`` or
    the rig's own distance; {namespace: (move, recording, metrics)}."""
    with concurrent.futures.ThreadPoolExecutor(len(RIGS)) as pool:
        moves = {ns: pool.submit(_move, clients[ns], recorders[ns], RIGS[ns],
                                 distance_m or RIGS[ns]['distance_m'])
                 for ns in RIGS}
        return {ns: future.result() for ns, future in moves.items()}


def _rig_of(topic):
    """'/rig_a' for '/rig_a/...', None for anything else."""
    return next((ns for ns in RIGS if topic.startswith(ns + '/')), None)


def _endpoints(node):
    """{topic: [(node namespace, node name, 'pub'|'sub')]} of every topic in the graph."""
    out = {}
    for topic, _ in node.get_topic_names_and_types():
        out[topic] = [(info.node_namespace, info.node_name, kind)
                      for kind, infos in (('pub', node.get_publishers_info_by_topic(topic)),
                                          ('sub', node.get_subscriptions_info_by_topic(topic)))
                      for info in infos]
    return out


def _all_nodes_seen(node):
    expected = {graph.resolve(spec.name, ns) for ns, rig in RIGS.items()
                for spec in GRAPH_NODES if rig['record'] or spec.name != graph.RECORDER_NODE}
    seen = {graph.resolve(name, ns) for name, ns in node.get_node_names_and_namespaces()}
    return expected <= seen


@pytest.fixture(scope='module')
def rigs(ros_environment, tmp_path_factory):
    """Both rigs up, one move on each at the same time; yields what the tests look at."""
    base = tmp_path_factory.mktemp('namespaces')
    out = {'bag': base / 'bag_rig_a', 'logs': base, 'codes': {}}
    with contextlib.ExitStack() as stack:
        groups = {}
        for namespace, rig in RIGS.items():
            # Each node schedules itself (its rt_priority: SCHED_FIFO where permitted).
            groups[namespace] = stack.enter_context(
                ProcessGroup(ros_environment, base / namespace.strip('/')))
            nodes = [spec for spec in GRAPH_NODES
                     if rig['record'] or spec.name != graph.RECORDER_NODE]
            start_graph(groups[namespace], nodes=nodes, namespace=namespace,
                        overrides=_rig_overrides(namespace, rig, out['bag']))
        clients = {ns: stack.enter_context(
            ShaperClient(f'client_{ns.strip("/")}', namespace=ns,
                         record=('joint_states', 'setpoint'))) for ns in RIGS}
        recorders = {ns: client.recorder for ns, client in clients.items()}
        for client, recorder in zip(clients.values(), recorders.values()):
            client.wait_for_graph(timeout=90.0)
            recorder.wait_for_streams(timeout=90.0)
        observer = clients['/rig_a']
        observer.wait_for(lambda: _all_nodes_seen(observer.node), 30.0, 'every node')
        out['endpoints'] = _endpoints(observer.node)
        out['clients'] = {client.node.get_name() for client in clients.values()}
        # A shaper's first plan waits for its planning workers to start (seconds on a
        # loaded computer): a short move on each first, so the measured ones start together,
        # each from a load at rest (the simulated axis's reset: the pendulum is undamped).
        _on_both_at_once(clients, recorders, WARM_UP_DISTANCE_M)
        for client in clients.values():
            success, message = client.reset_axis()
            assert success, message
        out['moves'] = _on_both_at_once(clients, recorders)
        out['diagnostics'] = {ns: dict(client.status.diagnostics)
                              for ns, client in clients.items()}
        for namespace, group in groups.items():
            out['codes'][namespace] = group.stop()
    yield out


@pytest.mark.parametrize('namespace', RIGS)
def test_each_rig_reaches_its_target_with_its_own_residual_below_one_percent(rigs, namespace):
    move, _, figures = rigs['moves'][namespace]
    rig = RIGS[namespace]
    assert abs(move['distance']) == pytest.approx(rig['distance_m'])
    assert move['omega_n'] == pytest.approx(2.0 * np.pi / rig['period_s'])
    assert abs(figures['final_position_error_m']) < TARGET_TOLERANCE_M, figures
    assert figures['residual_relative'] < 0.01, figures


def test_the_moves_ran_at_the_same_time(rigs):
    spans = [(move['start_time'], move['start_time'] + move['duration'])
             for move, _, _ in rigs['moves'].values()]
    overlap = min(end for _, end in spans) - max(start for start, _ in spans)
    assert overlap > 1.0, spans


def test_every_endpoint_of_a_rigs_topic_belongs_to_that_rig(rigs):
    """Nothing is published or subscribed outside the rig's namespace except the global
    topics; on a rig's topic, only that rig's nodes (and the test's clients) take part."""
    for topic, endpoints in rigs['endpoints'].items():
        rig = _rig_of(topic)
        if rig is None:
            assert topic in GLOBAL_TOPICS, f'{topic} is outside both rigs: {endpoints}'
            continue
        foreign = [e for e in endpoints if e[0] != rig and e[1] not in rigs['clients']]
        assert not foreign, f'{topic}: endpoints of another namespace {foreign}'
    for namespace in RIGS:
        for name in (graph.TOPIC_JOINT_STATES, graph.TOPIC_SETPOINT, graph.TOPIC_VALVE_COMMAND):
            topic = graph.resolve(name, namespace)
            kinds = {(e[1], e[2]) for e in rigs['endpoints'][topic] if e[0] == namespace}
            assert kinds, f'{topic} has no endpoint of its rig'


@pytest.mark.parametrize('namespace', RIGS)
def test_each_rigs_streams_come_from_its_own_nodes_alone(rigs, namespace):
    """One message per servo period on each recorded stream and into each controller
    (another rig's messages would double the rate), and each axis simulates its own
    pendulum and took every command it got."""
    _, recording, _ = rigs['moves'][namespace]
    for topic in ('joint_states', 'setpoint'):
        steps = np.diff(recording[topic]['t'])
        assert np.all(steps > 0.0), f'{topic}: stamps not increasing'
        assert np.median(steps) == pytest.approx(1.0 / RATE_HZ, rel=0.1), topic
    controller = rigs['diagnostics'][namespace][graph.resolve(graph.CONTROLLER_NODE, namespace)]
    # The controller steps on every measurement: its rate is the measurements' rate.
    assert 0.0 < controller['rate_hz'] < 1.25 * RATE_HZ, controller
    axis = rigs['diagnostics'][namespace][graph.resolve(graph.AXIS_SIM_NODE, namespace)]
    assert axis['omega_n_rad_s'] == pytest.approx(2.0 * np.pi / RIGS[namespace]['period_s'],
                                                  rel=1e-3)
    assert axis['rejected_messages'] == 0, axis


def test_the_recorded_bag_is_the_rigs_and_compares(rigs):
    with open_bag(rigs['bag']) as bag:
        assert bag.namespace == '/rig_a'
        topics = set(bag.counts)
    assert all(_rig_of(t) == '/rig_a' or t == graph.TOPIC_DIAGNOSTICS for t in topics), topics
    assert set(graph.recorded_topics('/rig_a')[role][0]
               for role in ('joint_states', 'setpoint', 'move')) <= topics
    move, _, live = rigs['moves']['/rig_a']
    rows = [row for row in compare_bags([rigs['bag']]) if row['move_id'] == move['move_id']]
    assert len(rows) == 1 and rows[0]['method'] == 'zv', rows
    assert rows[0]['residual_relative'] < 0.01, rows[0]
    assert rows[0]['residual_relative'] == pytest.approx(live['residual_relative'], abs=3e-3)
    assert abs(rows[0]['final_position_error_mm']) < 1e3 * TARGET_TOLERANCE_M


def test_every_node_of_both_rigs_shut_down_cleanly(rigs):
    for namespace, codes in rigs['codes'].items():
        assert codes == {name: 0 for name in codes}, namespace
        for name in codes:
            log = (rigs['logs'] / namespace.strip('/') / f'{name}.log').read_text()
            assert 'Traceback' not in log, f'{namespace} {name}: {log[-2000:]}'


# -- swingfree bringup --namespace --------------------------------------------------------
def _bringup(ros_environment, tmp_path, *args):
    return subprocess.Popen(
        [sys.executable, '-m', 'swingfree_ros.frontends.cli.main', 'bringup', '--json',
         '--rate', '200',
         '--log-dir', str(tmp_path), '--domain-id', ros_environment['ROS_DOMAIN_ID'], *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ros_environment)


def test_bringup_runs_the_nodes_under_the_namespace(ros_environment, probe, tmp_path):
    from sensor_msgs.msg import JointState

    process = _bringup(ros_environment, tmp_path, '--namespace', 'crane_a/', '--nodes',
                       'axis_sim_node', '--duration', '120')
    try:
        started = json.loads(process.stdout.readline())
        assert started['namespace'] == '/crane_a'
        received = probe.collect(JointState, '/crane_a/joint_states')
        probe.watch_diagnostics()
        assert probe.spin_until(lambda: len(received) > 10
                                and '/crane_a/axis_sim_node' in probe.diagnostics, 90.0), \
            (tmp_path / 'axis_sim_node.log').read_text()
        names = probe.node.get_node_names_and_namespaces()
        assert ('axis_sim_node', '/crane_a') in names
        assert ('axis_sim_node', '/') not in names
    finally:
        process.terminate()
        process.wait(timeout=30)


def test_bringup_refuses_a_namespace_ros_would_refuse(ros_environment, tmp_path):
    process = _bringup(ros_environment, tmp_path, '--namespace', '/crane a')
    _, err = process.communicate(timeout=60)
    assert process.returncode == 2
    assert len(err.strip().splitlines()) == 1 and '--namespace' in err and 'crane a' in err
