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
``--ros-args -r __ns:=/rig`` puts every one in the rig's namespace.

What composition gives up: a crash of the process takes the controller and the axis
together (on a real rig the valve amplifier's own fail-safe then acts, not the
simulated one).  The recorder stays a process of its own.

``servo_container --nodes controller_node,shaper_node`` runs only those (on a real rig
the driver publishes joint_states, and a simulated axis beside it would be a second
publisher); without ``--nodes`` it runs all three.
"""
import argparse
import sys

from swingfree_ros.foundation import graph
from swingfree_ros.ros.nodes import runtime
from swingfree_ros.ros.nodes.axis_sim_node import AxisSimNode
from swingfree_ros.ros.nodes.controller_node import ControllerNode
from swingfree_ros.ros.nodes.shaper_node import ShaperNode

#: the nodes of graph.COMPOSED_NODES, in their creation order
NODE_CLASSES = (AxisSimNode, ControllerNode, ShaperNode)
_CLASS_OF = dict(zip(graph.COMPOSED_NODES, NODE_CLASSES))


def node_classes(argv):
    """The node classes ``argv`` (the arguments before any ``--ros-args``) asks for.

    ``--nodes`` lists names of graph.COMPOSED_NODES; they are created in the container's
    order whatever the order given.  A usage error exits with 2 and one line."""
    parser = argparse.ArgumentParser(prog=graph.SERVO_CONTAINER.name)
    parser.add_argument('--nodes', default=','.join(graph.COMPOSED_NODES),
                        help='comma-separated servo nodes to run (default: all of '
                             f'{", ".join(graph.COMPOSED_NODES)})')
    chosen = [name.strip() for name in parser.parse_args(argv).nodes.split(',')
              if name.strip()]
    unknown = [name for name in chosen if name not in _CLASS_OF]
    if unknown or not chosen:
        parser.error(f'--nodes: unknown node(s) {", ".join(unknown) or "(none given)"}; '
                     f'choose from {", ".join(graph.COMPOSED_NODES)}')
    return [_CLASS_OF[name] for name in graph.COMPOSED_NODES if name in chosen]


def main(args=None):
    argv = list(sys.argv if args is None else args)[1:]
    own = argv[:argv.index('--ros-args')] if '--ros-args' in argv else argv
    return runtime.run_nodes(node_classes(own), args=args)


if __name__ == '__main__':
    sys.exit(main())
