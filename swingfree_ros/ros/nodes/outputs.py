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

"""What leaves the shaper node for the controller, by its ``output`` parameter (docs/ros.md).

The node ticks its core and hands every tick's setpoint to its output's ``publish``:

- ``setpoint``: the setpoint stream of controller_node (JointTrajectory, one point, stamped)
  every servo tick;
- ``forward_command``: ``Float64MultiArray`` ``[position]`` on ``commands`` every servo
  tick, for a forward position controller (ros2_controllers' forward_command_controller);
- ``joint_trajectory``: no stream (``streams`` false: the node ticks on its measurements
  instead of a servo timer); after each tick what servo.trajectory_output decides, one
  dense JointTrajectory on ``shaped_trajectory``, for a joint_trajectory_controller.
"""
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

from swingfree_ros.foundation import graph
from swingfree_ros.ros.nodes.qos import STREAM_QOS
from swingfree_ros.ros.nodes.wire import command_template, dense_message, setpoint_template
from swingfree_ros.servo.trajectory_output import TrajectoryOutput


class SetpointStream:
    """The setpoint (position, velocity, acceleration) of every tick, stamped."""

    streams = True

    def __init__(self, node, joint, core, rate_hz):
        self._publisher = node.create_publisher(JointTrajectory, graph.TOPIC_SETPOINT,
                                                STREAM_QOS)
        self._template = setpoint_template(joint)
        self.description = f'setpoint stream at {rate_hz:g} Hz on {self._publisher.topic_name}'

    def publish(self, now_ns, setpoint):
        if setpoint is not None:
            self._publisher.publish(self._template.bytes_for(now_ns, setpoint))


class ForwardCommandStream:
    """The setpoint's position of every tick, as a forward position command."""

    streams = True

    def __init__(self, node, joint, core, rate_hz):
        self._publisher = node.create_publisher(Float64MultiArray, graph.TOPIC_COMMANDS,
                                                STREAM_QOS)
        self._template = command_template()
        self.description = (f'forward position commands at {rate_hz:g} Hz on '
                            f'{self._publisher.topic_name}')

    def publish(self, now_ns, setpoint):
        if setpoint is not None:
            self._publisher.publish(self._template.bytes_for(now_ns, setpoint[:1]))


class TrajectorySender:
    """Each trajectory once, operator horizons and holds (servo.trajectory_output)."""

    streams = False

    def __init__(self, node, joint, core, rate_hz):
        self._publisher = node.create_publisher(JointTrajectory, graph.TOPIC_SHAPED_TRAJECTORY,
                                                STREAM_QOS)
        self._joint = joint
        self._output = TrajectoryOutput(core)
        self.description = (f'one trajectory per move on {self._publisher.topic_name} (plans '
                            f'sampled at {rate_hz:g} Hz), ticked on each joint_states')

    def publish(self, now_ns, setpoint):
        message = self._output.check(now_ns * 1e-9)
        if message is not None:
            self._publisher.publish(dense_message(self._joint, message))


#: the shaper's ``output`` parameter -> what publishes it (graph.OUTPUT_TOPICS: its topic).
OUTPUTS = {'setpoint': SetpointStream, 'forward_command': ForwardCommandStream,
           'joint_trajectory': TrajectorySender}
