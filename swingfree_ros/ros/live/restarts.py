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

"""Nodes of a running graph killed and started again, and told apart from their
predecessors.

The graph is a swingfree_ros.ros.launcher ``group``; a restarted node is the child
``<node>.restart<n>`` with the killed one's command line.  What a restarted node says
is read from the rig's /diagnostics through a ShaperClient's ``status``, counting only
what came after the restart.  The fault scenarios (swingfree_ros.ros.live.faults) use
these.
"""
import math
import os
import signal
import time

from swingfree_ros.ros import environment as ros_env
from swingfree_ros.ros.launcher import write_overrides
from swingfree_ros.ros.nodes.parameter_file import check_params_file

#: a restarted node is given this long to come up, and a first plan this long (a busy
#: machine starts Python slowly, and a planning worker's first job builds its caches).
START_TIMEOUT_S = 90.0
#: a restarted controller that hears no measurement this long is started once more
DEAF_RESTART_S = 20.0
DEAF_STARTS = 2
_RESTART = '.restart'


def restart(group, name, overrides=None):
    """Start the node of child ``name`` again with its command line (``overrides``
    {parameter: value} win), as a child named ``<node>.restart<n>``; returns it.

    The new node talks UDP only (ros_env.without_shared_memory): the killed one's
    shared-memory port may be left unusable."""
    node = name.split(_RESTART)[0]
    count = sum(1 for child in group.children if child.name.split(_RESTART)[0] == node)
    new_name = f'{node}{_RESTART}{count}'
    argv = list(group.child(name).argv)
    if overrides:
        path = check_params_file(write_overrides(group.log_dir / f'{new_name}.overrides.yaml',
                                                 node, overrides))
        argv += ['--params-file', str(path)]
    return group.start(new_name, argv, env=ros_env.without_shared_memory(group.env))


def kill(child):
    """SIGKILL a child of the group (a crash: no clean-up); waits until it is gone."""
    os.kill(child.pid, signal.SIGKILL)
    child.process.wait(timeout=10.0)


def fresh_status(client, node, since, condition, what, timeout=10.0):
    """The first /diagnostics status of ``node`` received after ``since`` (monotonic s)
    that meets ``condition`` (a restarted node's, not what its predecessor said)."""
    def met():
        status = client.status.node_status(node)
        return status.get('received', -math.inf) > since and condition(status)
    client.wait_for(met, timeout, what)
    return client.status.node_status(node)


def hearing_controller(group, client, controller):
    """Start the killed controller again until it hears measurements (at most
    DEAF_STARTS starts); returns (the child, the starts it took).

    A participant started seconds after a SIGKILL of its predecessor has been seen to
    come up deaf to the surviving writers for good (twice in full test runs, once with
    shared memory and once over UDP only; the simulated axis then stalled for 2 s at a
    time); the scenarios are about the fail-safe and a bumpless restart, so a deaf start
    is stopped, counted (``controller_starts``) and another one made."""
    for start in range(1, DEAF_STARTS + 1):
        child = restart(group, controller)
        since = time.monotonic()
        try:
            fresh_status(client, client.controller, since,
                         lambda s: s.get('watchdog_active') is False,
                         'the restarted controller hearing measurements', DEAF_RESTART_S)
            return child, start
        except TimeoutError:
            if start == DEAF_STARTS:
                raise
            kill(child)
