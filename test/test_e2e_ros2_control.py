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

"""The shaper in front of ros2_control, over real DDS, with no controller_node and no
simulated axis: ``output: forward_command`` and ``output: joint_trajectory`` against
stand-ins of forward_command_controller and joint_trajectory_controller
(test/ros2_control_standins.py, written from those controllers' documentation, no package
code), each driving a position-controlled axis of its own that carries a pendulum of its own
(1.4 s), on the joints ``boom_slide`` and ``rope_angle``.

* In both modes a ``zvd`` goal of 0.15 m in 2.5 s on ``shaper_node/joint_trajectory``
  arrives within 2 mm and leaves a free swing below 1 % of the swing an unshaped 1.2 s
  cycloid over the same distance leaves on the same stand-in (its model, run offline);
  ``~/state`` follows the move from ``joint_states`` (moving, idle, the residual it measured).
* forward_command: the commands come at the servo rate.  joint_trajectory: the goal reaches
  the stand-in as one trajectory stamped with the move's start, points at most 10 ms apart;
  operator commands reach it as horizons at 20 Hz or more, each accepted, and the link comes
  to rest where the shaper holds it, swing-free.
"""
from pathlib import Path
import sys

import numpy as np
import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

from swingfree_ros.foundation.graph import GRAPH_NODES, Joints
from swingfree_ros.ros.launcher import ProcessGroup, rt_priority_if_permitted
from swingfree_ros.ros.live.client import ShaperClient
from swingfree_ros.ros.live.demo import DEMO_RT_PRIORITY
from swingfree_ros.ros.nodes.parameter_file import default_params_file
import ros2_control_standins as standins

#: solo: a forward stream that stalls steps the position command, and the horizons' cadence
#: is timed.
pytestmark = [pytest.mark.dds, pytest.mark.solo]

STANDINS = Path(__file__).resolve().parent / 'ros2_control_standins.py'
RATE = 250.0
JOINTS = Joints('boom_slide', 'rope_angle')
START, DISTANCE = 0.15, 0.15
GOAL = [(2.5, START + DISTANCE)]
#: the free swing is fitted from this long after the motion ends, over this long.
SETTLE_S, WINDOW_S = 0.3, 2.1
#: output -> (stand-in mode, controller name, the shaper's topic, the controller's input)
CONTROLLERS = {
    'forward_command': ('forward', 'boom_position_controller', 'commands', 'commands'),
    'joint_trajectory': ('trajectory', 'boom_trajectory_controller', 'shaped_trajectory',
                         'joint_trajectory'),
}


def free_swing(t, theta, t_from, t_to):
    """Amplitude (rad) of the swing at the pendulum's frequency over [t_from, t_to]."""
    inside = (t >= t_from) & (t <= t_to)
    assert inside.sum() > 100, (t_from, t_to, t[:1], t[-1:])
    w = standins.OMEGA * t[inside]
    basis = np.column_stack([np.cos(w), np.sin(w), np.ones_like(w)])
    (a, b, _), *_ = np.linalg.lstsq(basis, theta[inside], rcond=None)
    return float(np.hypot(a, b))


@pytest.fixture(scope='module')
def cycloid_swing():
    """The free swing an unshaped 1.2 s cycloid of DISTANCE leaves on the stand-in's axis."""
    duration = 1.2
    axis = standins.PendulumAxis(START)

    def command(t):
        s = min(max(t / duration, 0.0), 1.0)
        return START + DISTANCE * (s - np.sin(2 * np.pi * s) / (2 * np.pi))
    t, theta = [], []
    for k in range(int((duration + SETTLE_S + WINDOW_S) * RATE) + 1):
        axis.advance(k / RATE, command)
        t.append(k / RATE)
        theta.append(axis.state[2])
    swing = free_swing(np.array(t), np.array(theta), duration + SETTLE_S,
                       duration + SETTLE_S + WINDOW_S)
    assert swing > 0.05        # a large swing: the 1 % below is far above the noise
    return swing


@pytest.fixture
def rt_group(ros_environment, tmp_path):
    """A process group whose nodes run under SCHED_FIFO where permitted, as a controller
    manager's loop and the servo nodes of the other end-to-end tests do."""
    with ProcessGroup(ros_environment, tmp_path / 'logs',
                      rt_priority_if_permitted(DEMO_RT_PRIORITY)) as group:
        yield group


def start_rig(process_group, output):
    """The stand-in of ``output``'s controller and the shaper remapped onto it; the
    controller's input topic."""
    mode, controller, topic, controller_input = CONTROLLERS[output]
    process_group.start('standin', [sys.executable, str(STANDINS), mode, controller,
                                    JOINTS.link, JOINTS.swing, str(START), str(RATE),
                                    str(process_group.rt_priority)])
    shaper = {spec.name: spec for spec in GRAPH_NODES}['shaper_node']
    target = f'/{controller}/{controller_input}'
    process_group.start_node(shaper, default_params_file(), {
        'servo_rate_hz': RATE, 'joint': JOINTS.link, 'swing_joint': JOINTS.swing,
        'output': output, 'method': 'zvd', 'period_s': standins.PERIOD_S},
        remaps={topic: target})
    return target


def joint_series(messages):
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in messages])
    link = np.array([m.position[0] for m in messages])
    swing = np.array([m.position[1] for m in messages])
    return t, link, swing


def stamp_of(message):
    return message.header.stamp.sec + 1e-9 * message.header.stamp.nanosec


def run_goal(client, probe):
    """Send GOAL, spin the probe until the free swing after it is recorded and the shaper
    has measured it; the move dict."""
    client.wait_for_goal_subscriber(30.0)
    known = len(client.moves)
    client.send_goal(GOAL)
    assert probe.spin_until(lambda: len(client.moves) > known, 30.0), \
        client.status.shaper_state()
    move = client.moves[known]
    end = move['start_time'] + move['duration']
    assert probe.spin_until(lambda: client.now() > end + SETTLE_S + WINDOW_S, 30.0)
    assert probe.spin_until(lambda: client.status.shaper_state().get('residual_move_id')
                            == move['move_id'], 10.0), client.status.shaper_state()
    return move


def check_goal(client, joint_states, move, cycloid_swing):
    """The goal arrived within 2 mm and left below 1 % of the cycloid's swing."""
    t, link, swing = joint_series(joint_states)
    end = move['start_time'] + move['duration']
    assert abs(link[-1] - (START + DISTANCE)) < 2e-3, (link[-1], client.status.shaper_state())
    share = free_swing(t, swing, end + SETTLE_S, end + SETTLE_S + WINDOW_S) / cycloid_swing
    assert share < 0.01, share
    state = client.status.shaper_state()
    assert state['state'] == 'idle' and state['moves'] == move['move_id'], state
    assert state['measured_residual'] < 0.01, state
    print(f'{move["method"]} goal: {1e3 * abs(link[-1] - START - DISTANCE):.2f} mm from the '
          f'target, {np.degrees(share * cycloid_swing):.4f} deg of free swing, {100 * share:.3f} '
          f'% of the cycloid\'s {np.degrees(cycloid_swing):.2f} deg; the shaper measured '
          f'{100 * state["measured_residual"]:.3f} % of a step')
    return share


def wait_for_shaper(client, probe):
    assert probe.spin_until(lambda: client.status.shaper_state().get('state') == 'idle',
                            60.0), client.status.shaper_state()


def test_forward_commands_drive_a_position_controller(rt_group, probe, cycloid_swing):
    commands_topic = start_rig(rt_group, 'forward_command')
    joint_states = probe.collect(JointState, 'joint_states')
    commands = []
    probe.node.create_subscription(Float64MultiArray, commands_topic,
                                   lambda m: commands.append(probe.node.get_clock().now()), 10)
    with ShaperClient('e2e_forward', joints=JOINTS) as client:
        wait_for_shaper(client, probe)
        assert client.status.shaper_state()['held_position_m'] == pytest.approx(START, abs=1e-3)
        move = run_goal(client, probe)
        share = check_goal(client, joint_states, move, cycloid_swing)
        seconds = (commands[-1] - commands[0]).nanoseconds * 1e-9
        assert len(commands) / seconds == pytest.approx(RATE, rel=0.1)
    print(f'forward_command: {100 * share:.3f} % of the cycloid\'s swing')
    assert 'rejected' not in rt_group.log_text('standin')


def test_trajectories_drive_a_trajectory_controller(rt_group, probe, cycloid_swing):
    trajectory_topic = start_rig(rt_group, 'joint_trajectory')
    joint_states = probe.collect(JointState, 'joint_states')
    received = probe.collect(JointTrajectory, trajectory_topic)
    with ShaperClient('e2e_trajectory', joints=JOINTS) as client:
        wait_for_shaper(client, probe)
        move = run_goal(client, probe)
        share = check_goal(client, joint_states, move, cycloid_swing)
        sent, = received                 # the move, once
        times = [p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in sent.points]
        assert stamp_of(sent) == pytest.approx(move['start_time'], abs=1e-6)
        assert times[-1] == pytest.approx(move['duration'], abs=1e-6)
        assert max(np.diff(times)) <= 0.01 + 1e-9
        assert sent.points[-1].positions[0] == pytest.approx(START + DISTANCE, abs=1e-9)

        # operator commands: 0.08 m/s for 1 s at 20 Hz, then silence (the deadman stops it)
        del received[:]
        client.wait_for_velocity_subscriber(10.0)
        began = client.now()
        while client.now() < began + 1.0:
            client.send_velocity(0.08)
            probe.spin_for(0.05)
        assert probe.spin_until(lambda: client.status.shaper_state().get('state') == 'idle',
                                10.0), client.status.shaper_state()
        rest = client.now()
        probe.spin_for(SETTLE_S + WINDOW_S)
        held = client.status.shaper_state()['held_position_m']
    stamps = np.array([stamp_of(m) for m in received])     # when each was sent
    driving = stamps[stamps < began + 1.0]
    assert len(driving) >= 20 and np.diff(driving).max() < 0.05, np.diff(driving)
    assert all(m.points[-1].velocities[0] == 0.0 for m in received)
    t, link, swing = joint_series(joint_states)
    assert held > START + DISTANCE + 0.05 and abs(link[-1] - held) < 2e-3, (held, link[-1])
    operator_share = free_swing(t, swing, rest + SETTLE_S, rest + SETTLE_S + WINDOW_S) \
        / cycloid_swing
    assert operator_share < 0.02, operator_share
    print(f'joint_trajectory: goal {100 * share:.3f} %, operator {100 * operator_share:.3f} % '
          f'of the cycloid\'s swing; {len(driving)} horizons in 1 s of commands')
    assert 'rejected' not in rt_group.log_text('standin')
