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

"""axis_sim_node as a separate process over DDS: topics, open-loop response, one clock,
the fail-safe valve, reset, parameters, shutdown."""
import math
import os
import signal
import time

import numpy as np
import pytest
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from swingfree_ros.foundation import graph
from swingfree_ros.ros.nodes.diagnostics import ERROR, OK, WARN
from swingfree_ros.ros.nodes.qos import STREAM_QOS
from swingfree_ros.foundation.graph import GRAPH_NODES
from swingfree_ros.ros.nodes.parameter_file import default_params_file

#: solo: the model must keep real time.
pytestmark = pytest.mark.solo

SIM = [n for n in GRAPH_NODES if n.name == 'axis_sim_node'][0]
RATE = 200.0  # keeps the test light while other tests share the CPUs
TRUE_STATE = graph.resolve(graph.TOPIC_TRUE_STATE, '/', graph.AXIS_SIM_NODE)
RESET = graph.resolve(graph.SERVICE_RESET, '/', graph.AXIS_SIM_NODE)
COMMANDS = graph.resolve(graph.TOPIC_VALVE_COMMAND)
JOINT_STATES = graph.resolve(graph.TOPIC_JOINT_STATES)


def _start(group, name=None, **overrides):
    # the probe's 100 Hz commands may pause on a busy machine: a lenient fail-safe here
    values = {'servo_rate_hz': RATE, 'failsafe_timeout_s': 0.5, **overrides}
    return group.start_node(SIM, default_params_file(), values, name=name)


def _stamps(messages):
    return np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in messages])


def _command_stream(probe, value):
    """Publish ``value`` as the spool command at 100 Hz from the probe; returns the timer."""
    publisher = probe.node.create_publisher(Float64MultiArray, COMMANDS, STREAM_QOS)
    return probe.node.create_timer(0.01, lambda: publisher.publish(
        Float64MultiArray(data=[value])))


def test_publishes_pots_truth_and_pressures_and_follows_a_held_command(process_group, probe):
    _start(process_group)
    measured = probe.collect(JointState, JOINT_STATES)
    truth = probe.collect(JointState, TRUE_STATE)
    pressure_a = probe.collect(FluidPressure, graph.resolve(
        graph.TOPIC_PRESSURE_A, '/', graph.AXIS_SIM_NODE))
    pressure_b = probe.collect(FluidPressure, graph.resolve(
        graph.TOPIC_PRESSURE_B, '/', graph.AXIS_SIM_NODE))
    probe.watch_diagnostics()
    assert probe.spin_until(lambda: len(measured) > 20 and len(truth) > 20
                            and pressure_a and pressure_b, 30.0), \
        process_group.log_text('axis_sim_node')
    assert list(measured[-1].name) == ['link', 'swing']
    assert list(truth[-1].name) == ['link', 'swing', 'spool']
    # At rest the holding spool keeps the link at its start position (0.15 m).
    assert abs(measured[-1].position[0] - 0.15) < 1e-3
    assert abs(truth[-1].position[0] - 0.15) < 1e-4
    # The chamber pressures balance (P1 A1 = P2 A2, docs/design.md §4: about 26.5 / 43.5 bar).
    p1, p2 = pressure_a[-1].fluid_pressure, pressure_b[-1].fluid_pressure
    assert 20e5 < p1 < p2 < 50e5
    assert abs(truth[-1].effort[0]) < 0.01 * p1 * 8.04e-4
    # 50 Hz against the servo rate (stamps: the model's clock)
    assert np.median(np.diff(_stamps(pressure_a))) == pytest.approx(1.0 / 50.0, rel=0.05)
    assert np.median(np.diff(_stamps(truth))) == pytest.approx(1.0 / RATE, rel=0.05)

    _command_stream(probe, 0.2)
    start = truth[-1].position[0]
    assert probe.spin_until(lambda: truth[-1].position[0] > start + 0.02, 20.0)
    last = truth[-1]
    assert last.velocity[0] > 0.0
    assert abs(last.position[2] - 0.2) < 0.02          # spool follows the command
    assert probe.spin_until(lambda: '/axis_sim_node' in probe.diagnostics
                            and probe.diagnostics['/axis_sim_node'][2]['commands_received'] > 0,
                            10.0)
    level, message, values = probe.diagnostics['/axis_sim_node']
    # OK, or WARN only because a loaded machine made the loop miss periods.
    assert level == OK or (level == WARN and 'loop gaps' in message), message
    assert values['spool_command'] == 0.2 and values['nominal_rate_hz'] == RATE
    assert values['model'] == 'full' and values['at_end_stop'] is False


def test_stamps_are_model_time_and_a_stall_shows_as_a_gap(process_group, probe):
    child = _start(process_group, max_catch_up_s=0.05)
    measured = probe.collect(JointState, JOINT_STATES)
    probe.watch_diagnostics()
    assert probe.spin_until(lambda: len(measured) > 100, 30.0)
    os.kill(child.pid, signal.SIGSTOP)          # an injected stall of the simulated axis
    time.sleep(0.6)
    os.kill(child.pid, signal.SIGCONT)
    count = len(measured)
    assert probe.spin_until(lambda: len(measured) > count + 100, 30.0)
    assert probe.spin_until(lambda: probe.diagnostics.get('/axis_sim_node', (0, '', {}))[2]
                            .get('drops', 0) >= 1, 30.0), process_group.log_text('axis_sim_node')
    stamps = _stamps(measured)
    steps = np.diff(stamps)
    assert np.all(steps > 0.0)                  # monotonic
    # every stamp is a whole number of model steps after the first: the model's own time
    periods = (stamps - stamps[0]) * RATE
    assert np.max(np.abs(periods - np.round(periods))) < 1e-3
    # the stall is one gap as long as the time the model paused, not a stretched signal
    values = probe.diagnostics['/axis_sim_node'][2]
    gap = float(np.max(steps))
    assert 0.4 < gap < 0.8
    assert abs(gap - values['dropped_time_s'] - 0.05) < 0.05
    level, message, _ = probe.diagnostics['/axis_sim_node']
    assert 'paused' in message or level != OK


def test_the_valve_goes_to_its_fail_safe_position_when_commands_stop(process_group, probe):
    _start(process_group, failsafe_timeout_s=0.2)
    truth = probe.collect(JointState, TRUE_STATE)
    probe.watch_diagnostics()
    timer = _command_stream(probe, 0.15)
    assert probe.spin_until(lambda: truth and truth[-1].position[0] > 0.2, 30.0), \
        process_group.log_text('axis_sim_node')
    timer.cancel()                              # the controller "dies"
    assert probe.spin_until(lambda: abs(truth[-1].position[2] + 0.0124) < 0.002
                            and abs(truth[-1].velocity[0]) < 1e-3, 5.0)   # hydraulic null
    stopped_at = truth[-1].position[0]
    probe.spin_for(0.5)
    assert abs(truth[-1].position[0] - stopped_at) < 1e-3       # and it stays
    assert probe.spin_until(lambda: probe.diagnostics.get('/axis_sim_node', (0, '', {}))[2]
                            .get('failsafe_active') is True, 5.0)
    level, message, values = probe.diagnostics['/axis_sim_node']
    assert level == ERROR and 'fail-safe' in message and values['failsafe_engagements'] == 1
    _command_stream(probe, -0.1)                # fresh commands take over again
    assert probe.spin_until(lambda: truth[-1].position[0] < stopped_at - 0.01, 10.0)


def test_bad_commands_are_rejected_and_never_act(process_group, probe):
    _start(process_group)
    truth = probe.collect(JointState, TRUE_STATE)
    probe.watch_diagnostics()
    assert probe.spin_until(lambda: len(truth) > 10, 30.0)
    publisher = probe.node.create_publisher(Float64MultiArray, COMMANDS, STREAM_QOS)
    bad = [[], [0.1, 0.2], [math.nan], [math.inf], [1e300], [-5.0], [1.5]]
    for data in bad * 5:
        publisher.publish(Float64MultiArray(data=data))
        probe.spin_for(0.01)
    probe.spin_for(0.5)
    assert abs(truth[-1].position[0] - 0.15) < 1e-4
    assert probe.spin_until(lambda: probe.diagnostics.get('/axis_sim_node', (0, '', {}))[2]
                            .get('rejected_messages', 0) >= 30, 10.0)
    values = probe.diagnostics['/axis_sim_node'][2]
    assert values['commands_received'] == 0
    assert values['rejected valve_command: not a spool command in [-1, 1]'] >= 20


def test_reset_puts_the_load_at_rest_without_a_restart(process_group, probe):
    child = _start(process_group, initial_position_m=0.3)
    truth = probe.collect(JointState, TRUE_STATE)
    assert probe.spin_until(lambda: truth, 30.0)
    assert truth[0].position[0] == pytest.approx(0.3, abs=1e-4)
    timer = _command_stream(probe, 0.6)
    assert probe.spin_until(lambda: truth[-1].position[0] > 0.36, 30.0)
    timer.cancel()
    assert probe.spin_until(lambda: abs(truth[-1].velocity[0]) < 1e-3, 5.0)
    assert abs(truth[-1].position[1]) > math.radians(1.0)      # the stop left a swing
    client = probe.node.create_client(Trigger, RESET)
    assert client.wait_for_service(timeout_sec=10.0)
    future = client.call_async(Trigger.Request())
    assert probe.spin_until(future.done, 10.0)
    assert future.result().success, future.result().message
    where = truth[-1].position[0]
    probe.spin_for(0.3)
    assert abs(truth[-1].position[1]) < 1e-6 and abs(truth[-1].velocity[1]) < 1e-6
    assert abs(truth[-1].position[0] - where) < 1e-3
    stamps = _stamps(truth)
    assert np.all(np.diff(stamps) > 0)                   # the model's clock went on
    assert child.returncode() is None


def test_pendulum_override_changes_the_true_natural_frequency(process_group, probe):
    _start(process_group, pendulum_period_s=1.6, pendulum_mass_kg=3.0, model='quasi_static')
    probe.watch_diagnostics()
    assert probe.spin_until(lambda: '/axis_sim_node' in probe.diagnostics, 30.0), \
        process_group.log_text('axis_sim_node')
    values = probe.diagnostics['/axis_sim_node'][2]
    assert math.isclose(values['omega_n_rad_s'], 2.0 * math.pi / 1.6, rel_tol=1e-4)
    assert values['model'] == 'quasi_static'
    process_group.stop()
    # IG = 0: a point mass at r = 0.4 m, omega_n = sqrt(g / r) (paper eq. 5).
    _start(process_group, name='point_mass', pendulum_inertia_cg_kg_m2=0.0)
    probe.diagnostics.clear()
    assert probe.spin_until(lambda: '/axis_sim_node' in probe.diagnostics, 30.0), \
        process_group.log_text('point_mass')
    omega = probe.diagnostics['/axis_sim_node'][2]['omega_n_rad_s']
    assert math.isclose(omega, math.sqrt(9.81 / 0.40), rel_tol=1e-4)


def test_bad_parameters_are_refused_with_the_reason(process_group):
    # what the schema refuses is refused before the process starts (one line) ...
    with pytest.raises(ValueError, match="unknown model 'bogus'; choose one of full, linear, "
                                         'quasi_static'):
        _start(process_group, model='bogus')
    with pytest.raises(ValueError, match=r'servo_rate_hz must be a number in \[10, 2000\]'):
        _start(process_group, name='too_fast', servo_rate_hz=5000.0)
    # ... what only the node can judge ends it with exit 2 and one line
    too_short = _start(process_group, name='too_short', pendulum_period_s=0.5)
    assert too_short.process.wait(timeout=30) == 2
    assert 'shorter than the point-mass limit' in process_group.log_text('too_short')
    outside = _start(process_group, name='outside', initial_position_m=5.0)
    assert outside.process.wait(timeout=30) == 2
    assert 'outside the stroke' in process_group.log_text('outside')
    for name in ('too_short', 'outside'):
        assert 'Traceback' not in process_group.log_text(name)
