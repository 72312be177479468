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

"""axis_sim_node: the simulated hydraulic axis in real time (stand-in for the rig).

A steady-clock timer at the servo rate advances the rig model (swingfree_ros.rig)
to the wall time elapsed since the start, in fixed steps of one servo period on a grid
that follows the timer's own phase (timing.StepClock: one step, one message per tick of
a jittering timer), with
the latest spool command held (zero-order hold; the commands that arrived since the
last tick are taken at the tick, a polled subscription, so a servo period costs the
node one wake-up).  After each tick it publishes

- ``joint_states``: the potentiometer readings, joints ``link`` (m) and ``swing`` (rad);
- ``~/true_state``: ground truth; joints ``link`` (position m, velocity m/s, effort =
  actuator force P1 A1 - P2 A2 in N), ``swing`` (rad, rad/s), ``spool`` (fraction of
  full stroke, 1/s);
- ``~/pressure_a``, ``~/pressure_b`` (sensor_msgs/FluidPressure, Pa) at
  ``pressure_rate_hz``.

One clock: every message is stamped with the time of the model state it carries
(the start's wall time plus the model time).  If the loop falls behind by more than
``max_catch_up_s`` the model pauses for the excess instead of integrating a burst
that would make it fall further behind; the stamps then jump by the paused time, so
a recording shows a gap there (never a stretched signal), and the pause is counted
and reported.  With ``publish_clock`` the same time goes out on ``/clock``.

Fail-safe valve (a proportional-valve amplifier's behaviour): when no valid spool
command arrived for ``failsafe_timeout_s`` the spool goes to its fail-safe position and
stays there until a fresh command arrives: by default the valve's hydraulic null, the
spool position at which the asymmetric cylinder holds the link at rest
(``failsafe_position: centred``: the spool mechanically centred, where the leakage
flows let the link creep).
``~/reset`` (std_srvs/Trigger) puts the load at rest, the link where it is (or at
``reset_position_m`` when that is not negative), without restarting the node.
"""
import dataclasses
import math
import sys

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.time import Time
from rcl_interfaces.msg import SetParametersResult
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from swingfree_ros.foundation import graph
from swingfree_ros.ros.nodes import parameters, runtime
from swingfree_ros.ros.nodes.clocks import loop_stats, monotonic
from swingfree_ros.ros.nodes.descriptors import check_parameters, declare_parameters
from swingfree_ros.ros.nodes.diagnostics import Diagnostics, ERROR, OK, Rejections, WARN
from swingfree_ros.ros.nodes.inbox import Inbox
from swingfree_ros.ros.nodes.qos import SERVICE_QOS, STREAM_QOS
from swingfree_ros.ros.nodes.wire import Template
from swingfree_ros.rig import make_axis, Potentiometers, RigParams
from swingfree_ros.foundation.timing import StepClock

TRUE_STATE_JOINTS = ['link', 'swing', 'spool']
HARDWARE_ID = 'swingfree simulated hydraulic axis'


def _templates():
    measured = Template(lambda m: JointState(name=graph.JOINT_NAMES, position=m), 2)
    truth = Template(lambda m: JointState(name=TRUE_STATE_JOINTS, position=m[0:3],
                                          velocity=m[3:6], effort=[m[6], 0.0, 0.0]), 7)
    pressure = Template(lambda m: FluidPressure(fluid_pressure=m[0], variance=0.0), 1)
    return measured, truth, pressure


class AxisSimNode(Node):
    """Publishes the simulated potentiometers and ground truth; consumes spool commands."""

    def __init__(self):
        super().__init__(graph.AXIS_SIM_NODE)
        self.add_on_set_parameters_callback(self._validate)
        declare_parameters(self, parameters.AXIS_SIM_NODE)
        p = self._values()
        self.rate_hz = p['servo_rate_hz']
        self.dt = 1.0 / self.rate_hz
        self.clock = StepClock(self.dt, max(1, int(round(p['max_catch_up_s'] / self.dt))))
        rig = RigParams.from_yaml(p['rig_file']) if p['rig_file'] else RigParams.default()
        overrides = {'period_s': p['pendulum_period_s'] or None,
                     'mass_kg': p['pendulum_mass_kg'] or None,
                     'cg_distance_m': p['pendulum_cg_distance_m'] or None}
        inertia = p['pendulum_inertia_cg_kg_m2']
        if inertia >= 0.0:
            if overrides['period_s'] is not None:
                raise ValueError('give pendulum_period_s or pendulum_inertia_cg_kg_m2, not both '
                                 '(the period sets IG)')
            rig = dataclasses.replace(rig, pendulum=dataclasses.replace(
                rig.pendulum, inertia_cg_kg_m2=inertia))
        if any(v is not None for v in overrides.values()):
            rig = rig.with_pendulum(**overrides)
        self.rig = rig
        self.stroke = rig.cylinder.stroke_m
        start = p['initial_position_m']
        if start >= 0.0 and not start <= self.stroke:
            raise ValueError(f'initial_position_m {start:g} m is outside the stroke '
                             f'[0, {self.stroke:g}] m')
        self.axis = make_axis(rig, p['model'])
        self.axis.reset(x=start if start >= 0.0 else None)
        self.model = p['model']
        self.pots = Potentiometers(rig, seed=p['seed'])
        self.publish_clock = p['publish_clock']
        self.failsafe_timeout = p['failsafe_timeout_s']
        self.failsafe_command = self.axis.equilibrium_command \
            if p['failsafe_position'] == 'hydraulic_null' else 0.0
        self.pressure_every = max(1, int(round(self.rate_hz / p['pressure_rate_hz'])))
        self.command = self.failsafe_command
        self.commands_received = 0
        self.last_command_time = None
        self.failsafe_active = True     # until the first command arrives
        self.failsafe_engagements = 0
        self.ticks = 0
        self.dropped_s = 0.0
        self.drops = 0
        self.resets = 0
        self.stats = loop_stats(self.rate_hz)
        self.rejections = Rejections(self.get_logger())
        self._measured, self._truth, self._pressure = _templates()

        self.measured_pub = self.create_publisher(JointState, graph.TOPIC_JOINT_STATES,
                                                  STREAM_QOS)
        self.true_pub = self.create_publisher(JointState, graph.TOPIC_TRUE_STATE,
                                              STREAM_QOS)
        self.pressure_pubs = [self.create_publisher(FluidPressure, name, STREAM_QOS)
                              for name in (graph.TOPIC_PRESSURE_A, graph.TOPIC_PRESSURE_B)]
        self.clock_pub = self.create_publisher(ClockMsg, '/clock', 10) \
            if self.publish_clock else None
        self.inbox = Inbox(self)
        self.commands_in = self.inbox.subscribe(Float64MultiArray, graph.TOPIC_VALVE_COMMAND,
                                                STREAM_QOS)
        self.create_service(Trigger, graph.SERVICE_RESET, self._on_reset,
                            qos_profile=SERVICE_QOS)
        self.diagnostics = Diagnostics(self, self.stats, self._status, HARDWARE_ID,
                                       self.rejections)
        self._epoch_ns = None
        self.timer = self.create_timer(self.dt, self._tick,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'axis model {self.model} at {self.rate_hz:g} Hz, omega_n '
            f'{rig.pendulum.omega_n:.3f} rad/s, start x {self.axis.state.x:.3f} m; spool '
            f'{self.failsafe_command:.4g} (fail-safe) until commands arrive and after '
            f'{1e3 * self.failsafe_timeout:g} ms without one')

    def _values(self):
        names = ('rig_file', 'model', 'servo_rate_hz', 'initial_position_m', 'max_catch_up_s',
                 'failsafe_timeout_s', 'failsafe_position', 'pressure_rate_hz',
                 'pendulum_period_s', 'pendulum_mass_kg', 'pendulum_cg_distance_m',
                 'pendulum_inertia_cg_kg_m2', 'seed', 'publish_clock')
        return {name: self.get_parameter(name).value for name in names}

    def _validate(self, changed):
        result = check_parameters(parameters.AXIS_SIM_NODE, changed)
        for param in changed:
            if result.successful and param.name == 'reset_position_m' \
                    and hasattr(self, 'stroke') and param.value > self.stroke:
                return SetParametersResult(
                    successful=False, reason=f'reset_position_m {param.value:g} m is beyond '
                                             f'the stroke [0, {self.stroke:g}] m')
        return result

    def destroy_node(self):
        self.inbox.destroy()
        return super().destroy_node()

    # -- inputs ---------------------------------------------------------------------------
    def _take_command(self, message, now):
        if len(message.data) != 1:
            return self.rejections.reject('valve_command', f'{len(message.data)} values, '
                                                           'expected [u]')
        value = message.data[0]
        if not math.isfinite(value) or abs(value) > 1.0:
            return self.rejections.reject('valve_command', 'not a spool command in [-1, 1]')
        self.command = value
        self.commands_received += 1
        self.last_command_time = now
        if self.failsafe_active:
            self.failsafe_active = False
            if self.failsafe_engagements:
                self.get_logger().info('fresh spool commands: fail-safe released',
                                       throttle_duration_sec=1.0)

    def _on_reset(self, request, response):
        state = self.axis.state
        target = self.get_parameter('reset_position_m').value
        x = state.x if target < 0.0 else target
        if not 0.0 <= x <= self.stroke:
            response.success = False
            response.message = f'the link ({x:.4f} m) is outside the stroke [0, {self.stroke}] m'
            return response
        self.axis.reset(x=x)
        self.axis.t = state.t           # the model's clock goes on (stamps stay monotonic)
        self.resets += 1
        response.success = True
        response.message = (f'load at rest, link at {x:.4f} m (was {state.x:.4f} m, swing '
                            f'{math.degrees(state.theta):.3f} deg)')
        self.get_logger().info(f'reset: {response.message}')
        return response

    # -- the model ------------------------------------------------------------------------
    def _tick(self):
        now = monotonic()
        self.stats.tick(now)
        for message, _ in self.commands_in.take_all():
            self._take_command(message, now)
        if self._epoch_ns is None:
            self._epoch_ns = self.get_clock().now().nanoseconds - int(self.axis.state.t * 1e9)
        if not self.failsafe_active and now - self.last_command_time > self.failsafe_timeout:
            self.failsafe_active = True
            self.failsafe_engagements += 1
            self.command = self.failsafe_command
            self.get_logger().warning(
                f'no spool command for {1e3 * self.failsafe_timeout:g} ms: spool to the '
                f'fail-safe position {self.failsafe_command:.4g}', throttle_duration_sec=1.0)
        due, skipped = self.clock.due(now)
        if skipped:
            self._epoch_ns += int(round(skipped * self.dt * 1e9))
            self.dropped_s += skipped * self.dt
            self.drops += 1
            self.get_logger().warning(
                f'fell {1e3 * (due + skipped) * self.dt:.0f} ms behind real time: the model '
                f'paused for {1e3 * skipped * self.dt:.0f} ms (the stamps show the gap)',
                throttle_duration_sec=1.0)
        step, command, dt = self.axis.step, self.command, self.dt
        for _ in range(due):
            step(command, dt)
        if due:                 # one message per model state: a burst tick waits
            self._publish(self.axis.state)
        self.stats.done(monotonic())

    def _publish(self, state):
        stamp_ns = self._epoch_ns + int(round(state.t * 1e9))
        if self.publish_clock:
            self.clock_pub.publish(ClockMsg(clock=Time(nanoseconds=stamp_ns).to_msg()))
        x_meas, theta_meas = self.pots.measure(state.x, state.theta)
        self.measured_pub.publish(self._measured.bytes_for(stamp_ns, (x_meas, theta_meas)))
        cylinder = self.rig.cylinder
        force = state.p1 * cylinder.piston_area_m2 - state.p2 * cylinder.annulus_area_m2
        self.true_pub.publish(self._truth.bytes_for(stamp_ns, (
            state.x, state.theta, state.spool, state.v, state.omega, state.spool_velocity,
            force)))
        self.ticks += 1
        if self.ticks % self.pressure_every == 0:
            for publisher, pressure in zip(self.pressure_pubs, (state.p1, state.p2)):
                publisher.publish(self._pressure.bytes_for(stamp_ns, (pressure,)))

    def _status(self):
        state = self.axis.state
        age = (monotonic() - self.last_command_time) \
            if self.last_command_time is not None else -1.0
        level, message = OK, 'running'
        if self.commands_received == 0:
            level, message = WARN, 'no spool command received yet'
        elif self.failsafe_active:
            level, message = ERROR, (f'fail-safe: no spool command for {age:.3f} s, '
                                     f'spool at {self.failsafe_command:.4g}')
        at_end_stop = not 0.0 < state.x < self.stroke
        if at_end_stop:
            level, message = WARN, f'link at an end stop (x = {state.x:.4f} m)'
        if self.drops and level == OK:
            level, message = WARN, (f'model paused {self.drops} times '
                                    f'({self.dropped_s:.3f} s) behind real time')
        values = {'model': self.model, 'model_time_s': state.t, 'link_m': state.x,
                  'stroke_m': self.stroke, 'at_end_stop': at_end_stop,
                  'swing_rad': state.theta, 'spool_command': self.command,
                  'commands_received': self.commands_received,
                  'command_age_s': age, 'failsafe_active': self.failsafe_active,
                  'failsafe_engagements': self.failsafe_engagements,
                  'dropped_time_s': self.dropped_s, 'drops': self.drops,
                  'resets': self.resets, 'omega_n_rad_s': self.rig.pendulum.omega_n}
        return level, message, values


def main(args=None):
    return runtime.run_node(AxisSimNode, args=args)


if __name__ == '__main__':
    sys.exit(main())
