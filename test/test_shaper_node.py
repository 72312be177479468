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

"""shaper_node with the simulated axis as its sensor, over DDS: descriptors, no setpoint
before a measurement, the measured position held, setpoints sampled by the clock, ~/plan
and ~/move (transient-local), the stop, hard limits, start-up refusals, ~/state."""
import json
import time

import numpy as np
import pytest
from rcl_interfaces.msg import ParameterType
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory

from swingfree_ros.ros.live.client import ShaperClient
from swingfree_ros.ros.nodes.qos import LATCHED_QOS
from swingfree_ros.foundation.graph import GRAPH_NODES
from swingfree_ros.ros.nodes.parameter_file import default_params_file
from swingfree_ros.shaping import MoveSpec, plan_move

NODES = {spec.name: spec for spec in GRAPH_NODES}
# No controller here: the link stands still, so the shaper must not take that for a fault.
OPEN_LOOP = {'tracking_fault_m': 1.0}


@pytest.fixture
def shaper(process_group):
    """A running shaper_node (default parameters) fed by the simulated axis, a client and
    a recorder of the setpoint on it; (client, recorder, process group)."""
    process_group.start_node(NODES['axis_sim_node'], default_params_file())
    process_group.start_node(NODES['shaper_node'], default_params_file(), OPEN_LOOP)
    with ShaperClient('test_shaper_client', record=('setpoint',)) as client:
        recorder = client.recorder
        client.wait_for_graph(timeout=30.0, controller=False)
        yield client, recorder, process_group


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


def test_no_setpoint_before_a_measurement_then_the_measured_position_is_held(process_group):
    child = process_group.start_node(NODES['shaper_node'], default_params_file(), OPEN_LOOP)
    with ShaperClient('test_shaper_waiting', record=('setpoint',)) as client:
        recorder = client.recorder
        client.wait_for(lambda: client.status.shaper_state().get('state') == 'waiting', 30.0,
                        'the shaper waiting for measurements')
        recorder.start()
        time.sleep(0.5)
        assert recorder.take()['setpoint']['t'].size == 0
        assert client.start_move()[0] is False
        process_group.start_node(NODES['axis_sim_node'], default_params_file(),
                                 {'initial_position_m': 0.4})
        client.wait_for_graph(timeout=30.0, controller=False)
        recorder.start()
        time.sleep(0.5)
        setpoints = recorder.take()['setpoint']
    assert setpoints['t'].size > 20
    assert np.all(np.diff(setpoints['t']) > 0.0)
    assert np.allclose(setpoints['position'], 0.4, atol=1e-3)   # the pot's reading of 0.4 m
    assert np.all(setpoints['position'] == setpoints['position'][0])
    assert np.all(setpoints['velocity'] == 0.0)
    assert child.returncode() is None


def test_a_move_streams_the_plan_sampled_by_clock_time_and_is_published(shaper, probe):
    client, recorder, _ = shaper
    values = {'method': 'zvd', 'target_m': 0.35, 'duration_s': 2.5, 'period_s': 1.2}
    assert client.set_parameters(values) == (True, '')
    recorder.start()
    success, message, move = client.start_move()
    assert success and 'zvd' in message, message
    client.wait_until_idle(settle=0.2)
    setpoints = recorder.take()['setpoint']

    plan = plan_move(MoveSpec(method='zvd', duration=2.5, start=move['start'], target=0.35,
                              period=1.2))
    assert move['parameters']['target_m'] == 0.35 and move['method'] == 'zvd'
    assert move['duration'] == pytest.approx(plan.duration)
    # Sampled at the servo period and blended between samples: within a micrometre.
    expected = plan.sample(setpoints['t'] - move['start_time'])
    for got, want, atol in zip(('position', 'velocity', 'acceleration'), expected,
                               (1e-6, 2e-4, 0.05)):
        assert np.allclose(setpoints[got], want, atol=atol), got
    assert setpoints['position'][-1] == pytest.approx(0.35)

    # A late subscriber still gets the plan and the move (transient-local).
    plans = probe.collect(JointTrajectory, '/shaper_node/plan', LATCHED_QOS)
    moves = probe.collect(String, '/shaper_node/move', LATCHED_QOS)
    assert probe.spin_until(lambda: plans and moves, 10.0)
    latched = plans[-1]
    stamp = latched.header.stamp.sec + 1e-9 * latched.header.stamp.nanosec
    assert stamp == pytest.approx(move['start_time'], abs=1e-6)
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec
                  for p in latched.points])
    positions = np.array([p.positions[0] for p in latched.points])
    assert t[-1] == pytest.approx(plan.duration, abs=2e-3)
    assert np.allclose(positions, plan.sample(t)[0], atol=1e-9)
    assert json.loads(moves[-1].data)['move_id'] == move['move_id']


def test_stop_ends_the_move_at_rest_and_is_published_as_a_move(shaper):
    client, recorder, _ = shaper
    assert client.set_parameters({'method': 'zv', 'target_m': 0.45})[0]
    recorder.start()
    _, _, move = client.start_move()
    time.sleep(0.8)
    # The next move's parameters may be inconsistent (two swing models): the stop is not.
    assert client.set_parameters({'omega_n_rad_s': 4.5})[0]
    success, message, stop = client.stop()
    assert success and 'stopping' in message, message
    again, reason, _ = client.stop()
    assert again and 'already in progress' in reason
    client.wait_until_idle(settle=0.2)
    setpoints = recorder.take()['setpoint']
    assert stop['stopped_move_id'] == move['move_id']
    assert stop['start'] < stop['target'] < 0.6
    # The stream is continuous through the switch (no step in position or velocity beyond
    # what the plans' ~1 m/s^2 make between two received samples) and ends at rest.
    dt = np.diff(setpoints['t'])
    assert np.all(np.abs(np.diff(setpoints['position'])) <= 0.5 * dt + 1e-4)
    assert np.all(np.abs(np.diff(setpoints['velocity'])) <= 2.0 * dt + 1e-4)
    assert setpoints['position'][-1] == pytest.approx(stop['target'])
    assert setpoints['velocity'][-1] == 0.0


def test_soft_limits_stay_inside_the_rigs_hard_limits(shaper):
    client, _, _ = shaper
    ok, reason = client.set_parameters({'max_position_m': 1.0})
    assert not ok and "beyond the rig's stroke [0, 0.6] m (a hard limit)" in reason
    ok, reason = client.set_parameters({'max_velocity_m_s': 2.0})
    assert not ok and 'beyond what the rig can do' in reason
    assert client.get_parameters(['max_position_m']) == {'max_position_m': 0.6}
    assert client.set_parameters({'max_position_m': 0.5})[0]
    ok, message, _ = client.start_move() if client.set_parameters(
        {'method': 'zv', 'target_m': 0.55})[0] else (None, None, None)
    assert ok is False and 'max_position 0.5 m exceeded' in message


def test_a_value_of_the_wrong_type_is_refused_before_the_node_starts(process_group):
    # rcl would drop it silently when it comes in a second parameter file
    with pytest.raises(ValueError, match='target_m must be a double, got .far.'):
        process_group.start_node(NODES['shaper_node'], default_params_file(),
                                 {'target_m': 'far'})
    with pytest.raises(ValueError, match=r'must be a double \(write 1.0, not 1\), got 1'):
        process_group.start_node(NODES['shaper_node'], default_params_file(),
                                 {'duration_s': 1})
    assert process_group.children == []


@pytest.mark.parametrize('override, text', [
    ({'max_position_m': 1.0}, "beyond the rig's stroke"),
])
def test_bad_startup_parameter_exits_with_a_one_line_error(process_group, override, text):
    """What the node itself refuses (a value of the right type the node cannot accept)."""
    child = process_group.start_node(NODES['shaper_node'], default_params_file(), override,
                                     name='bad_shaper')
    assert child.process.wait(timeout=30) == 2
    log = child.log_path.read_text()
    assert text in log
    assert 'Traceback' not in log


def test_state_and_diagnostics_report_the_move_and_the_last_refusal(shaper):
    client, _, _ = shaper
    assert client.set_parameters({'method': 'zv', 'duration_s': 0.5})[0]
    success, message, _ = client.start_move()
    assert not success

    def reported():
        status = client.status.diagnostics.get('/shaper_node', {})
        return status.get('last_refusal') == message
    client.wait_for(reported, 15.0, 'the refusal on /diagnostics')
    status = client.status.diagnostics['/shaper_node']
    assert status['state'] == 'idle' and status['refusals'] == 1
    assert status['nominal_rate_hz'] == 500.0
    assert {'rate_hz', 'period_p99_ms', 'jitter_max_ms', 'overruns'} <= set(status)
    assert message in status['message']
    assert client.status.shaper_state()['last_refusal'] == message
    # during a move ~/state says which, how far and how long
    assert client.set_parameters({'duration_s': 2.0, 'target_m': 0.3})[0]
    assert client.start_move()[0]
    client.wait_for(lambda: client.status.shaper_state().get('state') == 'moving', 5.0, 'moving')
    state = client.status.shaper_state()
    assert state['method'] == 'zv' and 0.0 <= state['progress'] <= 1.0
    assert 0.0 < state['time_left_s'] <= 2.0 and state['target_m'] == 0.3
    client.wait_until_idle(settle=0.2)
