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

"""What every swingfree node shares: QoS, parameter descriptors, the 1 Hz diagnostics,
counted rejection of bad messages, the inbox (polled subscriptions, answers that come
later than their request), and the run/shutdown idiom on rclpy's EventsExecutor.

QoS follows docs/ros.md: reliable everywhere (whatever reaches a bag must be
reliable, and a best-effort publisher never meets a reliable subscriber); the plan
and the move description are transient-local depth 1, so a recorder or tool that
starts late still gets the current move.
"""
import collections
import faulthandler
import os
import signal
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, \
    SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future

from swingfree_ros.foundation import graph, scheduling
from swingfree_ros.foundation.params import ParameterError
from swingfree_ros.foundation.signals import STACK_DUMP_SIGNAL, STOP_SIGNALS
from swingfree_ros.foundation.timing import LoopStats


STREAM_QOS = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
LATCHED_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
DIAGNOSTICS_QOS = STREAM_QOS
#: services (both ends): ROS's default keeps the last 10 requests and responses, so a
#: burst of more calls loses some of them unanswered; this depth keeps every call of a
#: burst until it is taken (requests) or read (responses).
SERVICE_QUEUE_DEPTH = 100
SERVICE_QOS = QoSProfile(depth=SERVICE_QUEUE_DEPTH, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR

#: No QoS-event handlers on polled subscriptions (waitables nobody needs).
NO_EVENTS = SubscriptionEventCallbacks(use_default_callbacks=False)

#: EventsExecutor.spin() without a timeout never dispatches in rclpy 7.1 (measured); the
#: spin loop therefore waits in long finite slices.
_SPIN_SLICE_S = 3600.0
#: the longest a stop signal waits for its handler to run (see run_node).
_SIGNAL_CHECK_S = 0.1


#: an unbounded end of a declared range: rclpy accepts a value equal to a range end, so an
#: infinite end would let inf through; the largest finite numbers do not.
_FLOAT_END = sys.float_info.max
_INT_END = 2 ** 63 - 1


def parameter_descriptor(param) -> ParameterDescriptor:
    """The rclpy descriptor of a schema parameter (swingfree_ros.foundation.params.Param).

    Numeric ranges become FloatingPointRange/IntegerRange (rclpy enforces them, open
    ends included as closed: :func:`check_parameters` refuses the end itself); choices
    are listed in the description and ``additional_constraints``.
    """
    description = param.description + (f' [{param.unit}]' if param.unit else '')
    if param.choices:
        description += f' One of: {", ".join(param.choices)}.'
    descriptor = ParameterDescriptor(description=description, read_only=param.read_only,
                                     additional_constraints=', '.join(param.choices or ()))
    low, high = (None if isinstance(b, str) else b for b in (param.low, param.high))
    if param.type is float:
        descriptor.floating_point_range = [FloatingPointRange(
            from_value=-_FLOAT_END if low is None else float(low),
            to_value=_FLOAT_END if high is None else float(high), step=0.0)]
    elif param.type is int:
        descriptor.integer_range = [IntegerRange(
            from_value=-_INT_END if low is None else int(low),
            to_value=_INT_END if high is None else int(high), step=1)]
    return descriptor


def declare_parameters(node, table, defaults=None, only=None):
    """Declare the parameters of ``table`` on ``node`` with their descriptors.

    ``defaults`` ({name: value}) replace the table's defaults where the node knows
    better (e.g. gains computed from the rig file it loaded); ``only`` (names) declares
    just those, in the table's order (a node that needs one parameter before the rest).
    """
    values = {**table.defaults(), **(defaults or {})}
    chosen = table.names if only is None else [name for name in table.names if name in only]
    node.declare_parameters('', [(name, values[name], parameter_descriptor(table[name]))
                                 for name in chosen])


def check_parameters(table, parameters) -> SetParametersResult:
    """An on-set-parameters callback's answer: the schema's check of every parameter of
    ``table`` among ``parameters`` (others, e.g. use_sim_time, are left to rclpy)."""
    for parameter in parameters:
        if parameter.name in table:
            try:
                table[parameter.name].check(parameter.value)
            except ParameterError as error:
                return SetParametersResult(successful=False, reason=str(error))
    return SetParametersResult(successful=True)


def loop_stats(rate_hz: float) -> LoopStats:
    """LoopStats for a node's servo loop; the first 2 s (discovery, start-up) are ignored."""
    return LoopStats(rate_hz, warmup_s=2.0)


def monotonic() -> float:
    """The clock loop statistics and watchdogs use: steady, independent of sim time."""
    return time.monotonic()


def stamp_seconds(stamp) -> float:
    """builtin_interfaces/Time as float seconds."""
    return stamp.sec + 1e-9 * stamp.nanosec


class Rejections:
    """Messages refused by a node, counted per reason (shown in /diagnostics).

    A rejected message never acts; the first of each reason is logged, later ones
    only counted, so a flood of bad input cannot flood the log.
    """

    def __init__(self, logger):
        self._logger = logger
        self.counts = collections.Counter()
        self.last = ''

    def reject(self, topic, reason):
        key = f'{topic}: {reason}'
        if not self.counts[key]:
            self._logger.warning(f'rejected a message on {topic}: {reason} '
                                 '(further ones are counted in /diagnostics)')
        self.counts[key] += 1
        self.last = key
        return None

    def values(self):
        out = {'rejected_messages': sum(self.counts.values())}
        out.update({f'rejected {key}': count for key, count in self.counts.items()})
        if self.last:
            out['last_rejection'] = self.last
        return out


class Diagnostics:
    """Publishes one DiagnosticStatus for the node on /diagnostics at 1 Hz.

    ``status_fn()`` returns ``(level, message, {key: value})`` with the node's own
    state (watchdog, limits, ...); the loop-timing figures of ``stats`` and the
    rejected-message counts of ``rejections`` are added.  The timer runs on the steady
    clock so diagnostics keep coming under sim time.  ``hardware_id`` names what the
    node stands for (the simulated axis, the valve's controller, ...).
    """

    def __init__(self, node, stats: LoopStats, status_fn, hardware_id, rejections=None,
                 period_s=1.0):
        self._node = node
        self.stats = stats
        self._status_fn = status_fn
        self._hardware_id = hardware_id
        self.rejections = rejections
        self._publisher = node.create_publisher(DiagnosticArray, graph.TOPIC_DIAGNOSTICS,
                                                DIAGNOSTICS_QOS)
        self._timer = node.create_timer(period_s, self.publish,
                                        clock=rclpy.clock.Clock(
                                            clock_type=rclpy.clock.ClockType.STEADY_TIME))

    def status(self) -> DiagnosticStatus:
        """The current status message (also used directly by tests)."""
        level, message, values = self._status_fn()
        figures = self.stats.snapshot()
        if figures['gaps'] and level == OK:
            level, message = WARN, f'{message}; {figures["gaps"]} loop gaps'
        extra = self.rejections.values() if self.rejections is not None else {}
        if extra.get('rejected_messages') and level == OK:
            level, message = WARN, f'{message}; {extra["rejected_messages"]} messages rejected'
        return make_status(self._node.get_fully_qualified_name(), level, message,
                           self._hardware_id, {**figures, **extra, **values})

    def publish(self):
        message = DiagnosticArray()
        message.header.stamp = self._node.get_clock().now().to_msg()
        message.status = [self.status()]
        self._publisher.publish(message)


def make_status(name, level, message, hardware_id, values) -> DiagnosticStatus:
    """A DiagnosticStatus with ``values`` as key/value strings."""
    return DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id,
                            values=[KeyValue(key=k, value=format_value(v))
                                    for k, v in values.items()])


def format_value(value) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return f'{value:.6g}'
    return str(value)


def parse_diagnostic_values(status: DiagnosticStatus) -> dict:
    """KeyValues back to Python values (float/int/bool where they parse) for tools and tests."""
    out = {}
    for item in status.values:
        text = item.value
        if text in ('true', 'false'):
            out[item.key] = text == 'true'
            continue
        try:
            out[item.key] = int(text)
        except ValueError:
            try:
                out[item.key] = float(text)
            except ValueError:
                out[item.key] = text
    return out


class Inbox:
    """A companion node that no executor spins: what it receives waits to be taken.

    The executor wakes up for every message and request of the nodes it spins, and at
    the servo rate a wake-up costs as much as the work it delivers.  A stream the owner
    needs only when it runs anyway (the measurements at the shaper's tick, the setpoint
    at the controller's step, the spool command at the axis's tick, everything at the
    recorder's drain) is subscribed here and taken then: one wake-up per servo period
    instead of two.  Names are resolved by the owning node (its namespace and
    remappings); the companion shows as ``<node>_inbox`` in ``ros2 node list``.
    """

    def __init__(self, node):
        self.owner = node
        self.node = rclpy.create_node(
            f'{node.get_name()}_inbox', namespace=node.get_namespace(), context=node.context,
            use_global_arguments=False, start_parameter_services=False, enable_rosout=False)

    def subscribe(self, msg_type, name, qos, raw=False) -> 'Mailbox':
        """A subscription to ``name`` whose samples wait (up to the QoS depth) for a take."""
        subscription = self.node.create_subscription(
            msg_type, self.owner.resolve_topic_name(name), _never_called, qos, raw=raw,
            event_callbacks=NO_EVENTS)
        return Mailbox(subscription)

    def destroy(self):
        self.node.destroy_node()


class Mailbox:
    """One polled subscription of an :class:`Inbox`."""

    __slots__ = ('subscription', '_handle', '_type', '_raw')

    def __init__(self, subscription):
        self.subscription = subscription
        self._handle = subscription.handle
        self._type = subscription.msg_type
        self._raw = subscription.raw

    def take_all(self) -> list:
        """Every sample waiting, oldest first, as ``(message, receipt ns)``.

        The receipt time is the middleware's (system clock; 0 where it reports none).
        """
        taken = []
        handle, msg_type, raw = self._handle, self._type, self._raw
        with handle:
            while True:
                sample = handle.take_message(msg_type, raw)
                if sample is None:
                    return taken
                taken.append((sample[0], sample[1]['received_timestamp']))


class LaterAnswers:
    """Services whose answer may come after the request returns.

    The EventsExecutor answers a service with whatever its callback returns, at once,
    and a callback must not wait (it would stop the servo loop).  So these services
    live on the owner's :class:`Inbox`; :meth:`take` hands over the requests waiting,
    each with an ``answer(success, message)`` to call when the outcome is known.  The
    owning node calls :meth:`take` from a timer.
    """

    def __init__(self, inbox: Inbox):
        self._inbox = inbox
        self._services = []

    def add(self, srv_type, name, handler):
        """Serve ``name`` (resolved as the owning node would); ``handler(request, answer)``."""
        full_name = self._inbox.owner.resolve_service_name(name)
        service = self._inbox.node.create_service(srv_type, full_name, _never_called,
                                                  qos_profile=SERVICE_QOS)
        self._services.append((service, handler))
        return full_name

    def take(self):
        """Hand every waiting request to its handler (cheap when none waits)."""
        for service, handler in self._services:
            while True:
                with service.handle:
                    taken = service.handle.service_take_request(service.srv_type.Request)
                if taken is None or taken[0] is None:
                    break
                request, header = taken
                handler(request, _Answer(service, header))


class _Answer:
    """Sends the response of one request, once."""

    __slots__ = ('_service', '_header', 'sent')

    def __init__(self, service, header):
        self._service, self._header, self.sent = service, header, False

    def __call__(self, success, message):
        if self.sent:
            return
        self.sent = True
        response = self._service.srv_type.Response(success=bool(success), message=str(message))
        self._service.send_response(response, self._header)


def _never_called(*message):
    raise AssertionError('the inbox node is never spun')


def _no_op():
    pass


def use_realtime_priority(node, priority):
    """Every thread of this process under SCHED_FIFO ``priority`` (0: leave them normal).

    Done once the node and its executor exist, so the middleware's threads are covered
    too; processes the node started (the planning workers) keep normal scheduling.
    Where the system does not permit it (not root, no CAP_SYS_NICE or rtprio limit) the
    node says so in its log and runs with normal scheduling.  Returns whether the
    threads run under SCHED_FIFO.
    """
    if not priority:
        return False
    try:
        for thread in os.listdir('/proc/self/task'):
            os.sched_setscheduler(int(thread), os.SCHED_FIFO, os.sched_param(priority))
    except (PermissionError, FileNotFoundError) as error:
        node.get_logger().warning(
            f'rt_priority {priority}: SCHED_FIFO not permitted here ({error.strerror}); '
            'running with normal scheduling (run as root or grant CAP_SYS_NICE or an rtprio '
            'limit, or set rt_priority 0 to silence this)')
        return False
    node.get_logger().info(f'running under SCHED_FIFO priority {priority}')
    return True


def use_fair_slice(node, slice_us):
    """Every thread of this process under normal scheduling with a ``slice_us`` time
    slice (0: leave the kernel's default; swingfree_ros.foundation.scheduling says why).

    A kernel that gives a fair task no slice of its own (older than 6.12) keeps its
    default, and the node says so in its log.
    """
    if not slice_us:
        return
    try:
        granted_ns = scheduling.set_fair_slice_of_process(slice_us * 1000)
    except OSError as error:
        node.get_logger().warning(f'fair_slice_us {slice_us}: not available here ({error}); '
                                  "running with the kernel's default time slice")
        return
    granted_us = granted_ns / 1000.0
    if granted_ns != scheduling.slice_granted_ns(slice_us * 1000):
        node.get_logger().warning(
            f'fair_slice_us {slice_us}: this kernel keeps its own time slice '
            f'({granted_us:g} µs; a slice of a task\'s own needs Linux 6.12 or newer)')
        return
    node.get_logger().info(f'running under normal scheduling with a {granted_us:g} µs '
                           'time slice')


def _schedule(nodes):
    """SCHED_FIFO at the highest ``rt_priority`` of the process's nodes where permitted,
    else normal scheduling with the shortest ``fair_slice_us`` among them."""
    def asked(name):
        return [(node.get_parameter(name).value, node) for node in nodes
                if node.has_parameter(name) and node.get_parameter(name).value]
    priorities = asked('rt_priority')
    if priorities:
        priority, node = max(priorities, key=lambda item: item[0])
        if use_realtime_priority(node, priority):
            return
    slices = asked('fair_slice_us')
    if slices:
        slice_us, node = min(slices, key=lambda item: item[0])
        use_fair_slice(node, slice_us)


def run_node(node_factory, args=None) -> int:
    """Create the node, spin it on the EventsExecutor, shut down cleanly on a signal."""
    return run_nodes([node_factory], args)


def run_nodes(node_factories, args=None) -> int:
    """Create the nodes, spin them on one EventsExecutor, shut down cleanly on a signal.

    rclpy's own signal handlers are not installed (with them a signal shuts the
    context down under the executor's feet; with the EventsExecutor the spin then
    never returns).  Instead SIGINT/SIGTERM/SIGHUP complete a Future that the spin
    waits for: the handler runs between two callbacks (every node has timers), the
    executor returns after the callback in progress, and the nodes are destroyed in
    the reverse order of their creation (a recorder closes its bag, a shaper stops its
    workers).  Python runs a signal handler only between bytecodes of the main thread,
    i.e. inside a callback, so a 10 Hz no-op timer guarantees one even for a node that
    only listens.  STACK_DUMP_SIGNAL writes every thread's Python stack to stderr (for
    a node stuck where no signal handler runs).  Several nodes in one process
    (servo_container) share the executor and its thread, and the process is scheduled
    for the most demanding of them (``_schedule``).  A bad parameter or file at
    start-up is reported in one line and exits with 2.
    """
    stop = Future()

    def request_stop(signum, frame):
        if not stop.done():
            stop.set_result(signum)
    previous = {signum: signal.signal(signum, request_stop) for signum in STOP_SIGNALS}
    faulthandler.register(STACK_DUMP_SIGNAL, all_threads=True)
    rclpy.init(args=args, signal_handler_options=rclpy.SignalHandlerOptions.NO)
    nodes, executor = [], None
    status = 0
    label = 'node'
    try:
        for factory in node_factories:
            label = getattr(factory, '__name__', 'node')     # a start-up error names its node
            nodes.append(factory())
        label = ', '.join(type(node).__name__ for node in nodes)
        nodes[0].create_timer(_SIGNAL_CHECK_S, _no_op, clock=rclpy.clock.Clock(
            clock_type=rclpy.clock.ClockType.STEADY_TIME))
        executor = EventsExecutor()
        for node in nodes:
            executor.add_node(node)
        _schedule(nodes)
        while not stop.done() and rclpy.ok():
            executor.spin_until_future_complete(stop, timeout_sec=_SPIN_SLICE_S)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ParameterException, ValueError, OSError) as error:
        print(f'{label}: error: {error}', file=sys.stderr)
        status = 2
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=5.0)
        for node in reversed(nodes):
            node.destroy_node()
        rclpy.try_shutdown()
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    return status
