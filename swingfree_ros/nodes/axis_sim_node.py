"""axis_sim_node: the simulated hydraulic axis in real time (stand-in for the rig).

A steady-clock timer at the servo rate advances the rig model (swingfree_ros.rig)
by the wall time elapsed since the start, in fixed steps of one servo period, with
the latest spool command held (zero-order hold).  After each tick it publishes

- ``/axis/joint_states``: the potentiometer readings, joints ``link`` (m) and ``swing`` (rad);
- ``/axis/true_state``: ground truth; joints ``link`` (position m, velocity m/s, effort =
  actuator force P1 A1 - P2 A2 in N), ``swing`` (rad, rad/s), ``spool`` (fraction of full
  stroke, 1/s), ``pressure_a`` and ``pressure_b`` (position = chamber pressure in Pa).

If the loop falls behind by more than ``max_catch_up_s`` the excess wall time is
dropped (reported in the diagnostics) instead of integrating a burst that would make
it fall further behind.  With ``publish_clock`` the node publishes ``/clock`` with the
model time, and stamps its messages with it, for nodes run with ``use_sim_time``.
"""
import dataclasses
import math
import sys

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.time import Time
from rcl_interfaces.msg import SetParametersResult
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from swingfree_ros.nodes import common
from swingfree_ros.rig import make_axis, MODELS, Potentiometers, RigParams

TRUE_STATE_JOINTS = ['link', 'swing', 'spool', 'pressure_a', 'pressure_b']


class AxisSimNode(Node):
    """Publishes the simulated potentiometers and ground truth; consumes spool commands."""

    def __init__(self):
        super().__init__('axis_sim_node')
        self.add_on_set_parameters_callback(self._validate)
        self._declare()
        p = self._values()
        self.rate_hz = p['servo_rate_hz']
        self.dt = 1.0 / self.rate_hz
        self.max_catch_up_steps = max(1, int(round(p['max_catch_up_s'] / self.dt)))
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
        self.axis = make_axis(rig, p['model'])
        self.model = p['model']
        self.pots = Potentiometers(rig, seed=p['seed'])
        self.publish_clock = p['publish_clock']
        self.command = self.axis.state.spool
        self.commands_received = 0
        self.bad_commands = 0
        self.last_command_time = None
        self.steps = 0
        self.dropped_s = 0.0
        self.stats = common.loop_stats(self.rate_hz)

        self.measured_pub = self.create_publisher(JointState, common.TOPIC_JOINT_STATES,
                                                  common.STREAM_QOS)
        self.true_pub = self.create_publisher(JointState, common.TOPIC_TRUE_STATE,
                                              common.STREAM_QOS)
        self.clock_pub = self.create_publisher(ClockMsg, '/clock', 10) \
            if self.publish_clock else None
        self.create_subscription(Float64MultiArray, common.TOPIC_COMMANDS, self._on_command,
                                 common.STREAM_QOS)
        self.diagnostics = common.Diagnostics(self, self.stats, self._status)
        self._start = None
        self.timer = self.create_timer(self.dt, self._tick,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'axis model {self.model} at {self.rate_hz:g} Hz, omega_n '
            f'{rig.pendulum.omega_n:.3f} rad/s, start x {self.axis.state.x:.3f} m')

    def _declare(self):
        params = [
            ('rig_file', '', common.plain_param(
                'Rig YAML (swingfree_ros.rig layout); empty = config/rig_default.yaml.',
                read_only=True)),
            ('model', 'full', common.plain_param('Axis model variant.', read_only=True,
                                                 choices=sorted(MODELS))),
            ('servo_rate_hz', 500.0, common.float_param(
                'Simulation/publication rate (Hz).', 10.0, 2000.0, read_only=True)),
            ('max_catch_up_s', 0.05, common.float_param(
                'Largest wall-time backlog integrated in one tick (s); more is dropped.',
                0.001, 1.0, read_only=True)),
            ('pendulum_period_s', 0.0, common.float_param(
                'True pendulum period (s) for robustness runs; 0 = from the rig file.',
                0.0, 20.0, read_only=True)),
            ('pendulum_mass_kg', 0.0, common.float_param(
                'True object mass (kg); 0 = from the rig file.', 0.0, 1000.0,
                read_only=True)),
            ('pendulum_cg_distance_m', 0.0, common.float_param(
                'True hook-to-CG distance (m); 0 = from the rig file.', 0.0, 10.0,
                read_only=True)),
            ('pendulum_inertia_cg_kg_m2', -1.0, common.float_param(
                'True inertia about the CG (kg m^2); negative = from the rig file.', -1.0,
                100.0, read_only=True)),
            ('seed', 0, common.int_param('Seed of the potentiometer noise.', 0, 2 ** 31 - 1,
                                         read_only=True)),
            ('publish_clock', False, common.plain_param(
                'Publish /clock with the model time and stamp messages with it.',
                read_only=True)),
        ]
        self.declare_parameters('', params)

    def _values(self):
        names = ('rig_file', 'model', 'servo_rate_hz', 'max_catch_up_s', 'pendulum_period_s',
                 'pendulum_mass_kg', 'pendulum_cg_distance_m', 'pendulum_inertia_cg_kg_m2', 'seed',
                 'publish_clock')
        return {name: self.get_parameter(name).value for name in names}

    @staticmethod
    def _validate(parameters):
        for param in parameters:
            if param.name == 'model' and param.value not in MODELS:
                return SetParametersResult(
                    successful=False,
                    reason=f'model must be one of {", ".join(sorted(MODELS))}, '
                           f'got {param.value!r}')
            if isinstance(param.value, float) and not math.isfinite(param.value):
                return SetParametersResult(successful=False,
                                           reason=f'{param.name} must be finite')
        return SetParametersResult(successful=True)

    def _on_command(self, message):
        if len(message.data) < 1 or not math.isfinite(message.data[0]):
            self.bad_commands += 1
            return
        self.command = message.data[0]
        self.commands_received += 1
        self.last_command_time = common.monotonic()

    def _tick(self):
        now = common.monotonic()
        self.stats.tick(now)
        if self._start is None:
            self._start = now
        due = int((now - self._start) / self.dt + 1e-6) - self.steps
        if due > self.max_catch_up_steps:
            skipped = due - self.max_catch_up_steps
            self._start += skipped * self.dt
            self.dropped_s += skipped * self.dt
            due = self.max_catch_up_steps
        for _ in range(due):
            self.axis.step(self.command, self.dt)
        self.steps += due
        self._publish(self.axis.state)
        self.stats.done(common.monotonic())

    def _publish(self, state):
        if self.publish_clock:
            stamp = Time(seconds=state.t).to_msg()
            self.clock_pub.publish(ClockMsg(clock=stamp))
        else:
            stamp = self.get_clock().now().to_msg()
        x_meas, theta_meas = self.pots.measure(state.x, state.theta)
        measured = JointState(name=common.JOINT_NAMES, position=[x_meas, theta_meas])
        measured.header.stamp = stamp
        self.measured_pub.publish(measured)
        cyl = self.rig.cylinder
        force = state.p1 * cyl.piston_area_m2 - state.p2 * cyl.annulus_area_m2
        truth = JointState(name=TRUE_STATE_JOINTS,
                           position=[state.x, state.theta, state.spool, state.p1, state.p2],
                           velocity=[state.v, state.omega, state.spool_velocity, 0.0, 0.0],
                           effort=[force, 0.0, 0.0, 0.0, 0.0])
        truth.header.stamp = stamp
        self.true_pub.publish(truth)

    def _status(self):
        state = self.axis.state
        age = (common.monotonic() - self.last_command_time) \
            if self.last_command_time is not None else -1.0
        level, message = common.OK, 'running'
        if self.commands_received == 0:
            level, message = common.WARN, 'no spool command received yet'
        at_end_stop = not 0.0 < state.x < self.rig.cylinder.stroke_m
        if at_end_stop:
            level, message = common.WARN, f'link at an end stop (x = {state.x:.4f} m)'
        values = {'model': self.model, 'model_time_s': state.t, 'link_m': state.x,
                  'at_end_stop': at_end_stop,
                  'swing_rad': state.theta, 'spool_command': self.command,
                  'commands_received': self.commands_received,
                  'bad_commands': self.bad_commands, 'command_age_s': age,
                  'dropped_time_s': self.dropped_s,
                  'omega_n_rad_s': self.rig.pendulum.omega_n}
        return level, message, values


def main(args=None):
    return common.run_node(AxisSimNode, args=args)


if __name__ == '__main__':
    sys.exit(main())
