"""What every swingfree node shares: topic names, QoS, parameter descriptors,
the 1 Hz diagnostics and the Jazzy run/shutdown idiom.

QoS follows docs/architecture.md: reliable everywhere (whatever reaches a bag
must be reliable, and a best-effort publisher never meets a reliable
subscriber); the plan and the move description are transient-local depth 1,
so a recorder or tool that starts late still gets the current move.
"""
import signal
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, \
    SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from swingfree_ros.graph import (  # noqa: F401 (the nodes use them as common.<NAME>)
    JOINT_NAMES, SERVICE_ENABLE, SERVICE_IDENTIFY, SERVICE_START_MOVE, SERVICE_STOP,
    SETPOINT_JOINT, TOPIC_COMMANDS, TOPIC_DIAGNOSTICS, TOPIC_JOINT_STATES, TOPIC_MOVE,
    TOPIC_PLAN, TOPIC_SETPOINT, TOPIC_TRUE_STATE)
from swingfree_ros.params import ParameterError
from swingfree_ros.timing import LoopStats


STREAM_QOS = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
LATCHED_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
DIAGNOSTICS_QOS = STREAM_QOS

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR


def float_param(description: str, low: float, high: float, read_only=False):
    """Descriptor of a float parameter limited to [low, high] (rclpy enforces it)."""
    return ParameterDescriptor(
        description=description, read_only=read_only,
        floating_point_range=[FloatingPointRange(from_value=float(low), to_value=float(high),
                                                 step=0.0)])


def int_param(description: str, low: int, high: int, read_only=False):
    """Descriptor of an integer parameter limited to [low, high]."""
    return ParameterDescriptor(
        description=description, read_only=read_only,
        integer_range=[IntegerRange(from_value=int(low), to_value=int(high), step=1)])


def plain_param(description: str, read_only=False, choices=None):
    """Descriptor of a string/bool parameter; ``choices`` are listed in the description."""
    if choices:
        description = f'{description} One of: {", ".join(choices)}.'
    return ParameterDescriptor(description=description, read_only=read_only,
                               additional_constraints=', '.join(choices or ()))


#: an unbounded end of a declared range: rclpy accepts a value equal to a range end, so an
#: infinite end would let inf through; the largest finite numbers do not.
_FLOAT_END = sys.float_info.max
_INT_END = 2 ** 63 - 1


def parameter_descriptor(param) -> ParameterDescriptor:
    """The rclpy descriptor of a schema parameter (swingfree_ros.params.Param).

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


def declare_parameters(node, table, defaults=None):
    """Declare every parameter of ``table`` on ``node`` with its descriptor.

    ``defaults`` ({name: value}) replace the table's defaults where the node knows
    better (e.g. gains computed from the rig file it loaded).
    """
    values = {**table.defaults(), **(defaults or {})}
    node.declare_parameters('', [(param.name, values[param.name], parameter_descriptor(param))
                                 for param in table])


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
    """The clock loop statistics use: steady, independent of sim time."""
    return time.monotonic()


class Diagnostics:
    """Publishes one DiagnosticStatus for the node on /diagnostics at 1 Hz.

    ``status_fn()`` returns ``(level, message, {key: value})`` with the node's own
    state (watchdog, limits, ...); the loop-timing figures of ``stats`` are added.
    The timer runs on the steady clock so diagnostics keep coming under sim time.
    """

    def __init__(self, node, stats: LoopStats, status_fn, hardware_id='swingfree_sim',
                 period_s=1.0):
        self._node = node
        self.stats = stats
        self._status_fn = status_fn
        self._hardware_id = hardware_id
        self._publisher = node.create_publisher(DiagnosticArray, TOPIC_DIAGNOSTICS,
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
        values = {**{k: _format(v) for k, v in figures.items()},
                  **{k: _format(v) for k, v in values.items()}}
        return DiagnosticStatus(
            level=level, name=self._node.get_fully_qualified_name(), message=message,
            hardware_id=self._hardware_id,
            values=[KeyValue(key=k, value=v) for k, v in values.items()])

    def publish(self):
        message = DiagnosticArray()
        message.header.stamp = self._node.get_clock().now().to_msg()
        message.status = [self.status()]
        self._publisher.publish(message)


def _format(value) -> str:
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


class _StopRequest:
    """Set by SIGINT/SIGTERM; the spin loop checks it between callbacks."""

    def __init__(self):
        self.signal = None

    def __call__(self, signum, frame):
        self.signal = signum


def run_node(node_factory, args=None) -> int:
    """Create the node, spin it, and shut down cleanly on Ctrl-C or SIGTERM.

    rclpy's own signal handlers are not installed: with them the context is shut
    down from a signal thread while the executor builds its next wait set, which
    here ended in RCLError tracebacks, 'Exception ignored in Future.__del__' and
    occasionally a hang.  Instead SIGINT/SIGTERM set a flag that the spin loop
    checks at least every 0.1 s; then the node is destroyed and rclpy shut down.
    The Jazzy idiom still covers a shutdown from elsewhere (KeyboardInterrupt,
    ExternalShutdownException).  A bad parameter or file at start-up is reported
    in one line and exits with 2.
    """
    stop = _StopRequest()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, stop)
    rclpy.init(args=args, signal_handler_options=rclpy.SignalHandlerOptions.NO)
    node = None
    status = 0
    try:
        node = node_factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while stop.signal is None and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ParameterException, ValueError, OSError) as error:
        print(f'{getattr(node_factory, "__name__", "node")}: error: {error}', file=sys.stderr)
        status = 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return status
