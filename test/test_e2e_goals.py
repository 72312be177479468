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

"""End to end over real DDS: goals on the shaper's ~/joint_trajectory (one point, several
points, one replacing another) and a scripted operator on ~/velocity_command, on the graph
shaper + controller + simulated axis as separate processes.

The residual is the free swing after the motion on the swing potentiometer
(swingfree_ros.estimation.metrics, as recording_metrics fits it); between runs the simulated
axis's ~/reset brings the load to rest where the link is, so every run starts from a still load.
"""
import math
import time

import numpy as np
import pytest

from swingfree_ros.estimation.metrics import recording_metrics
from swingfree_ros.ros.live.client import ShaperClient
from swingfree_ros.ros.live.demo import CONTROL_NODES, DEMO_RT_PRIORITY
from swingfree_ros.ros.live.scenarios import run_goal, run_operator, send_goal_and_wait
from swingfree_ros.ros.launcher import ProcessGroup, rt_priority_if_permitted, start_graph

pytestmark = pytest.mark.dds

PERIOD_S = 1.4
OMEGA = 2 * math.pi / PERIOD_S
SETTLE_S = 3.0
START = 0.15
# the limits every trajectory here must keep (the shaper refuses a path beyond them)
LIMITS = {'min_position_m': 0.0, 'max_position_m': 0.6, 'max_velocity_m_s': 0.3,
          'max_acceleration_m_s2': 1.0}
# four waypoints (s from the goal's arrival, m) with a reversal at the second
PATH = [(1.2, 0.30), (2.2, 0.42), (3.4, 0.22), (4.4, 0.32)]
# a scripted operator: (seconds, m/s) held in turn, at 20 Hz
STEP_HOLD_REVERSE_RELEASE = [(1.5, 0.15), (1.2, -0.15), (0.5, 0.0)]


@pytest.fixture(scope='module')
def rig(ros_environment, tmp_path_factory):
    """The graph and a client with the shaper's model and limits set; (client, its
    recorder, log dir)."""
    log_dir = tmp_path_factory.mktemp('e2e_goals')
    with ProcessGroup(ros_environment, log_dir,
                      rt_priority_if_permitted(DEMO_RT_PRIORITY)) as group:
        start_graph(group, nodes=CONTROL_NODES)
        with ShaperClient('e2e_goals', record=('joint_states', 'setpoint')) as client:
            recorder = client.recorder
            client.wait_for_graph(timeout=60.0)
            recorder.wait_for_streams(timeout=60.0)
            ok, reason = client.set_parameters({'period_s': PERIOD_S, 'omega_n_rad_s': 0.0,
                                                **LIMITS})
            assert ok, reason
            yield client, recorder, log_dir


def at_rest_at_start(client):
    """Bring the link back to START (a swing-free one-point goal), then the load to rest."""
    assert client.set_parameters({'method': 'zv'})[0]
    if abs(client.latest_setpoint()[1] - START) > 1e-3:
        send_goal_and_wait(client, [(2.0, START)], timeout=30.0)
        client.wait_until_idle()
    success, message = client.reset_axis()
    assert success, message
    time.sleep(0.3)


def load_note(client, before):
    """What the simulated axis dropped and the watchdog did since ``before`` (for messages)."""
    return {k: v - before[k] for k, v in client.status.health().items()}


@pytest.fixture(scope='module')
def trajectory_runs(rig):
    """The four-waypoint goal unshaped (cycloid) and with ZV over the graph:
    {method: (move, recording, figures, load)}.  Every shaper on the same goal is compared
    on the ROS-free core (test_shaper_core); here the goal travels the wire."""
    client, recorder, _ = rig
    out = {}
    for method in ('cycloid', 'zv'):
        at_rest_at_start(client)
        assert client.set_parameters({'method': method})[0]
        before = client.status.health()
        move, recording = run_goal(client, recorder, PATH, settle=SETTLE_S)
        out[method] = (move, recording, recording_metrics(move, recording),
                       load_note(client, before))
    return out


def test_a_multi_point_goal_shaped_leaves_ten_times_less_swing(trajectory_runs):
    unshaped = trajectory_runs['cycloid'][2]['residual_swing_deg']
    assert unshaped > 3.0, trajectory_runs['cycloid'][3]
    move, _, figures, load = trajectory_runs['zv']
    assert move['method'] == 'zv' and move['goal_points'] == len(PATH)
    assert move['kind'] == 'trajectory' and move['shaper'] == 'zv'
    assert 10.0 * figures['residual_swing_deg'] < unshaped, (figures, load)


@pytest.mark.parametrize('method', ['cycloid', 'zv'])
def test_the_trajectory_keeps_the_stroke_and_the_limits_and_ends_at_the_last_point(
        trajectory_runs, method):
    move, recording, figures, load = trajectory_runs[method]
    setpoint = recording['setpoint']
    assert LIMITS['min_position_m'] <= setpoint['position'].min()
    assert setpoint['position'].max() <= LIMITS['max_position_m']
    assert np.abs(setpoint['velocity']).max() <= LIMITS['max_velocity_m_s'] * (1 + 1e-9)
    assert np.abs(setpoint['acceleration']).max() <= \
        LIMITS['max_acceleration_m_s2'] * (1 + 1e-9)
    assert move['start'] == pytest.approx(START, abs=1e-3)
    assert move['target'] == PATH[-1][1]
    assert abs(figures['final_position_error_m']) < 1.5e-3, load


def test_a_one_point_goal_is_a_swing_free_point_to_point_move(rig):
    client, recorder, _ = rig
    at_rest_at_start(client)
    before = client.status.health()
    move, recording = run_goal(client, recorder, [(1.8, 0.45)], settle=SETTLE_S)
    figures = recording_metrics(move, recording)
    assert move['method'] == 'zv' and move['goal_points'] == 1
    assert move['duration'] == pytest.approx(1.8)
    assert abs(figures['final_position_error_m']) < 1.5e-3
    assert figures['residual_relative'] < 0.02, load_note(client, before)


def test_a_point_to_point_method_refuses_a_multi_point_goal_everywhere(rig):
    client, _, log_dir = rig
    assert client.set_parameters({'method': 'ramp_cycloid'})[0]
    held = client.latest_setpoint()[1]
    with pytest.raises(ValueError, match='ramp_cycloid is point-to-point only'):
        send_goal_and_wait(client, PATH)
    state = client.status.shaper_state()
    assert state['last_goal'].startswith('refused: ramp_cycloid is point-to-point only')
    assert state['state'] == 'idle' and client.latest_setpoint()[1] == held
    client.wait_for(lambda: 'point-to-point only' in client.status.shaper_status().get(
        'last_refusal', ''), 3.0, 'the refusal on /diagnostics')
    assert 'last refusal: ramp_cycloid is point-to-point only' in \
        client.status.shaper_status()['message']
    client.wait_for(lambda: 'refused: ramp_cycloid is point-to-point only' in
                    (log_dir / 'shaper_node.log').read_text(), 3.0, 'the refusal in the log')


def test_a_goal_during_a_goal_replaces_it_swing_free(rig):
    client, recorder, _ = rig
    at_rest_at_start(client)
    before = client.status.health()
    recorder.start()
    first = send_goal_and_wait(client, PATH)
    time.sleep(1.5)                        # on the way to the second waypoint
    stop = send_goal_and_wait(client, [(2.0, 0.2)])
    client.wait_until_idle(settle=SETTLE_S)
    recording = recorder.take()
    load = load_note(client, before)
    goal = client.moves[-1]
    assert stop['method'] == 'stop' and stop['stopped_move_id'] == first['move_id']
    assert goal['move_id'] == stop['move_id'] + 1 and goal['method'] == 'zv'
    assert goal['start'] == pytest.approx(stop['target'])
    figures = recording_metrics(goal, recording)
    assert abs(figures['final_position_error_m']) < 1.5e-3, load
    js = recording['joint_states']
    built_up = np.abs(js['swing'][(js['t'] > stop['start_time'] - 0.5) &
                                  (js['t'] < stop['start_time'] + 0.5)]).max()
    assert math.degrees(built_up) > 0.5   # a swing worth cancelling was there at the stop
    assert math.radians(figures['residual_swing_deg']) < 0.1 * built_up, (figures, load)


@pytest.fixture(scope='module')
def operator_runs(rig):
    """The scripted operator with velocity_shaper cycloid (limited, unshaped) and zv:
    {shaper: (motion, recording, figures, load)}."""
    client, recorder, _ = rig
    out = {}
    for shaper in ('cycloid', 'zv'):
        at_rest_at_start(client)
        assert client.set_parameters({'velocity_shaper': shaper})[0]
        before = client.status.health()
        motion, recording = run_operator(client, recorder, STEP_HOLD_REVERSE_RELEASE,
                                         SETTLE_S, OMEGA)
        out[shaper] = (motion, recording, recording_metrics(motion, recording),
                       load_note(client, before))
    return out


def test_a_shaped_operator_leaves_ten_times_less_swing_after_release(operator_runs):
    unshaped = operator_runs['cycloid'][2]['residual_swing_deg']
    shaped = operator_runs['zv'][2]['residual_swing_deg']
    assert unshaped > 2.0, operator_runs['cycloid'][3]
    assert 10.0 * shaped < unshaped, operator_runs['zv'][2:]
    for motion, recording, _, _ in operator_runs.values():
        # the commands took the link up (0.225 m unshaped; ZV delays half of each step by
        # half a period, so the reversal begins before the whole step is done) and back
        assert 0.17 < motion['reference_distance'] < 0.23
        assert np.abs(recording['setpoint']['velocity']).max() <= 0.15 + 1e-9


def test_the_deadman_stops_the_operator_swing_free(rig):
    client, recorder, _ = rig
    at_rest_at_start(client)
    assert client.set_parameters({'velocity_shaper': 'zv'})[0]
    timeout = client.get_parameters(['velocity_command_timeout_s'])[
        'velocity_command_timeout_s']
    before = client.status.health()
    motion, recording = run_operator(client, recorder, [(1.5, 0.15)], SETTLE_S, OMEGA)
    figures = recording_metrics(motion, recording)
    load = load_note(client, before)
    # it kept going for the deadman's timeout after the last command, then stopped
    assert motion['duration'] > 1.5 + timeout - 0.1
    assert figures['peak_swing_deg'] > 1.0
    assert figures['residual_swing_deg'] < 0.05 * figures['peak_swing_deg'], (figures, load)


def test_pushing_toward_the_stroke_end_stops_the_link_before_it(rig):
    client, recorder, _ = rig
    at_rest_at_start(client)
    end = 0.4          # 3 s at 0.15 m/s from START would take the link to 0.6 m
    assert client.set_parameters({'velocity_shaper': 'zv', 'max_position_m': end})[0]
    try:
        motion, recording = run_operator(client, recorder, [(3.0, 0.15), (0.5, 0.0)], 1.0,
                                         OMEGA)
    finally:
        assert client.set_parameters({'max_position_m': LIMITS['max_position_m']})[0]
    position = recording['setpoint']['position']
    assert end - 1e-3 < position.max() <= end
    # the potentiometer reading: the position loop's settling and one count above it
    assert recording['joint_states']['link'].max() < end + 1e-3
    assert motion['target'] == pytest.approx(end, abs=1e-3)


def test_operator_commands_during_a_move_are_rejected_and_counted(rig):
    client, _, _ = rig
    key = 'rejected velocity_command: a move is running; wait for its end or stop it'
    assert client.set_parameters({'method': 'zv'})[0]
    before = client.status.shaper_status().get(key, 0)
    target = 0.45 if client.latest_setpoint()[1] < 0.3 else START
    send_goal_and_wait(client, [(2.5, target)])
    time.sleep(0.2)
    for _ in range(10):
        client.send_velocity(0.1)
        time.sleep(0.05)
    client.wait_for(lambda: client.status.shaper_status().get(key, 0) >= before + 10, 3.0,
                    f'{key!r} on /diagnostics')
    assert client.status.shaper_state()['state'] == 'moving'
    client.wait_until_idle()
    assert client.latest_setpoint()[1] == pytest.approx(target)
