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

"""servo_container: the servo nodes composed into one process, on one executor.

By default every node of the graph is a process of its own, so a node that dies
leaves the others running into their fail-safes.  The price is paid in wake-ups: at
the servo rate each message crosses a process boundary (shared memory, a middleware
thread woken in the receiver, then its executor), and on a computer with few cores
the processes queue for the CPUs (docs/servo.md#the-servo-rate).  Composed here —
as ros2_control runs a hardware interface and its controllers in one loop — the
simulated axis, the controller and the shaper share one DDS participant, which
delivers their messages inside the process, and one executor thread runs their
timers and callbacks in turn.  Each node keeps its name, parameters, topics and
services; a parameter file's ``/**/<node>`` sections reach each of them, and
``--ros-args -r __ns:=/rig`` puts all three in the rig's namespace.

What composition gives up: a crash of the process takes the controller and the axis
together (on a real rig the valve amplifier's own fail-safe then acts, not the
simulated one).  The recorder stays a process of its own.
"""
import sys

from swingfree_ros.ros.nodes import runtime
from swingfree_ros.ros.nodes.axis_sim_node import AxisSimNode
from swingfree_ros.ros.nodes.controller_node import ControllerNode
from swingfree_ros.ros.nodes.shaper_node import ShaperNode

#: the nodes of graph.COMPOSED_NODES, in their creation order
NODE_CLASSES = (AxisSimNode, ControllerNode, ShaperNode)


def main(args=None):
    return runtime.run_nodes(NODE_CLASSES, args=args)


if __name__ == '__main__':
    sys.exit(main())
