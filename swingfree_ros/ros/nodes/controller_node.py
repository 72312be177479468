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

"""controller_node: closes the link position loop (paper Fig. 12) on every measurement.

Each ``joint_states`` measurement (the potentiometers) is answered at once with a
spool command on ``valve_command`` (Float64MultiArray ``[u]``, u in -1..1, the
ros2_control forward-command convention), computed by
swingfree_ros.servo.control.PositionController from the latest ``setpoint`` (joint
``link``: position and velocity).  Computing on the measurement instead of on a
timer of its own takes one callback instead of two per period and answers with
the least delay; the setpoints that arrived meanwhile are taken at the step (a
polled subscription, nodes.inbox), so a servo period costs the node one wake-up.
The step dt comes from the measurements' stamps (the sensor's clock), so the loop is
as deterministic as the sensor.  ``compute_on: timer`` computes on a timer at the
servo rate instead.

Safety behaviour:
- the reference is the setpoint only while the controller *tracks*: it starts
  (and comes back from a watchdog trip) *holding* the measured position, its output
  ramped in, and tracks a setpoint only once one arrives within ``capture_band_m``
  of the measured link (a restarted controller never chases a distant setpoint);
- a setpoint that jumps farther than the rig could move since the last one, lies
  outside the stroke or is not finite is rejected (counted); a jump also returns
  the controller to holding the measured position;
- a measurement that jumps farther than the rig could move is rejected (counted) as
  a glitch (control.JumpFilter); only when several readings in a row agree on the new
  place (a sensor or simulation restarted elsewhere) is it taken, and the controller
  holds it;
- watchdog: no measurement for ``watchdog_timeout_s`` → the command goes to 0 (spool
  centred, the cylinder holds), repeated at the servo rate while it lasts (a valve
  amplifier's own command timeout, e.g. the simulated axis's fail-safe, sees no gap and
  does not toggle), reported in the log and the diagnostics; a setpoint stream that
  stops → hold its last position with zero velocity feed-forward;
- ``~/enable`` (std_srvs/SetBool) ramps the output in or out over ``enable_ramp_s``.
"""
import dataclasses
import math
import sys

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool
from trajectory_msgs.msg import JointTrajectory

from swingfree_ros.foundation import graph
from swingfree_ros.servo.control import ControllerGains, GAINS, JumpFilter, motion_time, \
    PositionController
from swingfree_ros.ros.nodes import parameters, runtime
from swingfree_ros.ros.nodes.clocks import loop_stats, monotonic, stamp_seconds
from swingfree_ros.ros.nodes.descriptors import check_parameters, declare_parameters
from swingfree_ros.ros.nodes.diagnostics import Diagnostics, ERROR, OK, Rejections, WARN
from swingfree_ros.ros.nodes.inbox import Inbox
from swingfree_ros.ros.nodes.qos import SERVICE_QOS, STREAM_QOS
from swingfree_ros.ros.nodes.wire import Template
from swingfree_ros.rig import RigParams
from swingfree_ros.rig.limits import hard_limits

HARDWARE_ID = 'swingfree valve controller'
#: a setpoint may move this much faster than the rig can (m/s per m/s), plus one
#: sensor count of slack, before it counts as a jump.
JUMP_SPEED_FACTOR = 2.0
JUMP_SLACK_M = 1e-3
HOLDING, TRACKING = 'holding', 'tracking'


def _command_template():
    return Template(lambda markers: Float64MultiArray(data=[markers[0]]), 1, stamped=False)


class ControllerNode(Node):
    """Measurement in, spool command out; setpoints tracked once captured."""

    def __init__(self):
        super().__init__(graph.CONTROLLER_NODE)
        self._gain_defaults = ControllerGains.for_rig(RigParams.default())
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)
        declare_parameters(self, parameters.CONTROLLER_NODE, defaults={
            name: getattr(self._gain_defaults, name) for name in GAINS.names})
        p = self.get_parameter
        self.rate_hz = p('servo_rate_hz').value
        self.period = 1.0 / self.rate_hz
        self.watchdog_timeout = p('watchdog_timeout_s').value
        self.capture_band = p('capture_band_m').value
        rig_file = p('rig_file').value
        self.hard = hard_limits(RigParams.from_yaml(rig_file) if rig_file
                                else RigParams.default())
        self.controller = PositionController(self._gains_from_parameters(), enabled=False)
        self.user_enabled = p('enabled').value
        self.mode = HOLDING
        self.x_hold = None
        self.x_ref = None               # the latest accepted setpoint (position, velocity)
        self.v_ref = 0.0
        self.setpoint_time = self.setpoint_stamp = None
        self.x_meas = None
        self.measurement_time = None
        self.measurement_stamp = None
        self.measurements = JumpFilter(self.hard.max_velocity, JUMP_SPEED_FACTOR, JUMP_SLACK_M)
        self.watchdog_active = True     # until the first measurement arrives
        self.watchdog_trips = 0
        self.captures = 0
        self.u = 0.0
        self.stats = loop_stats(self.rate_hz)
        self.rejections = Rejections(self.get_logger())
        self._command = _command_template()

        self.command_pub = self.create_publisher(Float64MultiArray, graph.TOPIC_VALVE_COMMAND,
                                                 STREAM_QOS)
        # Setpoints are taken when a step runs (one wake-up per servo period, not two).
        self.inbox = Inbox(self)
        self.setpoints_in = self.inbox.subscribe(JointTrajectory, graph.TOPIC_SETPOINT,
                                                 STREAM_QOS)
        self.create_subscription(JointState, graph.TOPIC_JOINT_STATES, self._on_measurement,
                                 STREAM_QOS)
        self.create_service(SetBool, graph.SERVICE_ENABLE, self._on_enable,
                            qos_profile=SERVICE_QOS)
        self.diagnostics = Diagnostics(self, self.stats, self._status, HARDWARE_ID,
                                       self.rejections)
        self.compute_on_timer = p('compute_on').value == 'timer'
        if self.compute_on_timer:
            self.create_timer(self.period, self._on_timer)
        self.create_timer(self.watchdog_timeout / 4.0, self._watchdog)
        # The centred command goes out at the servo rate, but only while the watchdog lasts.
        self.centring = self.create_timer(self.period, self._centre, autostart=False)
        self.get_logger().info(
            f'position controller on every {"tick" if self.compute_on_timer else "measurement"}'
            f' ({self.rate_hz:g} Hz), kp {self.controller.gains.kp_per_m:g} 1/m, watchdog '
            f'{self.watchdog_timeout:g} s, {"enabled" if self.user_enabled else "disabled"};'
            ' holding the measured position until a setpoint within '
            f'{1e3 * self.capture_band:g} mm arrives')

    def _gains_from_parameters(self, changed=()):
        values = {name: self.get_parameter(name).value for name in GAINS.names}
        values.update({p.name: p.value for p in changed if p.name in GAINS})
        return ControllerGains(**values)

    def _validate(self, changed):
        result = check_parameters(parameters.CONTROLLER_NODE, changed)
        gains = [p for p in changed if p.name in GAINS]
        if result.successful and gains and hasattr(self, 'controller'):
            try:
                self._gains_from_parameters(gains)
            except ValueError as error:
                return SetParametersResult(successful=False, reason=str(error))
        return result

    def _apply(self, changed):
        """After a successful set: the controller uses the new gains from the next step."""
        gains = [p for p in changed if p.name in GAINS]
        if gains and hasattr(self, 'controller'):
            self.controller.gains = self._gains_from_parameters()
            self.get_logger().info('gains changed: ' + ', '.join(
                f'{p.name}={p.value:g}' for p in gains))

    def destroy_node(self):
        self.inbox.destroy()
        return super().destroy_node()

    # -- inputs ---------------------------------------------------------------------------
    def _take_setpoints(self, now):
        """Every setpoint that arrived since the last step, in order."""
        for message, _ in self.setpoints_in.take_all():
            self._setpoint(message, now)

    def _setpoint(self, message, now):
        names = message.joint_names
        if graph.SETPOINT_JOINT not in names:
            return self.rejections.reject('setpoint', f'no joint {graph.SETPOINT_JOINT!r} in '
                                                      f'{list(names)}')
        if not message.points:
            return self.rejections.reject('setpoint', 'no point')
        index = names.index(graph.SETPOINT_JOINT)
        point = message.points[0]
        if len(point.positions) != len(names) or len(point.velocities) not in (0, len(names)):
            return self.rejections.reject('setpoint', 'values do not match the joints')
        position = point.positions[index]
        velocity = point.velocities[index] if len(point.velocities) else 0.0
        if not (math.isfinite(position) and math.isfinite(velocity)):
            return self.rejections.reject('setpoint', 'not finite')
        hard = self.hard
        if not hard.min_position <= position <= hard.max_position:
            return self.rejections.reject('setpoint', 'outside the stroke')
        if abs(velocity) > JUMP_SPEED_FACTOR * hard.max_velocity:
            return self.rejections.reject('setpoint', 'faster than the rig can move')
        stamp = stamp_seconds(message.header.stamp)
        if self.mode == TRACKING and self.x_ref is not None:
            elapsed = motion_time(now - self.setpoint_time, stamp - self.setpoint_stamp)
            allowed = JUMP_SPEED_FACTOR * hard.max_velocity * elapsed + JUMP_SLACK_M
            if abs(position - self.x_ref) > allowed:
                self._hold_measured(f'the setpoint jumped by {position - self.x_ref:+.4f} m')
                return self.rejections.reject('setpoint', 'jumped farther than the rig moves')
        self.x_ref, self.v_ref = position, velocity
        self.setpoint_time, self.setpoint_stamp = now, stamp
        if self.mode == HOLDING and self.x_meas is not None and not self.watchdog_active \
                and abs(position - self.x_meas) <= self.capture_band:
            self.mode = TRACKING
            self.captures += 1
            self.get_logger().info(f'tracking the setpoint from {position:.4f} m (measured '
                                   f'{self.x_meas:.4f} m)')

    def _on_measurement(self, message):
        names = message.name
        if 'link' not in names:
            return self.rejections.reject('joint_states', f'no joint link in {list(names)}')
        if len(message.position) != len(names):
            return self.rejections.reject('joint_states', 'positions do not match the joints')
        position = message.position[names.index('link')]
        hard = self.hard
        margin = 0.1 * (hard.max_position - hard.min_position)
        if not math.isfinite(position) or not \
                hard.min_position - margin <= position <= hard.max_position + margin:
            return self.rejections.reject('joint_states', 'link position not finite or '
                                                          'outside the sensor range')
        stamp = stamp_seconds(message.header.stamp)
        now = monotonic()
        taken, jumped = self.measurements.accept(position, now, stamp)
        if not taken:
            return self.rejections.reject('joint_states', 'link jumped farther than the rig '
                                                          'moves')
        dt = self.period if self.measurement_stamp is None else stamp - self.measurement_stamp
        self.measurement_stamp = stamp
        self.x_meas = position
        self.measurement_time = now
        if jumped and not self.watchdog_active:
            self._hold_measured('the measured link moved to a new place at once')
        if not self.compute_on_timer:
            self._step(dt)

    def _on_timer(self):
        if self.x_meas is not None and not self._stale(monotonic()):
            self._step(self.period)

    def _on_enable(self, request, response):
        self.user_enabled = bool(request.data)
        if self.user_enabled:
            if not self.watchdog_active:
                self.controller.enable()
        else:
            self.controller.disable()
        ramp = self.controller.gains.enable_ramp_s
        response.success = True
        response.message = (f'output {"enabled" if self.user_enabled else "disabled"}, '
                            f'ramping over {ramp:g} s')
        self.get_logger().info(response.message)
        return response

    # -- the loop -------------------------------------------------------------------------
    def _step(self, dt):
        """One control step on the latest measurement; publishes the command."""
        self.stats.tick(monotonic())
        now = self.measurement_time
        if self.watchdog_active:
            self.watchdog_active = False
            self.centring.cancel()
            self._hold_measured('measurements arrived' if not self.watchdog_trips else
                                'measurements back after the watchdog')
            if self.user_enabled:
                self.controller.enable()
        self._take_setpoints(monotonic())
        dt = min(max(dt, 0.1 * self.period), 10.0 * self.period)
        if self.mode == TRACKING and now - self.setpoint_time > self.watchdog_timeout:
            self.mode = HOLDING
            self.x_hold = self.x_ref
            self.get_logger().warning('the setpoint stream stopped: holding its last '
                                      f'position {self.x_hold:.4f} m')
        if self.mode == TRACKING:
            x_ref, v_ref = self.x_ref, self.v_ref
        else:
            x_ref, v_ref = self.x_hold, 0.0
        self.u = self.controller.update(x_ref, v_ref, self.x_meas, dt)
        self.command_pub.publish(self._command.bytes_for(0, (self.u,)))
        self.stats.done(monotonic())

    def _hold_measured(self, why):
        self.mode = HOLDING
        self.x_hold = self.x_meas
        self.get_logger().info(f'{why}: holding the measured position {self.x_meas:.4f} m')

    def _stale(self, now):
        return self.measurement_time is None or now - self.measurement_time > \
            self.watchdog_timeout

    def _watchdog(self):
        """Centre the valve while measurements are missing (and say so once)."""
        now = monotonic()
        if not self._stale(now):
            return
        self._take_setpoints(now)       # no step takes them meanwhile
        if not self.watchdog_active:
            self.watchdog_active = True
            self.watchdog_trips += 1
            self.get_logger().warning(f'watchdog: no measurement for {self.watchdog_timeout:g}'
                                      ' s, valve centred (command 0)')
        self.controller.reset(enabled=False)
        self.measurements.reset()
        self.u = 0.0
        if self.centring.is_canceled():
            self._centre()
            self.centring.reset()

    def _centre(self):
        """The centred valve command (the watchdog's, at the servo rate)."""
        self.command_pub.publish(self._command.bytes_for(0, (0.0,)))

    def _status(self):
        now = monotonic()

        def age(t):
            return now - t if t is not None else -1.0
        if self.watchdog_active:
            level = ERROR if self.watchdog_trips else WARN
            message = (f'watchdog: no measurement for {self.watchdog_timeout:g} s, '
                       'valve centred' if self.watchdog_trips else 'waiting for measurements')
        elif not self.user_enabled:
            level, message = OK, 'disabled (output ramped to 0)'
        elif self.mode == HOLDING:
            level, message = WARN, (f'holding {self.x_hold:.4f} m: no setpoint within '
                                    f'{1e3 * self.capture_band:g} mm of the link')
        else:
            level, message = OK, 'tracking'
        values = {'enabled': self.user_enabled, 'mode': self.mode,
                  'watchdog_active': self.watchdog_active,
                  'watchdog_trips': self.watchdog_trips,
                  'watchdog_timeout_s': self.watchdog_timeout, 'captures': self.captures,
                  'measurement_age_s': age(self.measurement_time),
                  'setpoint_age_s': age(self.setpoint_time),
                  'x_ref_m': self.x_ref if self.x_ref is not None else math.nan,
                  'x_hold_m': self.x_hold if self.x_hold is not None else math.nan,
                  'x_meas_m': self.x_meas if self.x_meas is not None else math.nan,
                  'command': self.u, 'saturated': self.controller.saturated,
                  'output_ramp': self.controller.ramp}
        values.update({f'gain_{k}': v
                       for k, v in dataclasses.asdict(self.controller.gains).items()})
        return level, message, values


def main(args=None):
    return runtime.run_node(ControllerNode, args=args)


if __name__ == '__main__':
    sys.exit(main())
