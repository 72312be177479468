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

"""Stand-ins for two ros2_controllers controllers on a rig, written for the tests from what
those controllers document, with no code of the package.

- ``forward`` (as forward_command_controller with a position interface): takes
  ``/<name>/commands`` (std_msgs/Float64MultiArray, one value per joint; a value that is not
  finite drops the message) and sets the axis's position command to it.
- ``trajectory`` (as joint_trajectory_controller): takes ``/<name>/joint_trajectory``
  (trajectory_msgs/JointTrajectory).  A new trajectory replaces the active one from its
  ``header.stamp`` on (from its arrival when the stamp is zero); between two points it
  interpolates quintically where both give positions, velocities and accelerations,
  cubically with positions and velocities, linearly with positions alone; before its first
  point it moves from the command it replaces, after its last it holds it.  It refuses (and
  logs) a trajectory for other joints, without points, with times that do not increase, one
  stamped in the past whose end is past too, and one whose last velocity is not zero.

Each sets the position command of a position-controlled axis (a critically damped position
loop of ``AXIS_HZ``) that carries a compound pendulum of period ``PERIOD_S``, integrated
with fixed RK4 steps up to every event; each publishes ``joint_states`` (reliable) with the
link's and the swing's positions and velocities at the given rate, stamped with the ROS
clock.  Run as ``python ros2_control_standins.py forward|trajectory NAME LINK SWING START_M
RATE_HZ [RT_PRIORITY]`` (SCHED_FIFO at that priority, as a controller manager's loop runs).
"""
import bisect
import math
import os
import sys

G = 9.80665
PERIOD_S = 1.4
OMEGA = 2.0 * math.pi / PERIOD_S
#: the axis's position loop: its natural frequency (Hz), critically damped.
AXIS_HZ = 10.0
STEP_S = 0.001


class PendulumAxis:
    """Link position x (m) following a position command through a critically damped loop;
    a compound pendulum on it, swing angle theta (rad):
    theta'' = -OMEGA^2 (sin theta + cos theta x'' / g)."""

    def __init__(self, position):
        self.t = None
        self.state = [position, 0.0, 0.0, 0.0]     # x, x', theta, theta'

    @staticmethod
    def _derivative(state, command):
        x, v, theta, rate = state
        wa = 2.0 * math.pi * AXIS_HZ
        accel = wa * wa * (command - x) - 2.0 * wa * v
        return (v, accel, rate,
                -OMEGA * OMEGA * (math.sin(theta) + math.cos(theta) * accel / G))

    def advance(self, until, command):
        """Integrate to ``until`` (s) with the position command ``command(t)``."""
        if self.t is None:
            self.t = until
        while self.t < until - 1e-12:
            h = min(STEP_S, until - self.t)
            s, t = self.state, self.t
            k1 = self._derivative(s, command(t))
            k2 = self._derivative([a + 0.5 * h * b for a, b in zip(s, k1)], command(t + 0.5 * h))
            k3 = self._derivative([a + 0.5 * h * b for a, b in zip(s, k2)], command(t + 0.5 * h))
            k4 = self._derivative([a + h * b for a, b in zip(s, k3)], command(t + h))
            self.state = [a + h / 6.0 * (b + 2.0 * c + 2.0 * d + e)
                          for a, b, c, d, e in zip(s, k1, k2, k3, k4)]
            self.t = t + h


def interpolate(t0, p0, t1, p1, t):
    """The position at ``t`` between points ``p0`` at ``t0`` and ``p1`` at ``t1``, each
    (position, velocity or None, acceleration or None)."""
    span, tau = t1 - t0, t - t0
    (x0, v0, a0), (x1, v1, a1) = p0, p1
    if v0 is None or v1 is None:
        return x0 + (x1 - x0) * tau / span
    if a0 is None or a1 is None:
        c2 = (3.0 * (x1 - x0) - (2.0 * v0 + v1) * span) / span ** 2
        c3 = (2.0 * (x0 - x1) + (v0 + v1) * span) / span ** 3
        return x0 + v0 * tau + c2 * tau ** 2 + c3 * tau ** 3
    c3 = (20.0 * (x1 - x0) - (8.0 * v1 + 12.0 * v0) * span - (3.0 * a0 - a1) * span ** 2) \
        / (2.0 * span ** 3)
    c4 = (30.0 * (x0 - x1) + (14.0 * v1 + 16.0 * v0) * span + (3.0 * a0 - 2.0 * a1)
          * span ** 2) / (2.0 * span ** 4)
    c5 = (12.0 * (x1 - x0) - 6.0 * (v1 + v0) * span + (a1 - a0) * span ** 2) \
        / (2.0 * span ** 5)
    return x0 + v0 * tau + 0.5 * a0 * tau ** 2 + c3 * tau ** 3 + c4 * tau ** 4 + c5 * tau ** 5


class Trajectories:
    """The trajectories received, each replacing the one before from its start."""

    def __init__(self, position):
        self.held = position
        self.active = []            # (start s, times, points, point before the first)

    def replace(self, start, times, points, now):
        """Take a trajectory from ``start`` on, received at ``now`` (s)."""
        before = (self.command(start), None, None)
        self.active = [entry for entry in self.active if entry[0] < start]
        self.active.append((start, times, points, before))
        while len(self.active) > 1 and self.active[1][0] <= now:
            self.active.pop(0)      # replaced before now: never sampled again

    def command(self, t):
        """The position command at ``t`` (s)."""
        index = bisect.bisect_right([entry[0] for entry in self.active], t) - 1
        if index < 0:
            return self.held
        start, times, points, before = self.active[index]
        tau = t - start
        if tau < times[0]:
            return interpolate(0.0, before, times[0], points[0], tau)
        if tau >= times[-1]:
            return points[-1][0]
        i = bisect.bisect_right(times, tau) - 1
        return interpolate(times[i], points[i], times[i + 1], points[i + 1], tau)


def refusal(message, joint, now):
    """Why a JointTrajectory is refused (None: it is taken)."""
    if list(message.joint_names) != [joint]:
        return f'joints {list(message.joint_names)}, not [{joint!r}]'
    if not message.points:
        return 'no points'
    times = [p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in message.points]
    if any(b <= a for a, b in zip(times, times[1:])):
        return 'times do not increase'
    stamp = message.header.stamp.sec + 1e-9 * message.header.stamp.nanosec
    if stamp and stamp + times[-1] < now:
        return 'ends in the past'
    last = message.points[-1]
    if last.velocities and abs(last.velocities[0]) > 1.2e-7:
        return f'last velocity {last.velocities[0]} is not zero'
    return None


def main(mode, name, link, swing, start, rate_hz, rt_priority=0):
    if rt_priority:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(rt_priority))
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory

    rclpy.init()
    node = rclpy.create_node(name)
    clock = node.get_clock()
    axis = PendulumAxis(start)
    trajectories = Trajectories(start)
    forward = [start]
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)

    def now():
        return clock.now().nanoseconds * 1e-9

    def command(t):
        return forward[0] if mode == 'forward' else trajectories.command(t)

    def on_commands(message):
        axis.advance(now(), command)
        if len(message.data) == 1 and math.isfinite(message.data[0]):
            forward[0] = message.data[0]

    def on_trajectory(message):
        arrival = now()
        axis.advance(arrival, command)
        problem = refusal(message, link, arrival)
        if problem:
            print(f'rejected a trajectory: {problem}', flush=True)
            return
        stamp = message.header.stamp.sec + 1e-9 * message.header.stamp.nanosec
        times = [p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec
                 for p in message.points]
        points = [(p.positions[0], p.velocities[0] if p.velocities else None,
                   p.accelerations[0] if p.accelerations else None) for p in message.points]
        trajectories.replace(stamp or arrival, times, points, arrival)

    publisher = node.create_publisher(JointState, 'joint_states', qos)

    def publish():
        t = now()
        axis.advance(t, command)
        x, v, theta, rate = axis.state
        message = JointState(name=[link, swing], position=[x, theta], velocity=[v, rate])
        message.header.stamp = clock.now().to_msg()
        publisher.publish(message)

    if mode == 'forward':
        node.create_subscription(Float64MultiArray, f'/{name}/commands', on_commands, qos)
    else:
        node.create_subscription(JointTrajectory, f'/{name}/joint_trajectory', on_trajectory,
                                 qos)
    node.create_timer(1.0 / rate_hz, publish)
    print(f'{mode} stand-in {name} up', flush=True)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main(*sys.argv[1:5], float(sys.argv[5]), float(sys.argv[6]), *map(int, sys.argv[7:8]))
