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

"""The setpoint stream over real DDS: a bumpless start on a rig that is not where the
configuration says, the stream going on while a long plan is computed, and an
identification that a stalled simulation cannot corrupt."""
import math
import os
import signal
import threading
import time

import numpy as np
import pytest

from swingfree_ros.estimation import metrics
from swingfree_ros.ros.live.client import ShaperClient
from swingfree_ros.ros.live.demo import CONTROL_NODES, DEMO_RT_PRIORITY
from swingfree_ros.ros.launcher import ProcessGroup, rt_priority_if_permitted, start_graph
from swingfree_ros.rig import RigParams

#: solo: it measures the stream's rate and gaps.
pytestmark = pytest.mark.solo

RIG_OMEGA = RigParams.default().pendulum.omega_n


def _graph(ros_environment, log_dir, **axis):
    group = ProcessGroup(ros_environment, log_dir, rt_priority_if_permitted(DEMO_RT_PRIORITY))
    start_graph(group, nodes=CONTROL_NODES, overrides={'axis_sim_node': axis} if axis else None)
    return group


@pytest.mark.dds
def test_the_graph_starts_bumpless_where_the_link_is(ros_environment, tmp_path):
    # The link rests at 0.42 m; the configuration's old start position was 0.15 m.
    with _graph(ros_environment, tmp_path, initial_position_m=0.42) as group, \
            ShaperClient('bumpless', record=('joint_states', 'setpoint', 'true_state')) as client:
        recorder = client.recorder
        recorder.start()
        client.wait_for_graph(timeout=60.0)
        recorder.wait_for_streams(timeout=60.0)
        time.sleep(2.0)
        recording = recorder.take()
        assert client.status.shaper_state()['held_position_m'] == pytest.approx(0.42, abs=1e-3)
        codes = group.stop()
    assert codes == {name: 0 for name in codes}
    true = recording['true_state']
    setpoints = recording['setpoint']
    assert setpoints['t'].size > 100
    # the first setpoint already is the measured position, and it never moves
    assert np.ptp(setpoints['position']) == 0.0
    assert setpoints['position'][0] == pytest.approx(0.42, abs=1e-3)
    # the link did not move (the loop settles on the potentiometer's reading: a count or
    # two, 0.16 mm each) and no swing was excited
    assert np.ptp(true['link']) < 1e-3
    assert np.degrees(np.max(np.abs(true['swing']))) < 0.05


@pytest.mark.dds
def test_the_stream_keeps_its_rate_while_a_long_plan_is_computed(ros_environment, tmp_path):
    with _graph(ros_environment, tmp_path) as group, \
            ShaperClient('planning', record=('setpoint',)) as client:
        recorder = client.recorder
        client.wait_for_graph(timeout=60.0)
        # fastest_zvd: the LP planner, a second or more; the stream must not wait for it
        assert client.set_parameters({
            'method': 'fastest_zvd', 'target_m': client.target_for(0.3), 'duration_s': 0.0,
            'max_velocity_m_s': 0.29, 'max_acceleration_m_s2': 90.0})[0]
        recorder.start()
        asked = client.now()
        success, message, move = client.start_move(timeout=60.0)
        recording = recorder.take()
        assert success, message
        client.wait_until_idle(settle=0.5)
        group.stop()
    planning = move['start_time'] - asked
    assert planning > 0.3, f'the plan took {planning:.3f} s: not a long plan'
    stamps = recording['setpoint']['t']
    during = stamps[(stamps > asked) & (stamps < move['start_time'])]
    rate = move['servo_rate_hz']
    # setpoint stamps are the shaper's tick times: none may be missing over the plan
    # (>= 99 % where the machine is not overloaded; a generous floor for a busy CI)
    assert during.size >= 0.8 * planning * rate, (during.size, planning * rate)
    assert np.max(np.diff(during)) < 0.1


@pytest.mark.dds
def test_a_stall_of_the_simulation_does_not_corrupt_the_identification(
        ros_environment, tmp_path):
    with _graph(ros_environment, tmp_path) as group, \
            ShaperClient('stalled', record=('joint_states',)) as client:
        recorder = client.recorder
        client.wait_for_graph(timeout=60.0)
        recorder.wait_for_streams(timeout=60.0)
        # the shaper believes a period 20 % too long; the rig's is RIG_OMEGA
        assert client.set_parameters({'period_s': 1.2 * 2 * math.pi / RIG_OMEGA,
                                      'omega_n_rad_s': 0.0})[0]
        axis = group.child('axis_sim_node')
        recorder.start()
        answer = {}
        thread = threading.Thread(target=lambda: answer.update(result=client.identify(90.0)))
        thread.start()
        # stall the axis for 0.4 s inside the free-swing recording (it opens 0.3 s after
        # the identification move and lasts 3 s; a stall during the move itself would be
        # a fault that abandons it)
        known = len(client.moves)
        client.wait_for(lambda: len(client.moves) > known, 60.0, 'the identification move')
        move = client.moves[-1]
        client.wait_for(lambda: client.now() > move['start_time'] + move['duration'] + 1.0,
                        10.0, 'the free swing')
        os.kill(axis.pid, signal.SIGSTOP)
        time.sleep(0.4)
        os.kill(axis.pid, signal.SIGCONT)
        thread.join(timeout=120.0)
        recording = recorder.take()
        status = client.status.shaper_status()
        group.stop()
    success, message = answer['result']
    stamps = recording['joint_states']['t']
    assert np.max(np.diff(stamps)) > 0.3            # the stall is a gap in the stamps
    assert success, message
    assert status['identified_omega_n_rad_s'] == pytest.approx(RIG_OMEGA, rel=0.005), message
    assert status['identification_trusted'] is True


def test_a_gap_cannot_shift_the_fitted_phase():
    """Offline: a free swing whose model paused for 0.35 s in the middle of the record.

    Fitted across the gap as one segment the phase would jump; per gap-free segment the
    frequency is found and the amplitude measured as without a gap."""
    from swingfree_ros.estimation.swing_estimate import estimate_swing
    omega, pause = RIG_OMEGA, 0.35
    t = np.arange(0.0, 3.0, 0.002)
    model_time = np.where(t < 1.2, t, t - pause)
    keep = (t < 1.2) | (t >= 1.2 + pause)
    theta = 0.05 * np.cos(omega * model_time)
    t, theta = t[keep], theta[keep]
    estimate = estimate_swing(t, theta, amplitude_correction=False)
    assert estimate.omega_n == pytest.approx(omega, rel=1e-4)
    assert estimate.amplitude == pytest.approx(0.05, rel=1e-3)
    assert metrics.swing_amplitude(t, theta, 0.0, omega) == pytest.approx(0.05, rel=1e-3)
    # the same record fitted as one stretch: visibly wrong (what the gap would have done)
    single = np.polyfit(np.cos(omega * t), theta, 1)[0]
    assert abs(single - 0.05) > 0.01
