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

"""The shaper's identify service over real DDS: shaper, axis and controller as processes.

The shaper is told a swing period 20 % too long.  A ZV move with it leaves a clear swing;
shaper_node/identify then makes its small move, fits the free swing (the leftover included),
answers with ωn and ζ, cancels the swing, and the same ZV move now uses the identified
values (use_identified): its residual drops below 5 % of the unshaped cycloid's.  The
sequence is scenarios.identify_and_replan, the one the ROS demo runs; the nodes run under
SCHED_FIFO where permitted, as in the demo (other load otherwise stretches the simulated
swing in wall time and spoils the estimate).
"""
import pytest

from swingfree_ros.ros.live.demo import DEMO_RT_PRIORITY
from swingfree_ros.ros.launcher import rt_priority_if_permitted
from swingfree_ros.estimation.metrics import recording_metrics
from swingfree_ros.ros.live.client import ShaperClient
from swingfree_ros.ros.live.scenarios import identify_and_replan, run_move, share_of_unshaped
from swingfree_ros.foundation.graph import GRAPH_NODES
from swingfree_ros.ros.launcher import ProcessGroup, start_graph
from swingfree_ros.rig import axis_limits, RigParams

pytestmark = pytest.mark.dds

TRUE_OMEGA = RigParams.default().pendulum.omega_n
WRONG_PERIOD = 1.2 * 2 * 3.141592653589793 / TRUE_OMEGA
MOVE = {'duration_s': 2.0, 'period_s': WRONG_PERIOD}
SETTLE_S = 3.0
DISTANCE = 0.3
# the time-optimal move plans only within explicit limits: the simulated rig's acceleration
# (its velocity limit is the node's max_velocity_m_s)
MAX_ACCELERATION = axis_limits(RigParams.default()).max_acceleration


@pytest.fixture(scope='module')
def session(ros_environment, tmp_path_factory):
    log_dir = tmp_path_factory.mktemp('identify_ros')
    out = {}
    rt_priority = rt_priority_if_permitted(DEMO_RT_PRIORITY)
    with ProcessGroup(ros_environment, log_dir, rt_priority) as group:
        start_graph(group)
        with ShaperClient('identify_ros', record=('joint_states', 'setpoint')) as client:
            recorder = client.recorder
            client.wait_for_graph(timeout=60.0)
            recorder.wait_for_streams(timeout=60.0)
            # false while identifying: the answer must say the estimate is kept, not used;
            # identify_and_replan switches it on for the re-planned move
            out['set_false'] = client.set_parameters({'use_identified': False})
            sequence = identify_and_replan(client, recorder, {**MOVE, 'method': 'zv'},
                                           DISTANCE, SETTLE_S)
            out['wrong'] = sequence['wrong'][1]
            out['identify'] = sequence['identify']
            out['diagnostics'] = sequence['diagnostics']
            out['identified'] = sequence['identified']
            # the unshaped reference right after the re-planned (nearly swing-free) move:
            # the pendulum is undamped, so whatever swing a move starts with stays in its fit
            move, recording = run_move(
                client, recorder,
                {**MOVE, 'method': 'cycloid', 'target_m': client.target_for(DISTANCE)},
                settle=SETTLE_S)
            out['unshaped'] = recording_metrics(move, recording)
            target = client.target_for(DISTANCE)
            move, recording = run_move(
                client, recorder,
                {'method': 'fastest', 'duration_s': 0.0, 'target_m': target,
                 'max_acceleration_m_s2': MAX_ACCELERATION}, settle=0.5)
            out['fastest'] = (move, recording['setpoint'], target)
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
    unshaped = session['unshaped']
    assert share_of_unshaped(session['wrong'], unshaped) > 0.2
    assert share_of_unshaped(figures, unshaped) < 0.05


def test_nodes_shut_down_cleanly(session):
    assert session['codes'] == {name: 0 for name in session['codes']}
    for spec in GRAPH_NODES:
        assert 'Traceback' not in (session['log_dir'] / f'{spec.name}.log').read_text()


def test_fastest_with_duration_zero_streams_within_the_limits(session):
    move, setpoints, target = session['fastest']
    assert move['method'] == 'fastest' and move['target'] == pytest.approx(target)
    assert move['duration'] < 2.0
    assert abs(setpoints['velocity']).max() <= 0.45            # the node's max_velocity_m_s
    assert abs(setpoints['acceleration']).max() <= MAX_ACCELERATION
    assert setpoints['position'][-1] == pytest.approx(target)
