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

"""What one rig's nodes say about themselves: the shaper's ~/state and /diagnostics.

The shaper's ~/state comes at 10 Hz (its state, the move, refusals, faults); every
node's /diagnostics at 1 Hz (the controller's mode and watchdog, the simulated axis's
dropped model time, identification results).  A live client keeps the latest of each,
so a test or a scenario can wait for a node to report a condition.  The ROS message
types are imported when a RigStatus is made: :func:`controller_tracking` alone loads no
ROS, so the fault scenarios stay importable by the command line without it.
"""
import threading
import time

from swingfree_ros.foundation import graph


def controller_tracking(status: dict) -> bool:
    """A controller's /diagnostics values say it tracks the setpoint with its output fully
    ramped in and its watchdog quiet: a move started now is tracked."""
    return status.get('watchdog_active') is False and status.get('output_ramp', 0) >= 1 \
        and status.get('mode') == 'tracking'


class RigStatus:
    """The latest reports of the rig in ``namespace``, subscribed on ``node``.

    ``state``: the shaper's ~/state values (with 'level', 'message', 'received');
    ``diagnostics``: the rig's node name -> {'level', 'message', 'received', ...};
    'received' is time.monotonic() s.
    """

    def __init__(self, node, namespace, shaper, controller, axis):
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
        from swingfree_ros.ros.nodes.diagnostics import parse_diagnostic_values
        from swingfree_ros.ros.nodes.qos import DIAGNOSTICS_QOS, STREAM_QOS
        self.namespace = namespace
        self.shaper, self.controller, self.axis = shaper, controller, axis
        self.state = {}
        self.diagnostics = {}
        self._lock = threading.Lock()
        self._values = parse_diagnostic_values
        node.create_subscription(DiagnosticStatus, graph.recorded_topics(namespace)['state'][0],
                                 self._on_state, STREAM_QOS)
        node.create_subscription(DiagnosticArray, graph.TOPIC_DIAGNOSTICS,
                                 self._on_diagnostics, DIAGNOSTICS_QOS)

    def _on_state(self, msg):
        values = self._values(msg)
        with self._lock:
            self.state = {'level': ord(msg.level), 'message': msg.message,
                          'received': time.monotonic(), **values}

    def _on_diagnostics(self, msg):
        for status in msg.status:
            if status.name not in (self.shaper, self.controller, self.axis) and \
                    not status.name.startswith(self.namespace.rstrip('/') + '/'):
                continue
            values = self._values(status)
            with self._lock:
                self.diagnostics[status.name] = {'level': ord(status.level),
                                                 'message': status.message,
                                                 'received': time.monotonic(), **values}

    def shaper_state(self) -> dict:
        """The latest values of the shaper's ~/state (empty before the first)."""
        with self._lock:
            return dict(self.state)

    def node_status(self, node: str) -> dict:
        """The latest /diagnostics values of one of the rig's nodes by full name (e.g.
        ``client.axis``), with 'level', 'message' and 'received'."""
        with self._lock:
            return dict(self.diagnostics.get(node, {}))

    def shaper_status(self) -> dict:
        """The latest /diagnostics values of the shaper (empty before the first)."""
        return self.node_status(self.shaper)

    def controller_tracking(self) -> bool:
        """The controller's latest /diagnostics say it tracks (:func:`controller_tracking`)."""
        return controller_tracking(self.node_status(self.controller))

    def health(self) -> dict:
        """Counters that tell an overloaded machine (from /diagnostics, 1 Hz): model time
        the simulated axis paused and trips of the controller's watchdog, so far."""
        sim, controller = self.node_status(self.axis), self.node_status(self.controller)
        return {'sim_dropped_s': float(sim.get('dropped_time_s', 0.0)),
                'watchdog_trips': int(controller.get('watchdog_trips', 0))}
