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

"""End to end over real DDS: a rig's own joint names, a rig without a swing sensor, and a
limits-only rig file, on the graph shaper + controller + simulated axis as processes.

* the three nodes told ``joint: boom_slide``, ``swing_joint: rope_angle``: the axis publishes
  under those names, a goal for ``boom_slide`` arrives and the shaper measures the swing
  it left on ``rope_angle``;
* ``swing_joint: ''`` on all three and a limits-only rig file for the shaper and the
  controller (the simulated axis runs its full model): the controller's gains come from
  the file's rule, a goal still arrives, ``~/identify`` is refused with the reason;
* the simulated axis refuses the limits-only file, and the controller one without a valve
  lag, each in one line with exit status 2.
"""
import time

import pytest
import yaml

from swingfree_ros.foundation.graph import GRAPH_NODES, Joints
from swingfree_ros.rig import load_rig
from swingfree_ros.ros.launcher import start_graph
from swingfree_ros.ros.live.client import ShaperClient
from swingfree_ros.ros.live.demo import CONTROL_NODES
from swingfree_ros.ros.live.scenarios import run_goal
from swingfree_ros.ros.nodes.parameter_file import default_params_file
from swingfree_ros.servo.control import gains_for_rig
from swingfree_ros.servo.shaper_requests import NO_SWING_SENSOR

pytestmark = pytest.mark.dds

RATE = 250.0        # light on a shared machine; the loop is the same
GOAL = [(2.5, 0.30)]          # from 0.15 m, zvd: the shaper's period is the rig's (1.4 s)
MOVE = {'method': 'zvd', 'period_s': 1.4, 'omega_n_rad_s': 0.0}
#: the simulated rig's stroke and full-spool speeds, told as limits alone; the lag is
#: chosen so that the rule's Kp (41 1/m) suits the simulated hydraulics.
SIM_LIMITS = {'min_position_m': 0.0, 'max_position_m': 0.6, 'max_velocity_extend_m_s': 0.596,
              'max_velocity_retract_m_s': 0.457, 'max_acceleration_m_s2': 10.0,
              'valve_lag_s': 0.03}


def limits_file(tmp_path, limits=SIM_LIMITS):
    path = tmp_path / 'limits_only.yaml'
    path.write_text(yaml.safe_dump({'limits': limits}))
    return path


def arrived(client, recording, target, tolerance=2e-3):
    link = recording['true_state']['link']
    return abs(link[-1] - target) < tolerance, (link[-1], client.status.shaper_state())


def test_a_rig_s_own_joint_names_end_to_end(process_group):
    joints = Joints('boom_slide', 'rope_angle')
    start_graph(process_group, nodes=CONTROL_NODES, overrides={
        'servo_rate_hz': RATE, 'joint': joints.link, 'swing_joint': joints.swing})
    with ShaperClient('e2e_joints', record=('joint_states', 'true_state', 'setpoint'),
                      joints=joints) as client:
        client.wait_for_graph(timeout=60.0)
        client.recorder.wait_for_streams(timeout=30.0)    # joint_states under those names
        assert client.set_parameters(MOVE)[0]
        move, recording = run_goal(client, client.recorder, GOAL, settle=3.0)
        assert move['parameters']['joint'] == 'boom_slide'
        ok, detail = arrived(client, recording, 0.30)
        assert ok, detail
        assert recording['joint_states']['link'][-1] == pytest.approx(0.30, abs=2e-3)
        client.wait_for(lambda: client.status.shaper_state().get('residual_move_id')
                        == move['move_id'], 10.0, 'the residual of the move')
        state = client.status.shaper_state()
        assert state['swing_joint'] == 'rope_angle'
        assert state['measured_residual'] < 0.02, state
        assert not client.recorder.rejected['joint_states']


def test_no_swing_sensor_and_a_limits_only_rig_file(process_group, tmp_path):
    rig_file = limits_file(tmp_path)
    start_graph(process_group, nodes=CONTROL_NODES, overrides={
        'servo_rate_hz': RATE, 'swing_joint': '',
        'shaper_node': {'rig_file': str(rig_file)},
        'controller_node': {'rig_file': str(rig_file)}})
    with ShaperClient('e2e_no_swing', record=('true_state', 'setpoint'),
                      joints=Joints(swing='')) as client:
        client.wait_for_graph(timeout=60.0)
        client.recorder.wait_for_streams(timeout=30.0)
        kp = gains_for_rig(load_rig(rig_file)).kp_per_m
        assert f'kp {kp:g} 1/m' in process_group.log_text('controller_node')
        assert client.set_parameters(MOVE)[0]
        success, message = client.identify(timeout=10.0)
        assert not success and message == (f'identification refused: {NO_SWING_SENSOR}; it '
                                           'fits, and then cancels, the swing it measures')
        move, recording = run_goal(client, client.recorder, GOAL, settle=1.0)
        ok, detail = arrived(client, recording, 0.30)
        assert ok, detail
        state = client.status.shaper_state()
        assert state['last_goal'].endswith(f'the swing it leaves is not measured: '
                                           f'{NO_SWING_SENSOR}'), state
        assert state['swing_measurement'].startswith(f'off: {NO_SWING_SENSOR}')
        assert state['state'] == 'idle' and 'residual_move_id' not in state
        assert 'identification refused' in state['last_refusal']


def _exit_of(process_group, spec, overrides, timeout=30.0):
    child = process_group.start_node(spec, default_params_file(), overrides)
    deadline = time.monotonic() + timeout
    while child.returncode() is None and time.monotonic() < deadline:
        time.sleep(0.1)
    return child.returncode(), process_group.log_text(spec.name)


def test_the_simulated_axis_refuses_a_limits_only_file_and_the_controller_one_without_a_lag(
        process_group, tmp_path):
    nodes = {spec.name: spec for spec in GRAPH_NODES}
    rig_file = limits_file(tmp_path)
    code, log = _exit_of(process_group, nodes['axis_sim_node'], {'rig_file': str(rig_file)})
    assert code == 2, log
    assert (f'AxisSimNode: error: {rig_file}: a limits-only rig file, not a hydraulic model: '
            'the simulated axis needs the section(s) supply, cylinder, valve, link, '
            'potentiometers') in log
    no_lag = limits_file(tmp_path, {k: v for k, v in SIM_LIMITS.items() if k != 'valve_lag_s'})
    code, log = _exit_of(process_group, nodes['controller_node'], {'rig_file': str(no_lag)})
    assert code == 2, log
    assert 'ControllerNode: error: the rig file gives no limits.valve_lag_s' in log
