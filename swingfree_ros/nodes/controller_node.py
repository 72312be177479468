"""controller_node: closes the link position loop at the servo rate (paper Fig. 12).

Each tick it takes the latest setpoint (``/shaper/setpoint``, joint ``link``: position
and velocity) and the latest potentiometer reading (``/axis/joint_states``), runs
swingfree_ros.control.PositionController and publishes the spool command on
``/controller/commands`` (Float64MultiArray ``[u]``, u in -1..1; the ros2_control
forward-command convention).

Safety behaviour:
- watchdog: no measurement for ``watchdog_timeout_s`` → the command goes to 0 (spool
  centred, the cylinder holds), the controller is reset and the state is reported in
  the log and the diagnostics; when measurements return the output ramps back in;
- no setpoint yet → hold the first measured position; a setpoint stream that stops
  → hold its last position with zero velocity feed-forward;
- ``/controller/enable`` (std_srvs/SetBool) ramps the output in or out over
  ``enable_ramp_s`` (the controller's own ramp), never a step on the valve.

Gains are parameters; their defaults are ControllerGains.for_rig(the default rig)
(feed-forward = inverse full-spool speeds, overlap compensated) and they can be
changed at run time (validated by ControllerGains).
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

from swingfree_ros.control import ControllerGains, PositionController
from swingfree_ros.nodes import common
from swingfree_ros.rig import RigParams

GAIN_RANGES = {  # parameter: (description, low, high); ControllerGains validates too
    'kp_per_m': ('Proportional gain (1/m: spool fraction per m of error).', 0.0, 1e4),
    'kff_extend_s_per_m': ('Velocity feed-forward when extending (s/m).', 0.0, 100.0),
    'kff_retract_s_per_m': ('Velocity feed-forward when retracting (s/m).', 0.0, 100.0),
    'ki_per_m_s': ('Integral gain (1/(m s)); 0 = P + feed-forward only.', 0.0, 1e5),
    'integral_limit': ('Largest integral contribution to the command.', 0.0, 1.0),
    'overlap_compensation': ('Valve overlap added outside the linear band (fraction).',
                             0.0, 0.5),
    'overlap_band': ('Command band scaled linearly around zero (fraction).', 1e-6, 0.5),
    'enable_ramp_s': ('Ramp time of enable/disable (s).', 0.0, 60.0),
}


class ControllerNode(Node):
    """Setpoint + measurement in, spool command out, at the servo rate."""

    def __init__(self):
        super().__init__('controller_node')
        self._gain_defaults = ControllerGains.for_rig(RigParams.default())
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)
        self._declare()
        self.rate_hz = self.get_parameter('servo_rate_hz').value
        self.period = 1.0 / self.rate_hz
        self.watchdog_timeout = self.get_parameter('watchdog_timeout_s').value
        self.controller = PositionController(self._gains_from_parameters(),
                                             enabled=self.get_parameter('enabled').value)
        self.user_enabled = self.controller.enabled
        self.x_ref = None
        self.v_ref = 0.0
        self.setpoint_time = None
        self.x_meas = None
        self.measurement_time = None
        self.watchdog_active = True   # until the first measurement arrives
        self.watchdog_trips = 0
        self.u = 0.0
        self._last_tick_clock = None
        self.stats = common.loop_stats(self.rate_hz)

        self.command_pub = self.create_publisher(Float64MultiArray, common.TOPIC_COMMANDS,
                                                 common.STREAM_QOS)
        self.create_subscription(JointTrajectory, common.TOPIC_SETPOINT, self._on_setpoint,
                                 common.STREAM_QOS)
        self.create_subscription(JointState, common.TOPIC_JOINT_STATES, self._on_measurement,
                                 common.STREAM_QOS)
        self.create_service(SetBool, common.SERVICE_ENABLE, self._on_enable)
        self.diagnostics = common.Diagnostics(self, self.stats, self._status)
        self.timer = self.create_timer(self.period, self._tick)
        self.get_logger().info(
            f'position controller at {self.rate_hz:g} Hz, kp {self.controller.gains.kp_per_m:g}'
            f' 1/m, watchdog {self.watchdog_timeout:g} s, '
            f'{"enabled" if self.user_enabled else "disabled"}')

    def _declare(self):
        params = [
            ('servo_rate_hz', 500.0, common.float_param('Control loop rate (Hz).', 10.0, 2000.0,
                                                        read_only=True)),
            ('watchdog_timeout_s', 0.1, common.float_param(
                'No measurement for this long centres the valve (s).', 0.001, 10.0,
                read_only=True)),
            ('enabled', True, common.plain_param('Start with the output enabled.',
                                                 read_only=True)),
        ]
        for name, (description, low, high) in GAIN_RANGES.items():
            default = float(getattr(self._gain_defaults, name))
            params.append((name, default, common.float_param(description, low, high)))
        self.declare_parameters('', params)

    def _gains_from_parameters(self, changed=()):
        values = {name: self.get_parameter(name).value for name in GAIN_RANGES}
        values.update({p.name: p.value for p in changed if p.name in GAIN_RANGES})
        return ControllerGains(**values)

    def _validate(self, parameters):
        for param in parameters:
            if isinstance(param.value, float) and not math.isfinite(param.value):
                return SetParametersResult(successful=False,
                                           reason=f'{param.name} must be finite')
        gains = [p for p in parameters if p.name in GAIN_RANGES]
        if gains and hasattr(self, 'controller'):
            try:
                self._gains_from_parameters(gains)
            except ValueError as error:
                return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _apply(self, parameters):
        """After a successful set: the controller uses the new gains from the next tick."""
        gains = [p for p in parameters if p.name in GAIN_RANGES]
        if gains and hasattr(self, 'controller'):
            self.controller.gains = self._gains_from_parameters()
            self.get_logger().info('gains changed: ' + ', '.join(
                f'{p.name}={p.value:g}' for p in gains))

    def _on_setpoint(self, message):
        if not message.points:
            return
        names = list(message.joint_names)
        index = names.index(common.SETPOINT_JOINT) if common.SETPOINT_JOINT in names else 0
        point = message.points[0]
        if len(point.positions) <= index or not math.isfinite(point.positions[index]):
            return
        self.x_ref = point.positions[index]
        velocity = point.velocities[index] if len(point.velocities) > index else 0.0
        self.v_ref = velocity if math.isfinite(velocity) else 0.0
        self.setpoint_time = common.monotonic()

    def _on_measurement(self, message):
        names = list(message.name)
        index = names.index('link') if 'link' in names else 0
        if len(message.position) <= index or not math.isfinite(message.position[index]):
            return
        self.x_meas = message.position[index]
        self.measurement_time = common.monotonic()

    def _on_enable(self, request, response):
        self.user_enabled = bool(request.data)
        if self.user_enabled:
            self.controller.enable()
        else:
            self.controller.disable()
        ramp = self.controller.gains.enable_ramp_s
        response.success = True
        response.message = (f'output {"enabled" if self.user_enabled else "disabled"}, '
                            f'ramping over {ramp:g} s')
        self.get_logger().info(response.message)
        return response

    def _tick(self):
        now = common.monotonic()
        self.stats.tick(now)
        clock_now = self.get_clock().now().nanoseconds * 1e-9
        dt = self.period if self._last_tick_clock is None else clock_now - self._last_tick_clock
        self._last_tick_clock = clock_now
        dt = min(max(dt, 0.1 * self.period), 10.0 * self.period)
        stale = self.measurement_time is None or now - self.measurement_time > \
            self.watchdog_timeout
        if stale:
            if not self.watchdog_active:
                self.watchdog_active = True
                self.watchdog_trips += 1
                self.get_logger().warning(
                    f'watchdog: no measurement for {self.watchdog_timeout:g} s, '
                    'valve centred (command 0)')
            self.controller.reset(enabled=False)
            self.u = 0.0
        else:
            if self.watchdog_active:
                self.watchdog_active = False
                if self.watchdog_trips:
                    self.get_logger().info('watchdog: measurements back, output ramping in')
                if self.user_enabled:
                    self.controller.enable()
            if self.x_ref is None:
                self.x_ref, self.v_ref = self.x_meas, 0.0
            v_ref = self.v_ref if not self._setpoint_stale(now) else 0.0
            self.u = self.controller.update(self.x_ref, v_ref, self.x_meas, dt)
        self.command_pub.publish(Float64MultiArray(data=[self.u]))
        self.stats.done(common.monotonic())

    def _setpoint_stale(self, now):
        return self.setpoint_time is None or now - self.setpoint_time > self.watchdog_timeout

    def _status(self):
        now = common.monotonic()
        age = (lambda t: now - t if t is not None else -1.0)
        if self.watchdog_active:
            level = common.ERROR if self.watchdog_trips else common.WARN
            message = (f'watchdog: no measurement for {self.watchdog_timeout:g} s, '
                       'valve centred' if self.watchdog_trips else 'waiting for measurements')
        elif not self.user_enabled:
            level, message = common.OK, 'disabled (output ramped to 0)'
        elif self._setpoint_stale(now):
            level, message = common.WARN, 'no setpoint stream, holding the last position'
        else:
            level, message = common.OK, 'tracking'
        values = {'enabled': self.user_enabled, 'watchdog_active': self.watchdog_active,
                  'watchdog_trips': self.watchdog_trips,
                  'measurement_age_s': age(self.measurement_time),
                  'setpoint_age_s': age(self.setpoint_time),
                  'x_ref_m': self.x_ref if self.x_ref is not None else math.nan,
                  'x_meas_m': self.x_meas if self.x_meas is not None else math.nan,
                  'command': self.u, 'saturated': self.controller.saturated,
                  'output_ramp': self.controller.ramp}
        values.update({f'gain_{k}': v
                       for k, v in dataclasses.asdict(self.controller.gains).items()})
        return level, message, values


def main(args=None):
    return common.run_node(ControllerNode, args=args)


if __name__ == '__main__':
    sys.exit(main())
