"""shaper_node alone over DDS: descriptors, the idle stream, setpoints sampled by the clock,
/shaper/plan and /shaper/move (transient-local), the stop, start-up refusal, shutdown."""
import json
import signal
import time

import numpy as np
import pytest
from rcl_interfaces.msg import ParameterType
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory

from swingfree_ros.nodes import common
from swingfree_ros.live.client import ShaperClient
from swingfree_ros.process_group import default_params_file, GRAPH_NODES
from swingfree_ros.shaping import MoveSpec, plan_move

SHAPER = next(spec for spec in GRAPH_NODES if spec.name == 'shaper_node')


@pytest.fixture
def shaper(process_group):
    """A running shaper_node (default parameters) and a client connected to it."""
    child = process_group.start_node(SHAPER, default_params_file())
    with ShaperClient('test_shaper_client', record=('setpoint',)) as client:
        client.wait_for_graph(timeout=30.0, topics=('setpoint',), controller=False)
        yield client, child, process_group


def test_parameters_are_described_with_ranges_and_read_only_flags(shaper):
    client, _, _ = shaper
    descriptors = client.describe_parameters(['servo_rate_hz', 'target_m', 'method'])
    rate, target, method = (descriptors[n] for n in ('servo_rate_hz', 'target_m', 'method'))
    assert rate.read_only and rate.type == ParameterType.PARAMETER_DOUBLE
    assert not target.read_only and target.description
    span = target.floating_point_range[0]
    assert span.from_value < 0.0 < span.to_value
    assert method.type == ParameterType.PARAMETER_STRING
    assert 'ramp_cycloid' in method.additional_constraints


def test_idle_stream_holds_the_initial_position_with_rising_stamps(shaper):
    client, _, _ = shaper
    client.start_recording()
    time.sleep(0.5)
    setpoints = client.take_recording()['setpoint']
    assert setpoints['t'].size > 20
    assert np.all(np.diff(setpoints['t']) > 0.0)
    assert np.all(setpoints['position'] == 0.15)
    assert np.all(setpoints['velocity'] == 0.0)


def test_a_move_streams_the_plan_sampled_by_clock_time_and_is_published(shaper, probe):
    client, _, _ = shaper
    values = {'method': 'zvd', 'target_m': 0.35, 'duration_s': 2.5, 'period_s': 1.2}
    assert client.set_parameters(values) == (True, '')
    client.start_recording()
    success, message, move = client.start_move()
    assert success and 'zvd' in message, message
    client.wait_until_idle(settle=0.2)
    setpoints = client.take_recording()['setpoint']

    plan = plan_move(MoveSpec(method='zvd', duration=2.5, start=0.15, target=0.35,
                              period=1.2))
    assert move['parameters']['target_m'] == 0.35 and move['method'] == 'zvd'
    assert move['duration'] == pytest.approx(plan.duration)
    # Stamps as float seconds resolve ~0.2 us; one tick of offset would be ~1e-3 off.
    expected = plan.sample(setpoints['t'] - move['start_time'])
    for got, want in zip(('position', 'velocity', 'acceleration'), expected):
        assert np.allclose(setpoints[got], want, atol=1e-6), got
    assert setpoints['position'][-1] == pytest.approx(0.35)

    # A late subscriber still gets the plan and the move (transient-local).
    plans = probe.collect(JointTrajectory, common.TOPIC_PLAN, common.LATCHED_QOS)
    moves = probe.collect(String, common.TOPIC_MOVE, common.LATCHED_QOS)
    assert probe.spin_until(lambda: plans and moves, 10.0)
    latched = plans[-1]
    stamp = latched.header.stamp.sec + 1e-9 * latched.header.stamp.nanosec
    assert stamp == pytest.approx(move['start_time'], abs=1e-6)
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec
                  for p in latched.points])
    positions = np.array([p.positions[0] for p in latched.points])
    assert t[-1] == pytest.approx(plan.duration)
    assert np.allclose(positions, plan.sample(t)[0], atol=1e-9)
    assert json.loads(moves[-1].data)['move_id'] == move['move_id']


def test_stop_ends_the_move_at_rest_and_is_published_as_a_move(shaper):
    client, _, _ = shaper
    assert client.set_parameters({'method': 'zv', 'target_m': 0.45})[0]
    client.start_recording()
    _, _, move = client.start_move()
    time.sleep(0.8)
    # The next move's parameters may be inconsistent (two swing models): the stop is not.
    assert client.set_parameters({'omega_n_rad_s': 4.5})[0]
    success, message, stop = client.stop()
    assert success and 'stopping' in message
    again, reason, _ = client.stop()
    assert not again and 'already in progress' in reason
    client.wait_until_idle(settle=0.2)
    setpoints = client.take_recording()['setpoint']
    assert stop['stopped_move_id'] == move['move_id']
    assert stop['start'] < stop['target'] < 0.6
    # The stream is continuous through the switch and ends at rest at the stop target.
    assert np.max(np.abs(np.diff(setpoints['position']))) < 0.01
    assert setpoints['position'][-1] == pytest.approx(stop['target'])
    assert setpoints['velocity'][-1] == 0.0


def test_bad_startup_parameter_exits_with_a_one_line_error(process_group):
    child = process_group.start_node(SHAPER, default_params_file(), {'method': 'bogus'},
                                     name='bad_shaper')
    assert child.process.wait(timeout=30) == 2
    log = child.log_path.read_text()
    assert "unknown method 'bogus'" in log
    assert 'Traceback' not in log


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_signal_shuts_down_cleanly(shaper, signum):
    _, child, _ = shaper
    child.process.send_signal(signum)
    assert child.process.wait(timeout=10) == 0
    assert 'Traceback' not in child.log_path.read_text()


def test_diagnostics_report_state_timing_and_the_last_refusal(shaper):
    client, _, _ = shaper
    assert client.set_parameters({'method': 'zv', 'duration_s': 0.5})[0]
    success, message, _ = client.start_move()
    assert not success

    def reported():
        status = client.diagnostics.get('/shaper_node', {})
        return status.get('last_refusal') == message
    client.wait_for(reported, 5.0, 'the refusal on /diagnostics')
    status = client.diagnostics['/shaper_node']
    assert status['state'] == 'idle' and status['refusals'] == 1
    assert status['nominal_rate_hz'] == 500.0
    assert {'rate_hz', 'period_p99_ms', 'jitter_max_ms', 'overruns'} <= set(status)
    assert message in status['message']
