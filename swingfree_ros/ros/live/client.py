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

"""An rclpy helper that drives one rig's shaper and records the graph's topics.

Used by the ROS demo, the end-to-end tests and the benchmarks, so that they
set move parameters, send goals and operator commands, start and stop moves and
collect data in one way.  The helper owns its own rclpy context and spins it in a
background thread; the caller's environment (ROS_DOMAIN_ID, the loopback profile
of swingfree_ros.ros.environment) must be set before it is created.  ``namespace`` picks
the rig (swingfree_ros.foundation.graph: every name is relative to it).

Every callback checks what it is given: a malformed message on a topic the client
watches is counted in ``rejected`` and never stops its spin thread.
"""
import collections
import json
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from rclpy.task import Future
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from swingfree_ros.foundation import graph
# Re-exported: callers apply it to run_move() results (demo, ROS tests); ROS-free.
from swingfree_ros.estimation.metrics import recorded_motion, recording_metrics  # noqa: F401
from swingfree_ros.ros.nodes.diagnostics import parse_diagnostic_values
from swingfree_ros.ros.nodes.qos import DIAGNOSTICS_QOS, LATCHED_QOS, SERVICE_QOS, STREAM_QOS

# Recorded fields per topic; every series also has 't' (s, header stamp or receipt time).
FIELDS = {
    'joint_states': ('link', 'swing'),
    'true_state': ('link', 'swing', 'link_velocity', 'swing_velocity', 'spool'),
    'setpoint': ('position', 'velocity', 'acceleration'),
    'valve_command': ('u',),
}
_SPIN_SLICE_S = 3600.0


def _stamp(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def _joint_values(msg, with_velocity, extra=()):
    """(link, swing[, their velocities], positions of the ``extra`` joints) of a JointState,
    or None if it lacks them."""
    names = list(msg.name)
    if not {'link', 'swing', *extra} <= set(names) or len(msg.position) != len(names):
        return None
    link, swing = names.index('link'), names.index('swing')
    values = [msg.position[link], msg.position[swing]]
    if with_velocity:
        if len(msg.velocity) != len(names):
            return None
        values += [msg.velocity[link], msg.velocity[swing]]
    return values + [msg.position[names.index(joint)] for joint in extra]


def share_of_unshaped(figures: dict, unshaped: dict) -> float:
    """Residual swing of a move as a share of an unshaped move's of the same distance.

    A ratio of the fitted swing amplitudes: ``residual_relative`` is normalised with the
    shaper's model frequency, which is the wrong one before an identification.
    """
    return figures['residual_swing_deg'] / unshaped['residual_swing_deg']


def identify_and_replan(client, move: dict, distance: float, settle: float) -> dict:
    """The identification sequence on the live graph: ``move`` (shaper parameters without a
    target, e.g. ZV with a wrong period) over ``distance`` m from the held position, then
    the shaper's identify service, then the same move again with use_identified true.

    Returns {'wrong': (move dict, figures), 'identify': (success, message),
    'diagnostics': the shaper's /diagnostics values after the answer,
    'identified': (move dict, figures) or None if the identification was refused}.
    """
    out = {'wrong': _measured_move(client, move, distance, settle)}
    out['identify'] = client.identify()
    try:            # diagnostics come at 1 Hz; a refused identification publishes none
        client.wait_for(lambda: 'identified_omega_n_rad_s' in client.shaper_status(), 5.0,
                        'the identification on /diagnostics')
    except TimeoutError:
        pass
    out['diagnostics'] = client.shaper_status()
    out['identified'] = None
    if out['identify'][0]:
        client.wait_until_idle(settle=0.5)      # the swing-cancelling move
        ok, reason = client.set_parameters({'use_identified': True})
        if not ok:
            raise ValueError(f'use_identified refused by {client.shaper}: {reason}')
        out['identified'] = _measured_move(client, move, distance, settle)
    return out


def _measured_move(client, move, distance, settle):
    """(move dict, recording_metrics) of ``move`` over ``distance`` from the held position."""
    done, recording = client.run_move({**move, 'target_m': client.target_for(distance)}, settle)
    return done, recording_metrics(done, recording)


class ShaperClient:
    """Move requests to one rig's shaper and recordings of its topics.

    ``record``: the topics (keys of FIELDS) subscribed to and stored while a recording
    runs (the setpoint is always subscribed); the latest message of each is kept.
    """

    def __init__(self, name: str = 'swingfree_client', record=tuple(FIELDS), namespace='/'):
        unknown = set(record) - set(FIELDS)
        if unknown:
            raise ValueError(f'record: unknown topics {sorted(unknown)}, allowed {list(FIELDS)}')
        self.namespace = graph.normalize_namespace(namespace)
        self.shaper = graph.resolve(graph.SHAPER_NODE, self.namespace)
        self.controller = graph.resolve(graph.CONTROLLER_NODE, self.namespace)
        self.axis = graph.resolve(graph.AXIS_SIM_NODE, self.namespace)
        self._context = Context()
        rclpy.init(context=self._context, args=[],
                   signal_handler_options=rclpy.SignalHandlerOptions.NO)
        self.node = Node(name, context=self._context)
        self._lock = threading.Lock()
        self._record = set(record)
        self._buffers = None
        self.latest = {}
        self.moves = []
        self.state = {}           # the shaper's ~/state values (with 'level', 'message')
        self.diagnostics = {}     # this rig's node name -> {'level', 'message', 'received', ...}
        self.rejected = collections.Counter()
        topics = graph.recorded_topics(self.namespace)
        node = self.node
        streams = {
            'joint_states': (JointState, self._on_joint_states),
            'true_state': (JointState, self._on_true_state),
            'setpoint': (JointTrajectory, self._on_setpoint),
            'valve_command': (Float64MultiArray, self._on_valve_command),
        }
        # Each servo-rate subscription costs this process CPU: only the recorded ones,
        # plus the setpoint (start position, end of a move).
        self.subscribed = self._record | {'setpoint'}
        for topic in self.subscribed:
            message_type, callback = streams[topic]
            node.create_subscription(message_type, topics[topic][0], callback,
                                     STREAM_QOS)
        node.create_subscription(String, topics['move'][0], self._on_move, LATCHED_QOS)
        node.create_subscription(DiagnosticStatus, topics['state'][0], self._on_state,
                                 STREAM_QOS)
        node.create_subscription(DiagnosticArray, graph.TOPIC_DIAGNOSTICS,
                                 self._on_diagnostics, DIAGNOSTICS_QOS)
        self._goal_pub = node.create_publisher(
            JointTrajectory, graph.resolve(graph.TOPIC_GOAL, self.namespace, graph.SHAPER_NODE),
            STREAM_QOS)
        self._velocity_pub = node.create_publisher(
            Float64MultiArray,
            graph.resolve(graph.TOPIC_VELOCITY_COMMAND, self.namespace, graph.SHAPER_NODE),
            STREAM_QOS)
        self._parameters = AsyncParameterClient(node, self.shaper)
        self._triggers = {
            name: node.create_client(Trigger, graph.resolve(service, self.namespace, owner),
                                     qos_profile=SERVICE_QOS)
            for name, service, owner in (
                ('start_move', graph.SERVICE_START_MOVE, graph.SHAPER_NODE),
                ('stop', graph.SERVICE_STOP, graph.SHAPER_NODE),
                ('identify', graph.SERVICE_IDENTIFY, graph.SHAPER_NODE),
                ('reset', graph.SERVICE_RESET, graph.AXIS_SIM_NODE))}
        self._enable = node.create_client(
            SetBool, graph.resolve(graph.SERVICE_ENABLE, self.namespace, graph.CONTROLLER_NODE),
            qos_profile=SERVICE_QOS)
        self._executor = EventsExecutor(context=self._context)
        self._executor.add_node(node)
        self._stop = Future()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        try:
            while not self._stop.done() and self._context.ok():
                self._executor.spin_until_future_complete(self._stop, timeout_sec=_SPIN_SLICE_S)
        except ExternalShutdownException:
            pass

    # -- subscriptions -------------------------------------------------------------------
    def _store(self, topic, t, values):
        if values is None or not all(np.isfinite(values)) or not np.isfinite(t):
            self.rejected[topic] += 1
            return
        with self._lock:
            self.latest[topic] = (t, *values)
            if self._buffers is not None and topic in self._record:
                self._buffers[topic].append((t, *values))

    def _on_joint_states(self, msg):
        self._store('joint_states', _stamp(msg), _joint_values(msg, False))

    def _on_true_state(self, msg):
        self._store('true_state', _stamp(msg), _joint_values(msg, True, ('spool',)))

    def _on_setpoint(self, msg):
        if not msg.points or list(msg.joint_names) != [graph.SETPOINT_JOINT]:
            self.rejected['setpoint'] += 1
            return
        point = msg.points[0]
        if not (len(point.positions) == len(point.velocities) == len(point.accelerations) == 1):
            self.rejected['setpoint'] += 1
            return
        self._store('setpoint', _stamp(msg),
                    (point.positions[0], point.velocities[0], point.accelerations[0]))

    def _on_valve_command(self, msg):
        self._store('valve_command', self.now(), tuple(msg.data[:1]) if len(msg.data) == 1
                    else None)

    def _on_move(self, msg):
        try:
            move = json.loads(msg.data)
            move_id = move['move_id']
        except (ValueError, TypeError, KeyError):
            self.rejected['move'] += 1
            return
        with self._lock:
            if not self.moves or self.moves[-1]['move_id'] != move_id:
                self.moves.append(move)

    def _on_state(self, msg):
        values = parse_diagnostic_values(msg)
        with self._lock:
            self.state = {'level': ord(msg.level), 'message': msg.message,
                          'received': time.monotonic(), **values}

    def _on_diagnostics(self, msg):
        for status in msg.status:
            if status.name not in (self.shaper, self.controller, self.axis) and \
                    not status.name.startswith(self.namespace.rstrip('/') + '/'):
                continue
            values = parse_diagnostic_values(status)
            with self._lock:
                self.diagnostics[status.name] = {'level': ord(status.level),
                                                 'message': status.message,
                                                 'received': time.monotonic(), **values}

    def health(self) -> dict:
        """Counters that tell an overloaded machine (from /diagnostics, 1 Hz): model time
        the simulated axis paused and trips of the controller's watchdog, so far."""
        with self._lock:
            sim = self.diagnostics.get(self.axis, {})
            controller = self.diagnostics.get(self.controller, {})
        return {'sim_dropped_s': float(sim.get('dropped_time_s', 0.0)),
                'watchdog_trips': int(controller.get('watchdog_trips', 0))}

    def shaper_status(self) -> dict:
        """The latest /diagnostics values of the shaper (empty before the first)."""
        return self.node_status(self.shaper)

    def node_status(self, node: str) -> dict:
        """The latest /diagnostics values of one of the rig's nodes by full name (e.g.
        ``self.axis``), with 'level', 'message' and 'received' (time.monotonic() s)."""
        with self._lock:
            return dict(self.diagnostics.get(node, {}))

    def shaper_state(self) -> dict:
        """The latest values of the shaper's ~/state (empty before the first)."""
        with self._lock:
            return dict(self.state)

    # -- time and waiting ----------------------------------------------------------------
    def now(self) -> float:
        """The client node's clock in seconds (the clock the nodes stamp with)."""
        return self.node.get_clock().now().nanoseconds * 1e-9

    def wait_for(self, condition, timeout, what):
        """Poll ``condition()`` (the spin thread updates state); TimeoutError names ``what``."""
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > deadline:
                raise TimeoutError(f'timed out after {timeout:.1f} s waiting for {what}')
            time.sleep(0.01)

    def wait_for_graph(self, timeout: float = 30.0, topics=None, controller=True) -> None:
        """Block until the shaper's services answer, ``topics`` (default: the subscribed
        ones) flow and, with ``controller``, the controller reports (diagnostics, 1 Hz) that
        it tracks the setpoint with its output fully ramped in, so a move started now is
        tracked."""
        topics = self.subscribed if topics is None else set(topics)
        if not topics <= self.subscribed:
            raise ValueError(f'topics {sorted(topics - self.subscribed)} are not subscribed')
        deadline = time.monotonic() + timeout

        def left():
            return max(0.0, deadline - time.monotonic())
        for name in ('start_move', 'stop', 'identify'):
            client = self._triggers[name]
            if not client.wait_for_service(timeout_sec=left()):
                raise TimeoutError(f'service {client.srv_name} not available')
        if not self._parameters.wait_for_services(left()):
            raise TimeoutError(f'parameter services of {self.shaper} not available')
        self.wait_for(lambda: set(topics) <= set(self.latest), left(), ', '.join(topics))
        self.wait_for(lambda: self.shaper_state().get('state') not in (None, 'waiting'),
                      left(), f'{self.shaper} holding a position')
        if controller:
            self.wait_for(self._controller_ready, left(), f'{self.controller} tracking')

    def _controller_ready(self):
        with self._lock:
            status = self.diagnostics.get(self.controller, {})
        return status.get('watchdog_active') is False and status.get('output_ramp', 0) >= 1 \
            and status.get('mode') == 'tracking'

    def _result(self, future, timeout, what):
        self.wait_for(future.done, timeout, what)
        return future.result()

    # -- parameters and services ---------------------------------------------------------
    def set_parameters(self, values: dict, timeout: float = 5.0):
        """Set shaper parameters atomically; returns (successful, reason).

        The ROS type follows the Python type (float -> double, int -> integer),
        so a wrong type is refused by the node exactly as ``ros2 param set`` would be.
        """
        future = self._parameters.set_parameters_atomically(
            [Parameter(name, value=value) for name, value in values.items()])
        result = self._result(future, timeout, 'set_parameters_atomically').result
        return result.successful, result.reason

    def get_parameters(self, names, timeout: float = 5.0) -> dict:
        """Current values of shaper parameters by name."""
        future = self._parameters.get_parameters(list(names))
        response = self._result(future, timeout, 'get_parameters')
        return {name: parameter_value_to_python(value)
                for name, value in zip(names, response.values)}

    def describe_parameters(self, names, timeout: float = 5.0) -> dict:
        """rcl_interfaces ParameterDescriptor of shaper parameters by name."""
        future = self._parameters.describe_parameters(list(names))
        response = self._result(future, timeout, 'describe_parameters')
        return {d.name: d for d in response.descriptors}

    def call_async(self, service: str):
        """Call a Trigger service ('start_move', 'stop', 'identify' of the shaper, 'reset'
        of the simulated axis) without waiting; returns the rclpy Future of its response."""
        if service not in self._triggers:
            raise ValueError(f'service {service!r}: one of {sorted(self._triggers)}')
        return self._triggers[service].call_async(Trigger.Request())

    def _trigger(self, name, timeout):
        # a request sent before the server is discovered (a node just restarted) is lost
        client = self._triggers[name]
        if not client.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f'service {client.srv_name} not available')
        response = self._result(self.call_async(name), timeout, client.srv_name)
        return response.success, response.message

    def start_move(self, timeout: float = 10.0):
        """Call the shaper's start_move; returns (success, message) and, on success, the move
        dict.  It answers once the move is planned (a time-optimal plan takes a second)."""
        known = len(self.moves)
        success, message = self._trigger('start_move', timeout)
        move = self._wait_new_move(known, timeout) if success else None
        return success, message, move

    def stop(self, timeout: float = 5.0):
        """Call the shaper's stop; returns (success, message) and the stop's move dict, if any.

        A stop while nothing moves only keeps the shaper holding: no move dict then.
        """
        known = len(self.moves)
        moving = not self._ended()
        success, message = self._trigger('stop', timeout)
        move = None
        if success and moving and 'stopping' in message:
            move = self._wait_new_move(known, timeout)
        return success, message, move

    def identify(self, timeout: float = 60.0):
        """Call the shaper's identify; returns (success, message), the message with ωn ± σ
        and ζ ± σ.  It answers after the identification move, the free-swing recording and
        the swing-cancelling passes."""
        return self._trigger('identify', timeout)

    def reset_axis(self, timeout: float = 5.0):
        """Call the simulated axis's reset (load at rest); returns (success, message)."""
        return self._trigger('reset', timeout)

    def enable(self, on: bool, timeout: float = 5.0):
        """Ramp the controller's output in (True) or out; returns (success, message)."""
        future = self._enable.call_async(SetBool.Request(data=bool(on)))
        response = self._result(future, timeout, self._enable.srv_name)
        return response.success, response.message

    def send_goal(self, points):
        """Publish a goal on the shaper's ~/joint_trajectory: ``points`` are (time s,
        position m[, velocity m/s]) from now; the last point is the target."""
        message = JointTrajectory(joint_names=[graph.SETPOINT_JOINT])
        for point in points:
            time_s, position, *velocity = point
            message.points.append(JointTrajectoryPoint(
                positions=[float(position)], velocities=[float(v) for v in velocity],
                time_from_start=Duration(seconds=float(time_s)).to_msg()))
        self._goal_pub.publish(message)

    def send_velocity(self, velocity):
        """Publish one operator command (m/s) on the shaper's ~/velocity_command."""
        self._velocity_pub.publish(Float64MultiArray(data=[float(velocity)]))

    def _wait_subscribed(self, publisher, timeout):
        self.wait_for(lambda: publisher.get_subscription_count() > 0, timeout,
                      f'{self.shaper} subscribing to {publisher.topic_name}')

    def send_goal_and_wait(self, points, timeout: float = 10.0) -> dict:
        """Send a goal (as :meth:`send_goal`) and wait for the shaper's answer.

        Returns the description of the first trajectory it starts (the goal's, or the
        stop of the move the goal replaces: the goal's own follows it); ValueError with
        the reason the shaper gives on ~/state (``last_goal``) if it refuses the goal.
        """
        self._wait_subscribed(self._goal_pub, timeout)
        with self._lock:
            known, refusals = len(self.moves), self.state.get('refusals', 0)

        def answered():
            with self._lock:
                return len(self.moves) > known or self.state.get('refusals', 0) > refusals
        self.send_goal(points)
        self.wait_for(answered, timeout, f'the answer to a goal on {self._goal_pub.topic_name}')
        with self._lock:
            if len(self.moves) > known:
                return self.moves[known]
            reason = self.state.get('last_goal', '')
        raise ValueError(f'goal refused by {self.shaper}: {reason}')

    def run_goal(self, points, settle: float, timeout: float = 60.0):
        """Send a goal, record until ``settle`` s after it ends; (move dict, recording).

        ValueError with the shaper's reason if the goal is refused.  ``timeout`` bounds the
        wait for the answer (the first plan waits for the planning workers to start) and
        then for the end of the motion.
        """
        self.start_recording()
        try:
            move = self.send_goal_and_wait(points, timeout)
        except ValueError:
            self.take_recording()
            raise
        self.wait_until_idle(settle=settle, timeout=timeout)
        return move, self.take_recording()

    def drive(self, phases, period: float = 0.05, timeout: float = 60.0) -> None:
        """A scripted operator: hold each ``(seconds, velocity m/s)`` of ``phases`` in turn,
        publishing it on the shaper's ~/velocity_command every ``period`` s (a teleop
        stream), then fall silent and wait until the shaper is idle again: after the
        release (a last velocity of 0), else after the deadman stop.

        ValueError with the shaper's reason (its /diagnostics) if it never took the
        commands (e.g. a move was running).
        """
        self._wait_subscribed(self._velocity_pub, 5.0)
        ends = np.cumsum([float(seconds) for seconds, _ in phases])
        start, ticks, taken = time.monotonic(), 0, False
        while ticks * period < ends[-1]:
            delay = start + ticks * period - time.monotonic()
            if delay > 0.0:
                time.sleep(delay)
            phase = int(np.searchsorted(ends, ticks * period, side='right'))
            self.send_velocity(phases[phase][1])
            taken = taken or self.shaper_state().get('state') == 'operating'
            ticks += 1
        if not taken:
            try:
                self.wait_for(lambda: self.shaper_state().get('state') == 'operating', 0.5,
                              'operator commands taken')
            except TimeoutError:
                reason = self.shaper_status().get('last_rejection', 'no reason given')
                raise ValueError(f'operator commands not taken by {self.shaper}: '
                                 f'{reason}') from None
        self.wait_for(lambda: self.shaper_state().get('state') == 'idle', timeout,
                      f'{self.shaper} at rest after the operator commands')

    def run_operator(self, phases, settle: float, omega_n: float, period: float = 0.05,
                     timeout: float = 60.0):
        """:meth:`drive`, recorded until ``settle`` s after the motion ends; (a description
        of the motion as recorded, ``metrics.recorded_motion``, recording).

        The settle time is counted on the recorded streams' stamps, not on this process's
        clock: a client that falls behind its subscriptions still records all of it.
        """
        self.start_recording()
        try:
            self.drive(phases, period, timeout)
        except ValueError:
            self.take_recording()
            raise
        streams = self._record & {'setpoint', 'joint_states'}
        with self._lock:
            until = self.latest['setpoint'][0] + settle

        def recorded():
            with self._lock:
                return all(self.latest[topic][0] >= until for topic in streams)
        self.wait_for(recorded, settle + timeout, f'{settle:g} s of the streams after the '
                                                  'motion')
        recording = self.take_recording()
        return recorded_motion(recording, omega_n), recording

    def target_for(self, distance: float, timeout: float = 5.0) -> float:
        """A target ``distance`` m from the held position: up if the stroke
        (max_position_m) allows, else down."""
        self.wait_for(lambda: 'setpoint' in self.latest, timeout, 'the setpoint stream')
        with self._lock:
            start = self.latest['setpoint'][1]
        top = self.get_parameters(['max_position_m'], timeout)['max_position_m']
        return start + distance if start + distance <= top else start - distance

    def _wait_new_move(self, known, timeout):
        self.wait_for(lambda: len(self.moves) > known, timeout, f'the move on {self.shaper}/move')
        with self._lock:
            return self.moves[-1]

    def _ended(self, settle=0.0):
        """True once the shaper is idle and the setpoint stream is past the latest move's end
        (plus settle s)."""
        with self._lock:
            if not self.moves:
                return True
            if 'setpoint' not in self.latest:
                return False
            move = self.moves[-1]
            stamp = self.latest['setpoint'][0]
            idle = self.state.get('state') in ('idle', 'waiting')
        return idle and stamp >= move['start_time'] + move['duration'] + settle

    def wait_until_idle(self, settle: float = 0.0, timeout: float = 60.0) -> None:
        """Block until the shaper is idle and the latest move (a stop, the goal after it) has
        ended on the setpoint stream, plus settle s."""
        self.wait_for(lambda: self._ended(settle), timeout, 'the end of the move')

    # -- recording -----------------------------------------------------------------------
    def start_recording(self) -> None:
        """Start (or restart) storing the recorded topics."""
        with self._lock:
            self._buffers = {topic: [] for topic in self._record}

    def take_recording(self) -> dict:
        """Stop recording; topic -> {'t': array, field: array, ...} (seconds, SI units)."""
        with self._lock:
            buffers, self._buffers = self._buffers or {}, None
        out = {}
        for topic, rows in buffers.items():
            data = np.asarray(rows, dtype=float).reshape(-1, 1 + len(FIELDS[topic]))
            out[topic] = {'t': data[:, 0]}
            out[topic].update({field: data[:, i + 1] for i, field in enumerate(FIELDS[topic])})
        return out

    def start_recorded_move(self, parameters: dict, timeout: float = 60.0):
        """Set ``parameters``, start recording and a move; returns the shaper's ~/move dict.

        Raises ValueError with the node's reason if the parameters or the move are
        refused (the recording is then dropped).  ``timeout`` bounds the wait for the
        answer (the first plan waits for the planning workers to start, seconds on a
        loaded computer).
        """
        ok, reason = self.set_parameters(parameters)
        if not ok:
            raise ValueError(f'parameters refused by {self.shaper}: {reason}')
        self.start_recording()
        success, message, move = self.start_move(timeout=timeout)
        if not success:
            self.take_recording()
            raise ValueError(f'move refused by {self.shaper}: {message}')
        return move

    def run_move(self, parameters: dict, settle: float, timeout: float = 60.0):
        """:meth:`start_recorded_move`, recorded until ``settle`` s after the move's end.

        Returns (move dict, recording); ``timeout`` also bounds the wait for the end.
        """
        move = self.start_recorded_move(parameters, timeout)
        self.wait_until_idle(settle=settle, timeout=timeout)
        return move, self.take_recording()

    def close(self) -> None:
        """Stop spinning and release the node and the context."""
        if not self._stop.done():
            self._stop.set_result(True)
        self._thread.join(timeout=5.0)
        self._executor.shutdown(timeout_sec=5.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self._context)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
