"""Start the ROS graph as separate processes and stop them by PID (no rclpy import).

The bring-up command, the demo, the end-to-end tests and the benchmarks all
start nodes through this module, so they run the same way everywhere: one
``python -m swingfree_ros.nodes.<node> --ros-args --params-file ...`` process
per node, the loopback ROS environment of ros_env, one log file per node, the
rig's namespace given to every node (``-r __ns:=...``).
Only processes started here are ever signalled, and only by their PID.
"""
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from swingfree_ros import graph
from swingfree_ros.paths import config_path


@dataclass(frozen=True)
class NodeSpec:
    """A node of the graph: its name (also the console script) and its module."""

    name: str
    module: str


# The standard graph; other components append to it (e.g. recorder_node).
GRAPH_NODES = [
    NodeSpec('axis_sim_node', 'swingfree_ros.nodes.axis_sim_node'),
    NodeSpec('controller_node', 'swingfree_ros.nodes.controller_node'),
    NodeSpec('shaper_node', 'swingfree_ros.nodes.shaper_node'),
    NodeSpec('recorder_node', 'swingfree_ros.nodes.recorder_node'),
]


def default_params_file() -> Path:
    return config_path('swingfree.yaml')


def node_command(spec: NodeSpec, params_files=(), python=None, namespace='/') -> list:
    """argv of one node process with the given parameter files (later files win), in
    ``namespace`` (ValueError for a name ROS would refuse)."""
    argv = [python or sys.executable, '-m', spec.module, '--ros-args']
    for path in params_files:
        argv += ['--params-file', str(path)]
    namespace = graph.normalize_namespace(namespace)
    if namespace != '/':
        argv += ['-r', f'__ns:={namespace}']
    return argv


def write_overrides(path, node_name: str, overrides: dict) -> Path:
    """A parameter file with ``overrides`` for one node.

    ``-p name:=value`` would not do: rcl stores it under the ``/**`` wildcard, and a
    node-specific entry in the main parameter file beats the wildcard.  A second
    file with a node-specific section, given after the first, does win; it is keyed
    for the node under any namespace (graph.parameter_section).
    """
    path = Path(path)
    path.write_text(yaml.safe_dump({graph.parameter_section(node_name):
                                    {'ros__parameters': dict(overrides)}}))
    return path


@dataclass
class Child:
    name: str
    argv: list
    log_path: Path
    process: subprocess.Popen = field(repr=False)

    @property
    def pid(self) -> int:
        return self.process.pid

    def returncode(self):
        return self.process.poll()


class ProcessGroup:
    """Children started with one environment, each logging to ``log_dir/<name>.log``.

    Children get their own session, so a terminal's Ctrl-C reaches only the
    parent, which forwards it (``stop``).  Use as a context manager so the
    children are always stopped.

    ``rt_priority`` > 0 runs every child under SCHED_FIFO with that priority (set
    right after the spawn, before the child starts its threads, which inherit it),
    as servo loops usually run; the kernel's RT throttling still leaves 5 % of
    each CPU to everything else.  Needs root or CAP_SYS_NICE.
    """

    def __init__(self, env: dict, log_dir, rt_priority: int = 0):
        if not isinstance(rt_priority, int) or not 0 <= rt_priority <= 99:
            raise ValueError(f'rt_priority must be an integer in 0..99, got {rt_priority!r}')
        self.rt_priority = rt_priority
        self.env = dict(env)
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.children = []

    def start(self, name: str, argv: list) -> Child:
        if any(child.name == name for child in self.children):
            raise ValueError(f'a process named {name!r} is already in this group')
        log_path = self.log_dir / f'{name}.log'
        with open(log_path, 'ab') as log:
            process = subprocess.Popen(argv, env=self.env, stdout=log, stderr=subprocess.STDOUT,
                                       stdin=subprocess.DEVNULL, start_new_session=True)
        child = Child(name, list(argv), log_path, process)
        self.children.append(child)
        if self.rt_priority:
            try:
                os.sched_setscheduler(process.pid, os.SCHED_FIFO,
                                      os.sched_param(self.rt_priority))
            except PermissionError as error:
                raise ValueError(f'rt_priority {self.rt_priority}: SCHED_FIFO not permitted '
                                 f'(needs root or CAP_SYS_NICE): {error}') from error
        return child

    def start_node(self, spec: NodeSpec, params_file=None, overrides=None, name=None,
                   namespace='/') -> Child:
        """Start a node process in ``namespace``; ``overrides`` {param: value} beat
        ``params_file``."""
        name = name or spec.name
        files = [params_file] if params_file is not None else []
        if overrides:
            files.append(write_overrides(self.log_dir / f'{name}.overrides.yaml', spec.name,
                                         overrides))
        return self.start(name, node_command(spec, files, namespace=namespace))

    def child(self, name: str) -> Child:
        for child in self.children:
            if child.name == name:
                return child
        raise KeyError(name)

    def log_text(self, name: str) -> str:
        """What a child has written so far (for error messages and tests)."""
        return self.child(name).log_path.read_text(errors='replace')

    def exited(self) -> list:
        """Children that have already ended, as (name, return code)."""
        return [(c.name, c.returncode()) for c in self.children if c.returncode() is not None]

    def stop_child(self, child: Child, timeout_s: float = 5.0) -> int:
        """SIGINT, then SIGTERM, then SIGKILL, each after ``timeout_s``; returns the exit code."""
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if child.process.poll() is not None:
                break
            try:
                os.kill(child.pid, sig)
            except ProcessLookupError:
                break
            try:
                child.process.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                continue
        return child.process.wait()

    def stop(self, timeout_s: float = 5.0) -> dict:
        """Stop every child (all signalled at once, in reverse start order); {name: exit code}."""
        running = [c for c in reversed(self.children) if c.process.poll() is None]
        for child in running:
            try:
                os.kill(child.pid, signal.SIGINT)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + timeout_s
        for child in running:
            try:
                child.process.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
        return {c.name: self.stop_child(c, timeout_s) for c in self.children}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
        return False


def start_graph(group: ProcessGroup, params_file=None, nodes=None, overrides=None,
                namespace='/') -> list:
    """Start the graph's nodes (default GRAPH_NODES) with one parameter file, all in the
    rig's ``namespace`` (one rig per group: the children are named after their nodes).

    ``overrides``: {param: value} for every node (e.g. servo_rate_hz) or
    {node name: {param: value}} for one node; both may be mixed.
    """
    params_file = default_params_file() if params_file is None else params_file
    overrides = dict(overrides or {})
    nodes = list(GRAPH_NODES if nodes is None else nodes)
    node_names = {spec.name for spec in nodes}
    shared = {k: v for k, v in overrides.items() if not isinstance(v, dict)}
    unknown = {k for k, v in overrides.items() if isinstance(v, dict)} - node_names
    if unknown:
        raise ValueError(f'overrides for unknown node(s) {sorted(unknown)}; '
                         f'nodes are {sorted(node_names)}')
    children = []
    for spec in nodes:
        values = {**shared, **overrides.get(spec.name, {})}
        children.append(group.start_node(spec, params_file, values, namespace=namespace))
    return children


def rt_priority_if_permitted(priority: int) -> int:
    """``priority`` if processes started from here may run under SCHED_FIFO, else 0.

    Probed on a short-lived child, as ProcessGroup sets it on its children.
    """
    if not priority:
        return 0
    child = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(1)'])
    try:
        os.sched_setscheduler(child.pid, os.SCHED_FIFO, os.sched_param(priority))
        return priority
    except (PermissionError, OSError):
        return 0
    finally:
        child.kill()
        child.wait()


def describe_exit(code: int) -> str:
    """'0', '2' or 'signal SIGKILL' for a Popen return code."""
    if code is not None and code < 0:
        return f'signal {signal.Signals(-code).name}'
    return str(code)


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process from /proc/<pid>/stat (Linux)."""
    with open(f'/proc/{pid}/stat') as handle:
        fields = handle.read().rsplit(')', 1)[1].split()
    # Fields after the command: state is index 0, utime 11, stime 12 (proc(5) 14 and 15).
    ticks = int(fields[11]) + int(fields[12])
    return ticks / os.sysconf('SC_CLK_TCK')
