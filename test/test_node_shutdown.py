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

"""Every node stops cleanly on SIGINT, SIGTERM and SIGHUP under the EventsExecutor: exit 0,
no traceback, no hang, again and again (the graph is started and signalled in a loop); a
child that does not stop has its stacks written to its log before the SIGKILL."""
import signal
import sys
import time

import pytest

from swingfree_ros.foundation.signals import STACK_DUMP_SIGNAL
from swingfree_ros.foundation.graph import GRAPH_NODES
from swingfree_ros.ros.nodes.parameter_file import default_params_file

#: each node's log line once it is built and spinning (the signal then meets the spin)
READY = {'axis_sim_node': 'axis model', 'controller_node': 'position controller',
         'shaper_node': 'setpoint stream', 'recorder_node': 'recording'}


# Each signal ends a whole graph; SIGINT, the usual one, twice in a row (a race between the
# signal and a node's start-up or spin shows as an unclean exit in either round).  The
# signals share one handler, so the other two once each.
@pytest.mark.parametrize('signum,rounds', [
    pytest.param(signal.SIGINT, 2, id='SIGINT-twice'),
    pytest.param(signal.SIGTERM, 1, id='SIGTERM'), pytest.param(signal.SIGHUP, 1, id='SIGHUP')])
def test_every_node_stops_cleanly_on_a_signal_every_time(process_group, tmp_path, signum,
                                                         rounds):
    for round_ in range(rounds):
        children = []
        for spec in GRAPH_NODES:
            overrides = {'bag_dir': str(tmp_path / f'bag_{round_}')} \
                if spec.name == 'recorder_node' else {}
            children.append(process_group.start_node(
                spec, default_params_file(), overrides, name=f'{spec.name}_{round_}'))
        names = [child.name for child in children]
        deadline = time.monotonic() + 60.0
        while not all(READY[name.rsplit('_', 1)[0]] in process_group.log_text(name)
                      for name in names):
            assert time.monotonic() < deadline, [process_group.log_text(n)[-300:]
                                                 for n in names]
            time.sleep(0.05)
        time.sleep(0.5)                 # a few hundred servo ticks and messages
        for child in children:
            child.process.send_signal(signum)
        for child in children:
            assert child.process.wait(timeout=15) == 0, process_group.log_text(child.name)
            log = process_group.log_text(child.name)
            assert 'Traceback' not in log and 'Exception' not in log, log
        assert (tmp_path / f'bag_{round_}' / 'metadata.yaml').is_file()   # bag closed


def test_a_node_writes_its_stacks_on_the_dump_signal_and_runs_on(process_group):
    spec = next(spec for spec in GRAPH_NODES if spec.name == 'controller_node')
    child = process_group.start_node(spec, default_params_file())
    deadline = time.monotonic() + 60.0
    while READY['controller_node'] not in process_group.log_text(child.name):
        assert time.monotonic() < deadline, process_group.log_text(child.name)[-300:]
        time.sleep(0.05)
    child.process.send_signal(STACK_DUMP_SIGNAL)
    while ' in <module>' not in process_group.log_text(child.name):    # the main thread's end
        assert time.monotonic() < deadline, process_group.log_text(child.name)[-300:]
        time.sleep(0.05)
    log = process_group.log_text(child.name)
    assert 'most recent call first' in log and ' in run_nodes' in log, log[-2000:]
    assert child.returncode() is None
    assert process_group.stop_child(child) == 0


def test_a_child_that_ignores_the_stop_signals_has_its_stacks_written_before_sigkill(
        process_group):
    script = ('import faulthandler, signal, time\n'
              f'faulthandler.register({int(STACK_DUMP_SIGNAL)}, all_threads=True)\n'
              'signal.signal(signal.SIGINT, signal.SIG_IGN)\n'
              'signal.signal(signal.SIGTERM, signal.SIG_IGN)\n'
              'print("ignoring", flush=True)\n'
              'def stuck_here():\n'
              '    time.sleep(120)\n'
              'stuck_here()\n')
    child = process_group.start('stubborn', [sys.executable, '-c', script])
    deadline = time.monotonic() + 30.0
    while 'ignoring' not in process_group.log_text(child.name):
        assert time.monotonic() < deadline
        time.sleep(0.05)
    assert process_group.stop_child(child, timeout_s=0.5) == -signal.SIGKILL
    assert 'stuck_here' in process_group.log_text(child.name)
