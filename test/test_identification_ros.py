"""/shaper/identify over real DDS: shaper, simulated axis and controller as processes.

The shaper is told a swing period 20 % too long.  A ZV move with it leaves a clear swing;
/shaper/identify then makes its small move, fits the free swing (the leftover included),
answers with ωn and ζ, cancels the swing, and the same ZV move now uses the identified
values (use_identified): its residual drops below 5 % of the unshaped cycloid's.
"""
import time

import pytest
from std_srvs.srv import Trigger

from swingfree_ros.nodes.client import recording_metrics, ShaperClient
from swingfree_ros.graph import SERVICE_IDENTIFY
from swingfree_ros.process_group import GRAPH_NODES, ProcessGroup, start_graph
from swingfree_ros.rig import RigParams

TRUE_OMEGA = RigParams.default().pendulum.omega_n
WRONG_PERIOD = 1.2 * 2 * 3.141592653589793 / TRUE_OMEGA
MOVE = {'duration_s': 2.0, 'period_s': WRONG_PERIOD}
SETTLE_S = 3.0


def identify(client, timeout=20.0):
    service = client.node.create_client(Trigger, SERVICE_IDENTIFY)
    assert service.wait_for_service(timeout_sec=10.0)
    future = service.call_async(Trigger.Request())
    deadline = time.monotonic() + timeout
    while not future.done():
        assert time.monotonic() < deadline, 'no answer from /shaper/identify'
        time.sleep(0.02)
    response = future.result()
    return response.success, response.message


@pytest.fixture(scope='module')
def session(ros_environment, tmp_path_factory):
    log_dir = tmp_path_factory.mktemp('identify_ros')
    out = {}
    with ProcessGroup(ros_environment, log_dir) as group:
        start_graph(group)
        with ShaperClient('identify_ros', record=('joint_states', 'setpoint')) as client:
            client.wait_for_graph(timeout=60.0)
            move, recording = client.run_move({**MOVE, 'method': 'zv', 'target_m': 0.45},
                                              settle=SETTLE_S)
            out['wrong'] = recording_metrics(move, recording)
            ok, reason = client.set_parameters({'use_identified': False})
            out['set_false'] = (ok, reason)
            out['identify'] = identify(client)
            deadline = time.monotonic() + 5.0      # diagnostics come at 1 Hz
            while 'identified_omega_n_rad_s' not in client.diagnostics.get('/shaper_node', {}) \
                    and time.monotonic() < deadline:
                time.sleep(0.05)
            out['diagnostics'] = dict(client.diagnostics.get('/shaper_node', {}))
            client.wait_until_idle(settle=0.5)      # the swing-cancelling move
            assert client.set_parameters({'use_identified': True}) == (True, '')
            move, recording = client.run_move({**MOVE, 'method': 'zv', 'target_m': 0.15},
                                              settle=SETTLE_S)
            out['identified'] = (move, recording_metrics(move, recording))
            move, recording = client.run_move({'method': 'fastest', 'duration_s': 0.0,
                                               'target_m': 0.45}, settle=0.5)
            out['fastest'] = (move, recording['setpoint'])
            move, recording = client.run_move({**MOVE, 'method': 'cycloid', 'target_m': 0.15},
                                              settle=SETTLE_S)
            out['unshaped'] = recording_metrics(move, recording)
        out['codes'] = group.stop()
    out['log_dir'] = log_dir
    yield out


def test_identify_answers_with_omega_and_uncertainty(session):
    success, message = session['identify']
    assert success, message
    assert 'omega_n = ' in message and '±' in message and 'zeta = ' in message
    omega = float(message.split('omega_n = ')[1].split()[0])
    assert abs(omega / TRUE_OMEGA - 1.0) < 0.005
    assert 'cancelling the excited swing' in message
    assert session['set_false'] == (True, '')
    assert 'use_identified false' in message       # kept, not yet used


def test_identification_is_on_diagnostics(session):
    values = session['diagnostics']
    assert values, 'no shaper_node diagnostics'
    assert abs(float(values['identified_omega_n_rad_s']) / TRUE_OMEGA - 1.0) < 0.005
    assert values['identification_trusted'] is True
    assert values['using_identified'] is False      # use_identified was false then
    assert float(values['identified_omega_n_std_rad_s']) < 0.0025 * TRUE_OMEGA


def test_later_moves_use_the_identified_values(session):
    move, figures = session['identified']
    assert move['parameters']['omega_n_rad_s'] == pytest.approx(TRUE_OMEGA, rel=0.005)
    assert move['parameters']['period_s'] == 0.0
    unshaped = session['unshaped']['residual_relative']
    assert session['wrong']['residual_relative'] > 0.2 * unshaped
    assert figures['residual_relative'] < 0.05 * unshaped


def test_nodes_shut_down_cleanly(session):
    assert session['codes'] == {name: 0 for name in session['codes']}
    for spec in GRAPH_NODES:
        assert 'Traceback' not in (session['log_dir'] / f'{spec.name}.log').read_text()


def test_fastest_with_duration_zero_streams_within_the_limits(session):
    from swingfree_ros.optimal import axis_limits
    move, setpoints = session['fastest']
    rig = axis_limits(RigParams.default()).for_move(0.3)
    assert move['method'] == 'fastest' and move['target'] == pytest.approx(0.45)
    assert move['duration'] < 2.0
    assert abs(setpoints['velocity']).max() <= 0.45            # the node's max_velocity_m_s
    assert abs(setpoints['acceleration']).max() <= rig.max_acceleration
    assert setpoints['position'][-1] == pytest.approx(0.45)
