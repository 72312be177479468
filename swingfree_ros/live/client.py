"""An rclpy helper that drives the shaper and records the graph's topics.

Used by the ROS demo, the end-to-end tests and the benchmarks, so that they
set move parameters, start and stop moves and collect data in one way.  The
helper owns its own rclpy context and spins it in a background thread; the
caller's environment (ROS_DOMAIN_ID, the loopback profile of
swingfree_ros.ros_env) must be set before it is created.
"""
import json
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

# Re-exported: callers apply it to run_move() results (demo, ROS tests); ROS-free.
from swingfree_ros.metrics import recording_metrics  # noqa: F401
from swingfree_ros.nodes import common

SHAPER_NODE = '/shaper_node'
# Recorded fields per topic; every series also has 't' (s, header stamp or receipt time).
FIELDS = {
    'joint_states': ('link', 'swing'),
    'true_state': ('link', 'swing', 'link_velocity', 'swing_velocity'),
    'setpoint': ('position', 'velocity', 'acceleration'),
    'commands': ('u',),
}


def _stamp(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def _joint_values(msg, with_velocity):
    index = {name: i for i, name in enumerate(msg.name)}
    link, swing = index['link'], index['swing']
    values = [msg.position[link], msg.position[swing]]
    if with_velocity:
        values += [msg.velocity[link], msg.velocity[swing]]
    return values


def share_of_unshaped(figures: dict, unshaped: dict) -> float:
    """Residual swing of a move as a share of an unshaped move's of the same distance.

    A ratio of the fitted swing amplitudes: ``residual_relative`` is normalised with the
    shaper's model frequency, which is the wrong one before an identification.
    """
    return figures['residual_swing_deg'] / unshaped['residual_swing_deg']


def identify_and_replan(client, move: dict, distance: float, settle: float,
                        attempts: int = 2) -> dict:
    """The identification sequence on the live graph: ``move`` (shaper parameters without a target,
    e.g. ZV with a wrong period) over ``distance`` m from the held position, then
    /shaper/identify, then the same move again with use_identified true.

    An identification whose estimate the shaper does not trust (a recording disturbed,
    e.g. by a loop stall) changes nothing; it is repeated up to ``attempts`` times in all.

    Returns {'wrong': (move dict, figures), 'identify': (success, message) of the last call,
    'refused': messages of the untrusted attempts before it,
    'diagnostics': the shaper's /diagnostics values after the answer,
    'identified': (move dict, figures) or None if the identification was refused}.
    """
    out = {'wrong': _measured_move(client, move, distance, settle), 'refused': []}
    out['identify'] = client.identify()
    while not out['identify'][0] and 'not trusted' in out['identify'][1] \
            and len(out['refused']) + 1 < attempts:
        out['refused'].append(out['identify'][1])
        client.wait_until_idle(settle=0.5)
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
            raise ValueError(f'use_identified refused by {SHAPER_NODE}: {reason}')
        out['identified'] = _measured_move(client, move, distance, settle)
    return out


def _measured_move(client, move, distance, settle):
    """(move dict, recording_metrics) of ``move`` over ``distance`` from the held position."""
    done, recording = client.run_move({**move, 'target_m': client.target_for(distance)}, settle)
    return done, recording_metrics(done, recording)


class ShaperClient:
    """Move requests to /shaper_node and recordings of the graph's topics.

    ``record``: the topics (keys of FIELDS) subscribed to and stored while a recording
    runs (the setpoint is always subscribed); the latest message of each is kept.
    """

    def __init__(self, name: str = 'swingfree_client', record=tuple(FIELDS)):
        unknown = set(record) - set(FIELDS)
        if unknown:
            raise ValueError(f'record: unknown topics {sorted(unknown)}, allowed {list(FIELDS)}')
        self._context = Context()
        rclpy.init(context=self._context, args=[])
        self.node = Node(name, context=self._context)
        self._lock = threading.Lock()
        self._record = set(record)
        self._buffers = None
        self.latest = {}
        self.moves = []
        self.diagnostics = {}     # node name -> {'level', 'message', **values}
        node = self.node
        streams = {
            'joint_states': (JointState, common.TOPIC_JOINT_STATES, self._on_joint_states),
            'true_state': (JointState, common.TOPIC_TRUE_STATE, self._on_true_state),
            'setpoint': (JointTrajectory, common.TOPIC_SETPOINT, self._on_setpoint),
            'commands': (Float64MultiArray, common.TOPIC_COMMANDS, self._on_commands),
        }
        # Each servo-rate subscription costs this process ~10 % of a core: only the
        # recorded ones, plus the setpoint (start position, end of a move).
        self.subscribed = self._record | {'setpoint'}
        for topic in self.subscribed:
            message_type, name, callback = streams[topic]
            node.create_subscription(message_type, name, callback, common.STREAM_QOS)
        node.create_subscription(String, common.TOPIC_MOVE, self._on_move, common.LATCHED_QOS)
        node.create_subscription(DiagnosticArray, common.TOPIC_DIAGNOSTICS,
                                 self._on_diagnostics, common.DIAGNOSTICS_QOS)
        self._parameters = AsyncParameterClient(node, SHAPER_NODE)
        self._triggers = {'start_move': node.create_client(Trigger, common.SERVICE_START_MOVE),
                          'stop': node.create_client(Trigger, common.SERVICE_STOP),
                          'identify': node.create_client(Trigger, common.SERVICE_IDENTIFY)}
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        try:
            self._executor.spin()
        except ExternalShutdownException:
            pass

    # -- subscriptions -------------------------------------------------------------------
    def _store(self, topic, t, values):
        with self._lock:
            self.latest[topic] = (t, *values)
            if self._buffers is not None and topic in self._record:
                self._buffers[topic].append((t, *values))

    def _on_joint_states(self, msg):
        self._store('joint_states', _stamp(msg), _joint_values(msg, False))

    def _on_true_state(self, msg):
        self._store('true_state', _stamp(msg), _joint_values(msg, True))

    def _on_setpoint(self, msg):
        point = msg.points[0]
        self._store('setpoint', _stamp(msg),
                    (point.positions[0], point.velocities[0], point.accelerations[0]))

    def _on_commands(self, msg):
        self._store('commands', self.now(), (msg.data[0],))

    def _on_move(self, msg):
        move = json.loads(msg.data)
        with self._lock:
            if not self.moves or self.moves[-1]['move_id'] != move['move_id']:
                self.moves.append(move)

    def _on_diagnostics(self, msg):
        for status in msg.status:
            values = common.parse_diagnostic_values(status)
            with self._lock:
                self.diagnostics[status.name] = {'level': ord(status.level),
                                                 'message': status.message, **values}

    def health(self) -> dict:
        """Counters that tell an overloaded machine (from /diagnostics, 1 Hz): wall time
        the simulated axis dropped and trips of the controller's watchdog, so far."""
        with self._lock:
            sim = self.diagnostics.get('/axis_sim_node', {})
            controller = self.diagnostics.get('/controller_node', {})
        return {'sim_dropped_s': float(sim.get('dropped_time_s', 0.0)),
                'watchdog_trips': int(controller.get('watchdog_trips', 0))}

    def shaper_status(self) -> dict:
        """The latest /diagnostics values of shaper_node (empty before the first)."""
        with self._lock:
            return dict(self.diagnostics.get(SHAPER_NODE, {}))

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
        ones) flow and, with ``controller``, the controller reports (diagnostics, 1 Hz) its
        loop closed and its output fully ramped in, so a move started now is tracked."""
        topics = self.subscribed if topics is None else set(topics)
        if not topics <= self.subscribed:
            raise ValueError(f'topics {sorted(topics - self.subscribed)} are not subscribed')
        deadline = time.monotonic() + timeout

        def left():
            return max(0.0, deadline - time.monotonic())
        for client in self._triggers.values():
            if not client.wait_for_service(timeout_sec=left()):
                raise TimeoutError(f'service {client.srv_name} not available')
        if not self._parameters.wait_for_services(left()):
            raise TimeoutError(f'parameter services of {SHAPER_NODE} not available')
        self.wait_for(lambda: set(topics) <= set(self.latest), left(), ', '.join(topics))
        if controller:
            self.wait_for(self._controller_ready, left(), 'controller_node tracking')

    def _controller_ready(self):
        with self._lock:
            status = self.diagnostics.get('/controller_node', {})
        return status.get('watchdog_active') is False and status.get('output_ramp', 0) >= 1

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

    def _trigger(self, name, timeout):
        future = self._triggers[name].call_async(Trigger.Request())
        response = self._result(future, timeout, self._triggers[name].srv_name)
        return response.success, response.message

    def start_move(self, timeout: float = 5.0):
        """Call /shaper/start_move; returns (success, message) and, on success, the move dict."""
        known = len(self.moves)
        success, message = self._trigger('start_move', timeout)
        move = self._wait_new_move(known, timeout) if success else None
        return success, message, move

    def stop(self, timeout: float = 5.0):
        """Call /shaper/stop; returns (success, message) and the stop's move dict, if any.

        A stop while nothing moves only keeps the shaper holding: no move dict then.
        """
        known = len(self.moves)
        moving = not self._ended()
        success, message = self._trigger('stop', timeout)
        move = None
        if success and moving:
            try:
                move = self._wait_new_move(known, timeout)
            except TimeoutError:
                pass        # the move ended just before the call: nothing to stop
        return success, message, move

    def identify(self, timeout: float = 30.0):
        """Call /shaper/identify; returns (success, message), the message with ωn ± σ and
        ζ ± σ.  It answers after the identification move and the free-swing recording."""
        return self._trigger('identify', timeout)

    def target_for(self, distance: float, timeout: float = 5.0) -> float:
        """A target ``distance`` m from the held position: up if the stroke
        (max_position_m) allows, else down."""
        self.wait_for(lambda: 'setpoint' in self.latest, timeout, 'the setpoint stream')
        with self._lock:
            start = self.latest['setpoint'][1]
        top = self.get_parameters(['max_position_m'], timeout)['max_position_m']
        return start + distance if start + distance <= top else start - distance

    def _wait_new_move(self, known, timeout):
        self.wait_for(lambda: len(self.moves) > known, timeout, f'the move on {common.TOPIC_MOVE}')
        with self._lock:
            return self.moves[-1]

    def _ended(self, settle=0.0):
        """True once the setpoint stream is past the latest move's end (plus settle s)."""
        with self._lock:
            if not self.moves:
                return True
            if 'setpoint' not in self.latest:
                return False
            move = self.moves[-1]
            stamp = self.latest['setpoint'][0]
        return stamp >= move['start_time'] + move['duration'] + settle

    def wait_until_idle(self, settle: float = 0.0, timeout: float = 60.0) -> None:
        """Block until the latest move (or stop) has ended on the setpoint stream, plus settle s.

        A stop published while waiting supersedes the move being waited for.
        """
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

    def run_move(self, parameters: dict, settle: float, timeout: float = 60.0):
        """Set ``parameters``, start a move, record it until ``settle`` s after its end.

        Returns (move dict from /shaper/move, recording); raises ValueError with
        the node's reason if the parameters or the move are refused.
        """
        ok, reason = self.set_parameters(parameters)
        if not ok:
            raise ValueError(f'parameters refused by {SHAPER_NODE}: {reason}')
        self.start_recording()
        success, message, move = self.start_move()
        if not success:
            self.take_recording()
            raise ValueError(f'move refused by {SHAPER_NODE}: {message}')
        self.wait_until_idle(settle=settle, timeout=timeout)
        return move, self.take_recording()

    def close(self) -> None:
        """Stop spinning and release the node and the context."""
        self._executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self._context)
        self._thread.join(timeout=5.0)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
