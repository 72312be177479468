"""shaper_node: streams the preshaped link setpoint at the servo rate (docs/ros.md).

- ``/shaper/setpoint`` (JointTrajectory, joint ``link``, one point with position,
  velocity and acceleration, stamped): every servo period, also when idle (the last
  position is held).  The point is the Plan sampled at the node-clock time since the
  move started, so a late or missed tick never shifts the trajectory.
- ``/shaper/plan`` (transient-local): the whole planned move sampled at the servo
  period, ``header.stamp`` = move start; ``/shaper/move`` (transient-local, JSON
  String): move_id, method, every move parameter, start/target, start_time, duration
  and the plan summary.  A stop is published the same way with method ``stop``.
- ``/shaper/start_move`` (std_srvs/Trigger) plans a move from the held position with
  the current parameters through ``shaping.plan_move``; the library's refusal text is
  returned as ``message`` with ``success=false`` and the node keeps streaming.
- ``/shaper/stop`` (Trigger) replaces the running move by ``shaping.stop.plan_stop``:
  brought to rest, with the swing the move has excited so far (model frequency)
  cancelled as well.

- ``/shaper/identify`` (Trigger) makes a small identification move, collects the swing
  potentiometer from ``/axis/joint_states`` during the free swing after it, estimates
  ωn and ζ (``identification.estimate_swing``) and answers with them and their
  uncertainty (also on ``/diagnostics``).  Only a trusted estimate is kept (otherwise
  the response says why); then the excited swing is cancelled with the identified
  frequency in passes (``identification.SwingCanceller``: cancel, measure the swing
  left, again while above the threshold) and, while ``use_identified`` is true, later
  moves use the identified ωn and ζ instead of the configured ones.

Move parameters are ROS parameters with descriptors; ``0`` means "not given" for the
three ways to state the swing frequency (omega_n_rad_s, period_s, pendulum_*) and for
the velocity/acceleration limits.
"""
import json
import math
import sys

from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.task import Future
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from swingfree_ros.identification import (
    CancelPolicy, IDENT_AMPLITUDE_DEG, IdentificationSession, plan_identification_move,
    SwingCanceller)
from swingfree_ros.nodes import common
from swingfree_ros.shaping import Limits, METHODS, MoveSpec, PROFILES, plan_move
from swingfree_ros.shaping.stop import history_phasor, plan_stop

BASES = [name for name, profile in PROFILES.items() if not profile.start_jump]
IDENTIFY_GRACE_S = 2.0      # extra wait for swing samples before the service gives up
MAX_PLAN_POINTS = 20000
# Parameters that describe a move (published with it on /shaper/move).
MOVE_PARAMETERS = (
    'method', 'target_m', 'duration_s', 'omega_n_rad_s', 'period_s', 'pendulum_mass_kg',
    'pendulum_cg_distance_m', 'pendulum_inertia_cg_kg_m2', 'damping', 'ei_tolerance',
    'y1_m', 'base_profile', 'smoothing_s', 'min_position_m', 'max_position_m',
    'max_velocity_m_s', 'max_acceleration_m_s2')


def _declarations():
    f = common.float_param
    return [
        ('servo_rate_hz', 500.0, f('Setpoint stream rate (Hz).', 10.0, 2000.0, read_only=True)),
        ('initial_position_m', 0.15, f('Position held from start-up until the first move (m).',
                                       -10.0, 10.0, read_only=True)),
        ('method', 'ramp_cycloid', common.plain_param('Shaping method of the next move.',
                                                      choices=list(METHODS))),
        ('target_m', 0.45, f('Absolute link target of the next move (m); must lie in '
                             '[min_position_m, max_position_m].', -10.0, 10.0)),
        ('duration_s', 1.8, f('Total move time incl. shaper and smoothing (s).', 0.0, 600.0)),
        ('omega_n_rad_s', 0.0, f('Swing natural frequency (rad/s); 0 = not given.',
                                 0.0, 1000.0)),
        ('period_s', 1.4, f('Swing period (s); 0 = not given.', 0.0, 1000.0)),
        ('pendulum_mass_kg', 0.0, f('Pendulum mass m for eq. 5 (kg); 0 = not given.',
                                    0.0, 1e4)),
        ('pendulum_cg_distance_m', 0.0, f('Hook to centre of gravity r for eq. 5 (m).',
                                          0.0, 100.0)),
        ('pendulum_inertia_cg_kg_m2', 0.0, f('Inertia about the CG, IG, for eq. 5 (kg m^2).',
                                             0.0, 1e4)),
        ('damping', 0.0, f('Swing damping ratio of the model.', 0.0, 0.99)),
        ('ei_tolerance', 0.05, f('Residual tolerance of the EI shapers.', 0.001, 0.49)),
        ('y1_m', 0.15, f('Base share Y1 of ramp_custom (m), e.g. 0.15 (paper Fig. 5).',
                         -10.0, 10.0)),
        ('base_profile', 'cycloid', common.plain_param(
            'Base profile convolved with the impulse shapers.', choices=BASES)),
        ('smoothing_s', 0.0, f('Corner-smoothing filter length (s).', 0.0, 10.0)),
        ('min_position_m', 0.0, f('Lower end of the usable stroke (m).', -10.0, 10.0)),
        ('max_position_m', 0.6, f('Upper end of the usable stroke (m).', -10.0, 10.0)),
        ('max_velocity_m_s', 0.45, f('Velocity limit (m/s); 0 = not checked.', 0.0, 100.0)),
        ('max_acceleration_m_s2', 0.0, f('Acceleration limit (m/s^2); 0 = not checked (the '
                                         'ramp methods need smoothing_s > 0 to pass one).',
                                         0.0, 1e4)),
        ('use_identified', True, common.plain_param(
            'Later moves use the omega_n and damping found by /shaper/identify (once a '
            'trusted estimate exists) instead of the configured frequency.')),
        ('identification_amplitude_deg', IDENT_AMPLITUDE_DEG, f(
            'Swing the identification move aims at (deg).', 1.0, 15.0)),
        ('identification_record_s', 3.0, f('Free swing recorded for identification (s).',
                                           0.5, 60.0)),
        ('identification_cancel_threshold_deg', CancelPolicy.threshold_deg, f(
            'Swing left after a cancelling move (deg) above which another one is made.',
            0.01, 5.0)),
        ('identification_cancel_passes', CancelPolicy.max_passes, common.int_param(
            'Most swing-cancelling moves after one identification.', 1, 10)),
        ('identification_cancel_record_periods', CancelPolicy.record_periods, f(
            'Free swing measured after each cancelling move (swing periods).', 1.0, 10.0)),
        ('identification_compensate_lag', True, common.plain_param(
            'Start the swing-cancelling move by the link lag measured during the '
            'identification move (transport + position loop).')),
    ]


class ShaperNode(Node):
    """Setpoint stream, move and stop services."""

    def __init__(self):
        super().__init__('shaper_node')
        self.add_on_set_parameters_callback(self._validate)
        self.declare_parameters('', _declarations())
        self.rate_hz = self.get_parameter('servo_rate_hz').value
        self.period = 1.0 / self.rate_hz
        self.hold = self.get_parameter('initial_position_m').value
        self.active = None          # (plan, start time in ns, move dict) while moving
        self.state = 'idle'
        self.move_id = 0
        self.refusals = 0
        self.last_refusal = ''
        self.stats = common.loop_stats(self.rate_hz)
        self.identifying = None     # (SwingWindow, Future) from /shaper/identify to its answer
        self.identified = None      # the last trusted SwingEstimate
        self.last_identification = None
        self.last_cancel = None     # SwingCanceller of the last identification

        self.setpoint_pub = self.create_publisher(JointTrajectory, common.TOPIC_SETPOINT,
                                                  common.STREAM_QOS)
        self.plan_pub = self.create_publisher(JointTrajectory, common.TOPIC_PLAN,
                                              common.LATCHED_QOS)
        self.move_pub = self.create_publisher(String, common.TOPIC_MOVE, common.LATCHED_QOS)
        self.create_service(Trigger, common.SERVICE_START_MOVE, self._on_start_move)
        self.create_service(Trigger, common.SERVICE_STOP, self._on_stop)
        # own group: the handler awaits the recording while the stream keeps ticking
        self.create_service(Trigger, common.SERVICE_IDENTIFY, self._on_identify,
                            callback_group=MutuallyExclusiveCallbackGroup())
        self._point = JointTrajectoryPoint()
        self._message = JointTrajectory(joint_names=[common.SETPOINT_JOINT],
                                        points=[self._point])
        self.diagnostics = common.Diagnostics(self, self.stats, self._status)
        self.timer = self.create_timer(self.period, self._tick)
        self.get_logger().info(f'setpoint stream at {self.rate_hz:g} Hz, holding '
                               f'{self.hold:.4f} m')

    # -- parameters -----------------------------------------------------------------------
    def _validate(self, parameters):
        """Choices of the string parameters (ranges and types: the descriptors)."""
        for param in parameters:
            if param.name == 'method' and param.value not in METHODS:
                return SetParametersResult(
                    successful=False, reason=f'unknown method {param.value!r}; choose one of '
                                             f'{", ".join(METHODS)}')
            if param.name == 'base_profile' and param.value not in BASES:
                return SetParametersResult(
                    successful=False, reason=f'unknown base profile {param.value!r}; choose '
                                             f'one of {", ".join(BASES)}')
        return SetParametersResult(successful=True)

    def _values(self):
        values = {name: self.get_parameter(name).value for name in MOVE_PARAMETERS}
        if self.identified is not None and self.get_parameter('use_identified').value:
            values.update(omega_n_rad_s=self.identified.omega_n, period_s=0.0,
                          pendulum_mass_kg=0.0, pendulum_cg_distance_m=0.0,
                          pendulum_inertia_cg_kg_m2=0.0,
                          damping=self.identified.zeta_for_shaping)
        return values

    @staticmethod
    def _limits(values):
        """Limits from the parameters (ValueError if inconsistent)."""
        return Limits(min_position=values['min_position_m'],
                      max_position=values['max_position_m'],
                      max_velocity=values['max_velocity_m_s'] or None,
                      max_acceleration=values['max_acceleration_m_s2'] or None)

    def _spec(self, values):
        """MoveSpec of the next move from the parameters; the library validates it."""
        pendulum = (values['pendulum_mass_kg'], values['pendulum_cg_distance_m'],
                    values['pendulum_inertia_cg_kg_m2'])
        return MoveSpec(
            method=values['method'], duration=values['duration_s'], start=self.hold,
            target=values['target_m'], omega_n=values['omega_n_rad_s'] or None,
            period=values['period_s'] or None,
            pendulum=pendulum if any(pendulum) else None, damping=values['damping'],
            smoothing=values['smoothing_s'], base=values['base_profile'],
            y1=values['y1_m'] if values['method'] == 'ramp_custom' else None,
            tolerance=values['ei_tolerance'])

    # -- services -------------------------------------------------------------------------
    def _refuse(self, response, message):
        self.refusals += 1
        self.last_refusal = message
        self.get_logger().warning(f'refused: {message}')
        response.success = False
        response.message = message
        return response

    def _on_start_move(self, request, response):
        now = self.get_clock().now().nanoseconds
        if self.active is not None:
            plan, start, move = self.active
            left = plan.duration - (now - start) * 1e-9
            return self._refuse(response, f'a move is already running (move {move["move_id"]}, '
                                          f'{move["method"]}, {left:.3f} s left); wait for '
                                          f'its end or call {common.SERVICE_STOP}')
        if self.identifying is not None:
            return self._refuse(response, 'an identification is recording the free swing; '
                                          f'wait for {common.SERVICE_IDENTIFY} to answer')
        values = self._values()
        try:
            spec, limits = self._spec(values), self._limits(values)
            if not limits.min_position <= self.hold <= limits.max_position:
                raise ValueError(f'the held position {self.hold:.4g} m is outside the stroke '
                                 f'[{limits.min_position:.4g}, {limits.max_position:.4g}] m')
            plan = plan_move(spec, limits)
        except ValueError as error:
            return self._refuse(response, str(error))
        move = self._begin(plan, {'parameters': values, **plan.summary()})
        response.success = True
        response.message = (f'move {move["move_id"]} started: {plan.method} from '
                            f'{plan.start:.4f} m to {plan.target:.4f} m in '
                            f'{plan.duration:.3f} s')
        self.get_logger().info(response.message)
        return response

    def _on_stop(self, request, response):
        clock_now = self.get_clock().now()
        now = clock_now.nanoseconds
        if self.active is None:
            response.success = True
            response.message = f'no move running; holding {self.hold:.4f} m'
            return response
        plan, start, move = self.active
        if self.state == 'stopping':
            left = plan.duration - (now - start) * 1e-9
            return self._refuse(response, f'a stop is already in progress ({left:.3f} s left)')
        t = (now - start) * 1e-9
        position, velocity, _ = (float(v) for v in plan.sample(t))
        try:
            stop = plan_stop(position, velocity, plan.omega_n, plan.damping,
                             history_phasor(plan, t), self._limits(self._values()))
        except ValueError as error:
            return self._refuse(response, f'{error}; move {move["move_id"]} continues to its '
                                          'target (which is swing-free for the shaped methods)')
        stopped = self._begin(stop, {'stopped_move_id': move['move_id'],
                                     'stopped_at_s': t, **stop.summary()}, start=clock_now)
        response.success = True
        response.message = (f'move {move["move_id"]} stopping (move {stopped["move_id"]}): '
                            f'at rest at {stop.target:.4f} m in {stop.duration:.3f} s')
        self.get_logger().info(response.message)
        return response

    async def _on_identify(self, request, response):
        """Identification move, free-swing recording, estimate, cancel; answers when done."""
        if self.active is not None or self.identifying is not None:
            return self._refuse(response, 'a move or an identification is running; call '
                                          f'{common.SERVICE_IDENTIFY} when the shaper is idle')
        values = self._values()
        try:
            limits = self._limits(values)
            # only the swing frequency of this spec is used (same parameter mapping)
            omega = self._spec({**values, 'method': 'cycloid',
                                'target_m': self.hold + 1.0}).omega_n
            plan = plan_identification_move(
                omega, self.hold, limits, self.get_parameter('identification_amplitude_deg').value)
        except ValueError as error:
            return self._refuse(response, f'identification move refused: {error}')
        # subscribed before the move: its link samples give the loop's lag
        subscription = self.create_subscription(JointState, common.TOPIC_JOINT_STATES,
                                                self._on_joint_states, common.STREAM_QOS)
        try:
            move = self._begin(plan, {'purpose': 'identification', **plan.summary()})
            record = self.get_parameter('identification_record_s').value
            session = IdentificationSession(plan, move['start_time'], record=record)
            await self._record(session)
            return await self._identified(session, limits, response)
        finally:
            self.destroy_subscription(subscription)
            self.identifying = None

    async def _record(self, window):
        """Collect /axis/joint_states swing samples into ``window`` until it is over."""
        done = Future()
        self.identifying = (window, done)
        await done

    async def _identified(self, session, limits, response):
        """Estimate of the recorded swing; a trusted one is kept and its swing cancelled."""
        try:
            estimate = session.estimate()
        except ValueError as error:
            return self._refuse(response, f'identification failed: {error}')
        self.last_identification = estimate
        self.last_cancel = None
        text = (f'omega_n = {estimate.omega_n:.4f} ± {estimate.omega_n_std:.4f} rad/s '
                f'(period {estimate.period:.4f} s), zeta = {estimate.zeta:.4f} ± '
                f'{estimate.zeta_std:.4f}, amplitude {math.degrees(estimate.amplitude):.2f} '
                f'deg over {estimate.cycles:.1f} cycles')
        if not estimate.trusted:
            return self._refuse(response, f'estimate not trusted ({text}): '
                                          f'{"; ".join(estimate.reasons)}; parameters '
                                          'unchanged')
        self.identified = estimate
        text += ('; later moves use it' if self.get_parameter('use_identified').value else
                 '; kept, but later moves use the configured frequency (use_identified false)')
        text += await self._cancel(session, estimate, limits)
        response.success = True
        response.message = f'identified: {text}'
        self.get_logger().info(response.message)
        return response

    async def _cancel(self, session, estimate, limits):
        """Swing-cancelling passes (identification.SwingCanceller); text for the response."""
        lag, lag_text = 0.0, 'lag not compensated'
        if self.get_parameter('identification_compensate_lag').value:
            try:
                lag = session.lag()
                lag_text = f'link lag {1e3 * lag:.1f} ms compensated'
            except ValueError as error:
                lag_text = f'lag not compensated: {error}'
        policy = CancelPolicy(
            threshold_deg=self.get_parameter('identification_cancel_threshold_deg').value,
            max_passes=self.get_parameter('identification_cancel_passes').value,
            record_periods=self.get_parameter('identification_cancel_record_periods').value)
        canceller = SwingCanceller(estimate, limits, policy, lag)
        self.last_cancel = canceller
        moves, problem = [], ''
        while True:
            now = self.get_clock().now()
            try:
                cancel = canceller.plan(now.nanoseconds * 1e-9, self.hold)
            except ValueError as error:
                problem = f'; no cancelling move within the limits: {error}'
                break
            if cancel.duration > 0.0:
                moves.append(self._begin(cancel, {'purpose': 'swing cancel', 'pass':
                                                  canceller.passes, **cancel.summary()},
                                         start=now)['move_id'])
            await self._record(canceller.window)
            try:
                canceller.measure()
            except ValueError as error:
                problem = f'; the swing left was not measured: {error}'
                break
            if not canceller.again:
                break
        left = ('unknown' if canceller.left_deg is None else
                f'{canceller.left_deg:.3f} deg left (threshold {policy.threshold_deg:g} deg: '
                f'{canceller.outcome})')
        return (f'; cancelling the excited swing: {canceller.passes} pass(es) '
                f'(moves {", ".join(map(str, moves)) or "none"}), {left}, {lag_text}{problem}')

    def _on_joint_states(self, msg):
        swing = common.JOINT_NAMES[1]
        if self.identifying is None or swing not in msg.name:
            return
        session, done = self.identifying
        t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        names = list(msg.name)
        link = msg.position[names.index(common.JOINT_NAMES[0])] \
            if common.JOINT_NAMES[0] in names else None
        if session.add(t, msg.position[names.index(swing)], link) and not done.done():
            done.set_result(True)

    def _begin(self, plan, description, start=None):
        """Make ``plan`` the active trajectory (from ``start``, default now) and publish it."""
        start = self.get_clock().now() if start is None else start
        self.move_id += 1
        move = {'move_id': self.move_id, **description, 'start': plan.start,
                'target': plan.target, 'start_time': start.nanoseconds * 1e-9,
                'duration': plan.duration, 'servo_rate_hz': self.rate_hz}
        self.active = (plan, start.nanoseconds, move)
        self.state = 'stopping' if plan.method == 'stop' else 'moving'
        self.plan_pub.publish(self._plan_message(plan, start))
        self.move_pub.publish(String(data=json.dumps(move)))
        return move

    def _plan_message(self, plan, start):
        count = min(MAX_PLAN_POINTS, int(math.ceil(plan.duration * self.rate_hz)) + 1)
        step = plan.duration / max(count - 1, 1)
        times = [i * step for i in range(count)]
        pos, vel, acc = plan.sample(times)
        message = JointTrajectory(joint_names=[common.SETPOINT_JOINT])
        message.header.stamp = start.to_msg()
        message.points = [
            JointTrajectoryPoint(positions=[float(p)], velocities=[float(v)],
                                 accelerations=[float(a)],
                                 time_from_start=Duration(seconds=t).to_msg())
            for t, p, v, a in zip(times, pos, vel, acc)]
        return message

    # -- the stream -----------------------------------------------------------------------
    def _tick(self):
        self.stats.tick(common.monotonic())
        now = self.get_clock().now()
        if self.identifying is not None:
            session, done = self.identifying
            if now.nanoseconds * 1e-9 > session.t_to + IDENTIFY_GRACE_S and not done.done():
                done.set_result(False)      # samples stopped arriving: estimate what came
        position, velocity, acceleration = self.hold, 0.0, 0.0
        if self.active is not None:
            plan, start, move = self.active
            t = (now.nanoseconds - start) * 1e-9
            if t >= plan.duration:
                self.hold = float(plan.target)
                position = self.hold
                self.active = None
                self.state = 'idle'
                self.get_logger().info(f'move {move["move_id"]} ended at {self.hold:.4f} m')
            else:
                position, velocity, acceleration = (float(v) for v in plan.sample(t))
        point = self._point
        point.positions = [position]
        point.velocities = [velocity]
        point.accelerations = [acceleration]
        self._message.header.stamp = now.to_msg()
        self.setpoint_pub.publish(self._message)
        self.stats.done(common.monotonic())

    def _status(self):
        values = {'state': self.state, 'held_position_m': self.hold, 'moves': self.move_id,
                  'refusals': self.refusals, 'last_refusal': self.last_refusal}
        if self.active is not None:
            plan, _, move = self.active
            values.update(move_id=move['move_id'], method=plan.method,
                          target_m=float(plan.target))
        level = common.OK
        message = self.state if not self.last_refusal else \
            f'{self.state}; last refusal: {self.last_refusal}'
        if self.identifying is not None:
            values['identification'] = 'recording' if self.last_cancel is None else \
                f'cancelling the swing, pass {self.last_cancel.passes}'
        estimate = self.last_identification
        if estimate is not None:
            values.update(identified_omega_n_rad_s=estimate.omega_n,
                          identified_omega_n_std_rad_s=estimate.omega_n_std,
                          identified_damping=estimate.zeta,
                          identified_damping_std=estimate.zeta_std,
                          identification_trusted=estimate.trusted,
                          identification_reasons='; '.join(estimate.reasons) or 'none',
                          using_identified=bool(self.identified is not None
                                                and self.get_parameter('use_identified').value))
            if not estimate.trusted:
                level = common.WARN
        canceller = self.last_cancel
        if canceller is not None:
            values.update(identification_cancel_passes=canceller.passes,
                          identification_lag_s=canceller.lag)
            if canceller.left_deg is not None:
                values['identification_swing_left_deg'] = canceller.left_deg
        return level, message, values


def main(args=None):
    return common.run_node(ShaperNode, args=args)


if __name__ == '__main__':
    sys.exit(main())
