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

"""shaper_node: streams the preshaped link setpoint at the servo rate (docs/ros.md).

A thin wrapper over swingfree_ros.servo.shaper_core.ShaperCore, which decides everything
(see there); this node turns messages into its inputs and its outputs into messages.
Names are relative (swingfree_ros.foundation.graph), so a rig runs under any namespace.

- ``setpoint`` (JointTrajectory, joint ``link``, one point: position, velocity,
  acceleration, stamped): every servo period once the first ``joint_states``
  measurement has arrived (the stream starts by holding the measured position).
- ``~/joint_trajectory`` (JointTrajectory, joint ``link``): a goal, the
  joint_trajectory_controller convention: the last point is the target,
  ``time_from_start`` of the last point the duration; several points are a path,
  interpolated and shaped.  Planned and started atomically with the node's current
  method and limits; a goal during a move replaces it (swing-free stop first).
- ``~/velocity_command`` (Float64MultiArray ``[v]``, m/s): an operator drives the link;
  shaped online, limited, and brought to a swing-free stop when the commands stop.
- ``~/start_move``, ``~/stop``, ``~/identify`` (std_srvs/Trigger): the move of the
  move parameters, a swing-free stop, an identification of the swing; each answers
  when its plan is ready (planning runs in worker processes, never in the stream).
- ``~/plan`` and ``~/move`` (transient-local): each trajectory sampled at the servo
  period, and its JSON description; ``~/state`` (DiagnosticStatus, 10 Hz): the move
  state for clients; ``/diagnostics`` (1 Hz).
"""
import json
import math
import sys

from diagnostic_msgs.msg import DiagnosticStatus
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from swingfree_ros.foundation import graph
from swingfree_ros.servo.control import JumpFilter
from swingfree_ros.estimation.identification import (
    CancelPolicy, identification_procedure, IdentifySettings)
from swingfree_ros.ros.nodes import parameters, runtime
from swingfree_ros.ros.nodes.clocks import loop_stats, monotonic, stamp_seconds
from swingfree_ros.ros.nodes.descriptors import check_parameters, declare_parameters
from swingfree_ros.ros.nodes.diagnostics import Diagnostics, make_status, OK, Rejections, WARN
from swingfree_ros.ros.nodes.inbox import Inbox, LaterAnswers
from swingfree_ros.ros.nodes.qos import LATCHED_QOS, STREAM_QOS
from swingfree_ros.ros.nodes.wire import plan_message, Template
from swingfree_ros.rig import RigParams
from swingfree_ros.rig.limits import hard_limits
from swingfree_ros.servo.shaper_core import Events, Goal, ShaperCore
from swingfree_ros.shaping import Limits
from swingfree_ros.shaping.moves import swing_frequency
from swingfree_ros.shaping.trajectory import Waypoint
from swingfree_ros.servo.worker_pool import WorkerPool

#: the shaper's requests are taken (and answered) every this many servo ticks.
REQUEST_POLL_TICKS = 5
STATE_RATE_HZ = 10.0
#: a goal longer than this (points) is refused: it would not be a path but a stream.
MAX_GOAL_POINTS = 1000
# Parameters that describe a move (published with it on ~/move).
MOVE_PARAMETERS = (
    'method', 'target_m', 'duration_s', 'omega_n_rad_s', 'period_s', 'pendulum_mass_kg',
    'pendulum_cg_distance_m', 'pendulum_inertia_cg_kg_m2', 'damping', 'ei_tolerance',
    'y1_m', 'base_profile', 'smoothing_s', 'min_position_m', 'max_position_m',
    'max_velocity_m_s', 'max_acceleration_m_s2')
LIMIT_PARAMETERS = ('min_position_m', 'max_position_m', 'max_velocity_m_s',
                    'max_acceleration_m_s2')
HARDWARE_ID = 'swingfree shaper'


def _setpoint_template():
    def build(markers):
        point = JointTrajectoryPoint(positions=[markers[0]], velocities=[markers[1]],
                                     accelerations=[markers[2]])
        return JointTrajectory(joint_names=[graph.SETPOINT_JOINT], points=[point])
    return Template(build, 3)


class ShaperNode(Node, Events):
    """The setpoint stream, goals, operator commands and services of the shaper."""

    def __init__(self):
        super().__init__(graph.SHAPER_NODE)
        p = self.get_parameter
        # the rig file comes first: its hard limits check the (start-up) soft limits
        table = parameters.SHAPER_NODE
        self._hard = None
        self.add_on_set_parameters_callback(self._validate)
        declare_parameters(self, table, only=['rig_file'])
        rig_file = p('rig_file').value
        self._hard = hard_limits(RigParams.from_yaml(rig_file) if rig_file
                                 else RigParams.default())
        declare_parameters(self, table, only=[n for n in table.names if n != 'rig_file'])
        self.rate_hz = p('servo_rate_hz').value
        self.stats = loop_stats(self.rate_hz)
        self.rejections = Rejections(self.get_logger())
        self.measurements = JumpFilter(self._hard.max_velocity)
        self.identified = None          # the last trusted SwingEstimate
        self.last_identification = None
        self.last_cancel = None         # SwingCanceller of the last identification
        self.last_goal = ''             # the outcome of the last goal, for ~/state
        self.pool = WorkerPool(preload=('swingfree_ros.servo.shaper_core',
                                        'swingfree_ros.ros.nodes.wire',
                                        'swingfree_ros.shaping.time_optimal'))
        self.pool.warm_up()
        self.core = ShaperCore(
            self.rate_hz, self.pool, events=self, message_builder=plan_message,
            measurement_timeout_s=p('measurement_timeout_s').value,
            tracking_fault_m=p('tracking_fault_m').value,
            tracking_fault_s=p('tracking_fault_s').value)

        self._setpoint = _setpoint_template()
        self._clock = self.get_clock()
        self.setpoint_pub = self.create_publisher(JointTrajectory, graph.TOPIC_SETPOINT,
                                                  STREAM_QOS)
        self.plan_pub = self.create_publisher(JointTrajectory, graph.TOPIC_PLAN,
                                              LATCHED_QOS)
        self.move_pub = self.create_publisher(String, graph.TOPIC_MOVE, LATCHED_QOS)
        self.state_pub = self.create_publisher(DiagnosticStatus, graph.TOPIC_STATE,
                                               STREAM_QOS)
        # The measurements are taken at each tick (one wake-up per servo period, not two).
        self.inbox = Inbox(self)
        self.measurements_in = self.inbox.subscribe(JointState, graph.TOPIC_JOINT_STATES,
                                                    STREAM_QOS)
        self.create_subscription(JointTrajectory, graph.TOPIC_GOAL, self._on_goal,
                                 STREAM_QOS)
        self.create_subscription(Float64MultiArray, graph.TOPIC_VELOCITY_COMMAND,
                                 self._on_velocity_command, STREAM_QOS)
        self.answers = LaterAnswers(self.inbox)
        self.answers.add(Trigger, graph.SERVICE_START_MOVE, self._on_start_move)
        self.answers.add(Trigger, graph.SERVICE_STOP, self._on_stop)
        self.answers.add(Trigger, graph.SERVICE_IDENTIFY, self._on_identify)
        self.diagnostics = Diagnostics(self, self.stats, self._status, HARDWARE_ID,
                                       self.rejections)
        self._ticks = 0
        self.timer = self.create_timer(1.0 / self.rate_hz, self._tick)
        self.create_timer(1.0 / STATE_RATE_HZ, self._publish_state)
        self.get_logger().info(
            f'setpoint stream at {self.rate_hz:g} Hz once joint_states arrive; hard limits '
            f'[{self._hard.min_position:g}, {self._hard.max_position:g}] m, '
            f'{self._hard.max_velocity:.3g} m/s, {self._hard.max_acceleration:.3g} m/s^2')

    def destroy_node(self):
        self.pool.close()
        self.inbox.destroy()
        return super().destroy_node()

    # -- parameters -----------------------------------------------------------------------
    def _validate(self, changed):
        """The schema's checks, and soft limits inside the hard ones."""
        result = check_parameters(parameters.SHAPER_NODE, changed)
        if result.successful and self._hard is not None and \
                any(p.name in LIMIT_PARAMETERS for p in changed):
            values = {name: self.get_parameter(name).value if self.has_parameter(name)
                      else None for name in LIMIT_PARAMETERS}
            values.update({p.name: p.value for p in changed if p.name in LIMIT_PARAMETERS})
            problem = self._outside_hard(values)
            if problem:
                return SetParametersResult(successful=False, reason=problem)
        return result

    def _outside_hard(self, values):
        hard = self._hard
        low, high = values['min_position_m'], values['max_position_m']
        if low is not None and low < hard.min_position:
            return (f'min_position_m {low:g} m is below the rig\'s stroke '
                    f'[{hard.min_position:g}, {hard.max_position:g}] m (a hard limit)')
        if high is not None and high > hard.max_position:
            return (f'max_position_m {high:g} m is beyond the rig\'s stroke '
                    f'[{hard.min_position:g}, {hard.max_position:g}] m (a hard limit)')
        if low is not None and high is not None and not low < high:
            return f'min_position_m ({low:g}) must be below max_position_m ({high:g})'
        speed = values['max_velocity_m_s']
        if speed and speed > hard.max_velocity:
            return (f'max_velocity_m_s {speed:g} m/s is beyond what the rig can do '
                    f'({hard.max_velocity:.4g} m/s at full spool, a hard limit)')
        acceleration = values['max_acceleration_m_s2']
        if acceleration and acceleration > hard.max_acceleration:
            return (f'max_acceleration_m_s2 {acceleration:g} m/s^2 is beyond what the rig can '
                    f'do ({hard.max_acceleration:.4g} m/s^2 at stall force, a hard limit)')
        return None

    def _values(self):
        values = {name: self.get_parameter(name).value for name in MOVE_PARAMETERS}
        if self.identified is not None and self.get_parameter('use_identified').value:
            values.update(omega_n_rad_s=self.identified.omega_n, period_s=0.0,
                          pendulum_mass_kg=0.0, pendulum_cg_distance_m=0.0,
                          pendulum_inertia_cg_kg_m2=0.0,
                          damping=self.identified.zeta_for_shaping)
        return values

    def _limits(self, values=None):
        """The soft limits (a speed of 0: the rig's; an acceleration of 0: not checked)."""
        values = values or self._values()
        return Limits(min_position=values['min_position_m'],
                      max_position=values['max_position_m'],
                      max_velocity=values['max_velocity_m_s'] or self._hard.max_velocity,
                      max_acceleration=values['max_acceleration_m_s2'] or None)

    @staticmethod
    def _omega(values):
        pendulum = (values['pendulum_mass_kg'], values['pendulum_cg_distance_m'],
                    values['pendulum_inertia_cg_kg_m2'])
        return swing_frequency(values['omega_n_rad_s'] or None, values['period_s'] or None,
                               pendulum if any(pendulum) else None)

    def _goal(self, values, target=None, duration=None, points=()):
        """A Goal with the current method, frequency and shaping parameters."""
        return Goal(values['method'], self._omega(values),
                    target=values['target_m'] if target is None else target,
                    duration=values['duration_s'] if duration is None else duration,
                    points=tuple(points), damping=values['damping'],
                    tolerance=values['ei_tolerance'], smoothing=values['smoothing_s'],
                    base=values['base_profile'],
                    y1=values['y1_m'] if values['method'] == 'ramp_custom' else None)

    # -- inputs ---------------------------------------------------------------------------
    def _now(self):
        return self._clock.now().nanoseconds * 1e-9

    def _take_measurement(self, msg, now):
        names = msg.name
        if 'link' not in names or 'swing' not in names:
            return self.rejections.reject('joint_states', f'joints {list(names)} lack link '
                                                          'and swing')
        if len(msg.position) != len(names):
            return self.rejections.reject('joint_states', 'positions do not match the joints')
        link = msg.position[names.index('link')]
        swing = msg.position[names.index('swing')]
        hard = self._hard
        if not (math.isfinite(link) and math.isfinite(swing)):
            return self.rejections.reject('joint_states', 'a position is not finite')
        margin = 0.1 * (hard.max_position - hard.min_position)
        if not hard.min_position - margin <= link <= hard.max_position + margin \
                or abs(swing) > math.pi:
            return self.rejections.reject('joint_states', 'a position is outside the sensor '
                                                          'range')
        if self.core.hold is None and self.core.active is None:
            self.measurements.reset()       # waiting: the first reading is the truth
        stamp = stamp_seconds(msg.header.stamp)
        if not self.measurements.accept(link, now, stamp)[0]:
            return self.rejections.reject('joint_states', 'link jumped farther than the rig '
                                                          'moves')
        self.core.on_measurement(stamp, link, swing, now)

    def _on_goal(self, msg):
        try:
            points = _goal_points(msg)
        except ValueError as error:
            return self._goal_refused(str(error), counted=True)
        values = self._values()
        last = points[-1]
        try:
            goal = self._goal(values, target=last.position, duration=last.time,
                              points=points if len(points) > 1 else ())
        except ValueError as error:
            return self._goal_refused(str(error))
        shaping = {k: v for k, v in values.items() if k not in ('target_m', 'duration_s')}
        description = {'parameters': shaping, 'source': 'goal', 'goal_points': len(points)}
        self.core.request_goal(goal, self._limits(values), self._goal_reply, self._now(),
                               description)

    def _goal_reply(self, success, message):
        self.last_goal = message if success else f'refused: {message}'
        if success:
            self.get_logger().info(f'goal: {message}')

    def _goal_refused(self, reason, counted=False):
        if counted:
            self.rejections.reject('joint_trajectory', reason)
        else:
            self.core.refusals += 1
            self.core.last_refusal = reason
            self.get_logger().warning(f'goal refused: {reason}')
        self.last_goal = f'refused: {reason}'

    def _on_velocity_command(self, msg):
        if len(msg.data) != 1:
            return self.rejections.reject('velocity_command', f'{len(msg.data)} values, '
                                                              'expected [v]')
        velocity = msg.data[0]
        if not math.isfinite(velocity) or abs(velocity) > 10.0 * self._hard.max_velocity:
            return self.rejections.reject('velocity_command', 'not a plausible velocity')
        values = self._values()
        limits = self._limits(values)
        limits = Limits(limits.min_position, limits.max_position, limits.max_velocity,
                        limits.max_acceleration or self._hard.max_acceleration)
        arguments = (self.get_parameter('velocity_shaper').value, self._omega(values), limits,
                     self.rate_hz, values['damping'], values['ei_tolerance'],
                     self.get_parameter('velocity_command_timeout_s').value)
        problem = self.core.on_velocity_command(velocity, self._now(), arguments)
        if problem:
            self.rejections.reject('velocity_command', problem)

    # -- services -------------------------------------------------------------------------
    def _on_start_move(self, request, answer):
        values = self._values()
        try:
            goal, limits = self._goal(values), self._limits(values)
        except ValueError as error:
            return self._refuse(answer, str(error))
        self.core.request_move(goal, limits, self._logged(answer), self._now(),
                               {'parameters': values})

    def _on_stop(self, request, answer):
        try:
            limits = self._limits()
        except ValueError as error:
            return self._refuse(answer, str(error))
        self.core.request_stop(limits, self._logged(answer), self._now())

    def _on_identify(self, request, answer):
        values = self._values()
        try:
            omega, limits = self._omega(values), self._limits(values)
        except ValueError as error:
            return self._refuse(answer, f'identification move refused: {error}')
        if self.core.hold is None:
            return self._refuse(answer, 'no measurement of the link yet')
        p = self.get_parameter
        settings = IdentifySettings(
            amplitude_deg=p('identification_amplitude_deg').value,
            record_s=p('identification_record_s').value,
            compensate_lag=p('identification_compensate_lag').value,
            cancel=CancelPolicy(
                threshold_deg=p('identification_cancel_threshold_deg').value,
                max_passes=p('identification_cancel_passes').value,
                record_periods=p('identification_cancel_record_periods').value))
        procedure = identification_procedure(omega, self.core.hold, limits, settings,
                                             self._on_estimate)
        self.core.request_procedure('an identification', procedure,
                                    self._identified(self._logged(answer)), self._now())

    def _on_estimate(self, estimate, canceller):
        self.last_identification = estimate
        self.last_cancel = canceller
        if estimate.trusted and canceller is not None:
            self.identified = estimate

    def _identified(self, answer):
        def reply(success, message):
            if success:
                keep = ('later moves use it' if self.get_parameter('use_identified').value
                        else 'kept, but later moves use the configured frequency '
                             '(use_identified false)')
                message = f'{message}; {keep}'
            answer(success, message)
        return reply

    def _refuse(self, answer, message):
        self.core.refusals += 1
        self.core.last_refusal = message
        self.get_logger().warning(f'refused: {message}')
        answer(False, message)

    def _logged(self, answer):
        def reply(success, message):
            if success:
                self.get_logger().info(message)
            answer(success, message)
        return reply

    # -- core events ----------------------------------------------------------------------
    def trajectory_started(self, active):
        prepared = active.prepared
        stamp_ns = int(active.start * 1e9)
        if prepared.message is not None:
            buffer = bytearray(prepared.message)
            buffer[4:12] = _stamp_bytes(stamp_ns)
            self.plan_pub.publish(bytes(buffer))
        self.move_pub.publish(String(data=json.dumps(active.move)))

    def trajectory_ended(self, active, reason):
        self.get_logger().info(f'move {active.move["move_id"]} ({active.plan.method}) '
                               f'{reason} at {self.core.hold if reason == "completed" else ""}'
                               .rstrip())

    def residual_measured(self, result):
        measured = result.get('measured')
        self.get_logger().info(
            f'move {result["move_id"]} left {result["swing_deg"]:.3f} deg of swing'
            + (f' ({100 * measured:.2f} % of an unshaped step)' if measured is not None
               else ''))

    def log(self, level, text):
        # one call site per severity: rclpy refuses a call site whose severity changes
        if level == 'error':
            self.get_logger().error(text)
        elif level == 'warn':
            self.get_logger().warning(text)
        else:
            self.get_logger().info(text)

    # -- the stream -----------------------------------------------------------------------
    def _tick(self):
        self.stats.tick(monotonic())
        now_ns = self._clock.now().nanoseconds
        now = now_ns * 1e-9
        for message, _ in self.measurements_in.take_all():
            self._take_measurement(message, now)
        setpoint = self.core.tick(now)
        if setpoint is not None:
            self.setpoint_pub.publish(self._setpoint.bytes_for(now_ns, setpoint))
        self._ticks += 1
        if self._ticks % REQUEST_POLL_TICKS == 0:
            self.answers.take()
        self.stats.done(monotonic())

    def _state_values(self):
        core = self.core
        values = {'state': core.state, 'moves': core.move_id,
                  'held_position_m': math.nan if core.hold is None else core.hold,
                  'refusals': core.refusals, 'last_refusal': core.last_refusal,
                  'faults': core.faults, 'last_fault': core.last_fault,
                  'last_goal': self.last_goal}
        progress = core.progress(self._now())
        if progress is not None:
            move = core.active.move
            values.update(move_id=progress[0], progress=progress[1], time_left_s=progress[2],
                          method=move['method'], target_m=move['target'],
                          planned_residual=move.get('residual_at_design', math.nan))
        if core.operator is not None:
            values.update(operator=core.operator.reason(),
                          operator_velocity_m_s=core.operator.velocity)
        residual = core.last_residual
        if residual is not None:
            values.update(residual_move_id=residual['move_id'],
                          measured_swing_deg=residual['swing_deg'],
                          measured_residual=math.nan if residual['measured'] is None
                          else residual['measured'],
                          planned_residual_of_measured=math.nan
                          if residual['planned'] is None else residual['planned'])
        return values

    def _publish_state(self):
        core = self.core
        level = OK
        if core.state == 'waiting' or core.last_fault:
            level = WARN
        self.state_pub.publish(make_status(
            self.get_fully_qualified_name(), level, core.state, HARDWARE_ID,
            self._state_values()))

    def _status(self):
        core = self.core
        values = self._state_values()
        level = OK
        message = core.state if not core.last_refusal else \
            f'{core.state}; last refusal: {core.last_refusal}'
        if core.state == 'waiting':
            level, message = WARN, 'waiting for joint_states: no setpoint published'
        if core.procedure is not None:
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
                level = WARN
        canceller = self.last_cancel
        if canceller is not None:
            values.update(identification_cancel_passes=canceller.passes,
                          identification_lag_s=canceller.lag)
            if canceller.left_deg is not None:
                values['identification_swing_left_deg'] = canceller.left_deg
        return level, message, values


def _stamp_bytes(stamp_ns):
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    return sec.to_bytes(4, 'little', signed=True) + nanosec.to_bytes(4, 'little')


def _goal_points(msg):
    """Waypoints of a JointTrajectory goal for joint ``link`` (ValueError: why not)."""
    names = list(msg.joint_names)
    if names != [graph.SETPOINT_JOINT]:
        raise ValueError(f'joint_names must be [{graph.SETPOINT_JOINT!r}], got {names}')
    if not msg.points:
        raise ValueError('a goal needs at least one point')
    if len(msg.points) > MAX_GOAL_POINTS:
        raise ValueError(f'{len(msg.points)} points: at most {MAX_GOAL_POINTS}')
    points = []
    for index, point in enumerate(msg.points):
        if len(point.positions) != 1:
            raise ValueError(f'point {index}: {len(point.positions)} positions for one joint')
        for field in ('velocities', 'accelerations'):
            if len(getattr(point, field)) not in (0, 1):
                raise ValueError(f'point {index}: {field} must be empty or one value')
        values = [point.positions[0], *point.velocities, *point.accelerations]
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f'point {index}: a value is not finite')
        time = point.time_from_start.sec + 1e-9 * point.time_from_start.nanosec
        points.append(Waypoint(time, point.positions[0],
                               point.velocities[0] if len(point.velocities) else None,
                               point.accelerations[0] if len(point.accelerations) else None))
    return points


def main(args=None):
    return runtime.run_node(ShaperNode, args=args)


if __name__ == '__main__':
    sys.exit(main())
