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

"""`swingfree check-driver` over DDS: it passes on the simulated axis alone, and names the
one fault of each stand-in driver (test/driver_standin.py, a driver of its own written
without the package's code) that breaks one rule of the contract; its probe refuses to
move a link near a stroke end or while something else commands the valve, and then
sends nothing; stopped by a signal in the middle of its pulse, its last command is the hold."""
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from swingfree_ros.foundation.graph import GRAPH_NODES, AXIS_SIM_NODE, resolve, \
    TOPIC_JOINT_STATES, TOPIC_VALVE_COMMAND
from swingfree_ros.ros.nodes.parameter_file import default_params_file
from swingfree_ros.ros.nodes.qos import STREAM_QOS

#: solo: the checker judges the rate and jitter it receives.
pytestmark = [pytest.mark.dds, pytest.mark.solo]

STANDIN = Path(__file__).with_name('driver_standin.py')
LINE = re.compile(r'^(PASS|FAIL|SKIP)  (.{24}) (.*)$')
CHECKS = ('joint_states publisher', 'valve_command subscriber', 'QoS', 'rate', 'jitter',
          'stamp offset', 'joint names', 'stroke', 'probe')
PROBE_CHECKS = CHECKS + ('valve sign', 'swing sign', 'hold')


def check_driver(env, *arguments, while_running=None):
    """Run `swingfree check-driver` to its end: (exit status, {check: (status, detail)},
    output); ``while_running()`` is called meanwhile (a probe node's spin)."""
    process = subprocess.Popen(
        [sys.executable, '-m', 'swingfree_ros.frontends.cli.main', 'check-driver',
         '--duration', '1', '--timeout', '20', *arguments],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 90.0
    while process.poll() is None and while_running is not None:
        assert time.monotonic() < deadline, 'check-driver did not end'
        while_running()
    out, err = process.communicate(timeout=90.0)
    verdicts = {}
    for line in out.splitlines():
        match = LINE.match(line)
        if match:
            verdicts[match.group(2).strip()] = (match.group(1), match.group(3))
    return process.returncode, verdicts, out + err


def _failed(verdicts):
    return {name for name, (status, _) in verdicts.items() if status == 'FAIL'}


def _standin(group, *flags):
    return group.start('standin_driver', [sys.executable, str(STANDIN), *flags])


def test_the_simulated_axis_alone_keeps_the_contract(process_group, ros_environment):
    sim = next(spec for spec in GRAPH_NODES if spec.name == AXIS_SIM_NODE)
    process_group.start_node(sim, default_params_file())
    status, verdicts, output = check_driver(ros_environment, '--probe')
    assert status == 0, output
    assert tuple(verdicts) == PROBE_CHECKS, output
    assert all(state == 'PASS' for state, _ in verdicts.values()), output
    assert '/axis_sim_node' in verdicts['joint_states publisher'][1]
    assert '(+u extends)' in verdicts['valve sign'][1]


def test_the_stand_in_as_built_keeps_the_contract(process_group, ros_environment):
    """The stand-in of the cases below, without a flag: each case's fault is its flag's."""
    _standin(process_group)
    status, verdicts, output = check_driver(ros_environment, '--probe')
    assert status == 0 and tuple(verdicts) == PROBE_CHECKS, output
    assert _failed(verdicts) == set(), output


BROKEN = [
    # flags of the stand-in, checker arguments, the check that fails, what its line says
    (('--best-effort',), (), 'QoS', r'/standin_driver: publishes BEST_EFFORT'),
    (('--stamp-offset', '5'), (), 'stamp offset', r'^stamps (4\.9|5\.0)\d* s ahead'),
    (('--joints', 'boom,swing'), (), 'joint names', r"no joint 'link' in \['boom', 'swing'\]"),
    (('--rate', '50'), (), 'rate', r'^(4[5-9]|5[0-5])\.\d Hz received'),
    (('--valve-sign', '-1'), ('--probe',), 'valve sign', r'\+u retracts'),
    (('--swing-sign', '-1'), ('--probe',), 'swing sign', r'went \+[\d.]+° .*: with the '
                                                         'acceleration'),
]


@pytest.mark.parametrize('flags, arguments, check, says', BROKEN,
                         ids=[case[2].replace(' ', '_') for case in BROKEN])
def test_a_stand_in_that_breaks_one_rule_fails_that_check(process_group, ros_environment,
                                                          flags, arguments, check, says):
    _standin(process_group, *flags)
    status, verdicts, output = check_driver(ros_environment, *arguments)
    assert status == 1, output
    assert _failed(verdicts) == {check}, output
    assert re.search(says, verdicts[check][1]), output
    assert f'1 check(s) failed: {check}' in output


def _watch(probe, joint_states=True):
    """The valve commands anybody sends and the link positions, seen from the test."""
    commands = probe.collect(Float64MultiArray, resolve(TOPIC_VALVE_COMMAND))
    links = []
    if joint_states:
        probe.node.create_subscription(
            JointState, resolve(TOPIC_JOINT_STATES),
            lambda message: links.append(message.position[0]), STREAM_QOS)
    return commands, links


def test_the_probe_refuses_near_a_stroke_end_and_sends_nothing(process_group, probe,
                                                               ros_environment):
    standin = _standin(process_group, '--position', '0.03')
    commands, links = _watch(probe)
    assert probe.spin_until(lambda: len(links) > 50, 30.0), process_group.log_text(
        standin.name)
    status, verdicts, output = check_driver(ros_environment, '--probe',
                                            while_running=lambda: probe.spin_for(0.1))
    probe.spin_for(0.5)
    assert status == 1 and _failed(verdicts) == {'probe'}, output
    assert 'refused' in verdicts['probe'][1] and '30 mm from a stroke end' in \
        verdicts['probe'][1], output
    assert [verdicts[name][0] for name in ('valve sign', 'swing sign', 'hold')] == \
        ['SKIP'] * 3
    assert commands == [], 'the refused probe sent valve commands'
    assert np.ptp(links) < 5e-4, f'the link moved: {min(links)} .. {max(links)} m'
    assert abs(np.mean(links) - 0.03) < 1e-4
    process_group.stop()
    assert 'valve commands taken: 0' in process_group.log_text(standin.name)


def test_the_probe_refuses_while_something_else_commands_the_valve(process_group, probe,
                                                                   ros_environment):
    _standin(process_group)
    publisher = probe.node.create_publisher(Float64MultiArray, resolve(TOPIC_VALVE_COMMAND),
                                            STREAM_QOS)
    probe.node.create_timer(0.01, lambda: publisher.publish(Float64MultiArray(data=[0.0])))
    status, verdicts, output = check_driver(ros_environment, '--probe',
                                            while_running=lambda: probe.spin_for(0.1))
    assert status == 1 and _failed(verdicts) == {'probe'}, output
    assert re.search(r'refused: /probe_\w+ publishes valve commands', verdicts['probe'][1]), \
        output


def test_a_stop_signal_during_the_probe_ends_on_the_hold_command(process_group, probe,
                                                                 ros_environment):
    standin = _standin(process_group)
    commands, _ = _watch(probe, joint_states=False)
    process = subprocess.Popen(
        [sys.executable, '-m', 'swingfree_ros.frontends.cli.main', 'check-driver', '--probe',
         '--probe-duration', '1.0', '--duration', '1', '--timeout', '20'],
        env=ros_environment, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        for line in process.stdout:
            if line.startswith('PASS  stroke'):
                break
        probe.spin_for(0.4)                     # inside the pulse's first second
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=30) == 130, process.stderr.read()
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    probe.spin_for(0.5)
    assert commands and commands[-1].data[0] == 0.0, [c.data[0] for c in commands]
    assert any(c.data[0] > 0.0 for c in commands), 'the pulse had not started'
    process_group.stop()
    taken, last = re.search(r'valve commands taken: (\d+), the last (\S+)',
                            process_group.log_text(standin.name)).groups()
    assert int(taken) > 50 and float(last) == 0.0     # what the valve itself got last


def test_a_graph_on_sim_time_is_checked_against_clock(process_group, ros_environment):
    """The simulated axis with use_sim_time stamps from /clock's zero: the stamps are right
    for its graph, and wrong for this computer's clock."""
    sim = next(spec for spec in GRAPH_NODES if spec.name == AXIS_SIM_NODE)
    process_group.start_node(sim, default_params_file(),
                             {'use_sim_time': True, 'publish_clock': True})
    status, verdicts, output = check_driver(ros_environment, '--use-sim-time')
    assert status == 0, output
    assert re.match(r'stamps \d+\.\d ms (behind|ahead of) /clock', verdicts['stamp offset'][1])
    status, verdicts, output = check_driver(ros_environment)
    assert status == 1 and _failed(verdicts) == {'stamp offset'}, output
