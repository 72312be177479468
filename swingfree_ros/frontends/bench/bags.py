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

"""Recording: recorder throughput and drops with the whole graph, bag size, compare time.

For each servo rate the graph is started as `swingfree bringup` starts it, plus a
recorder_node (MCAP, 1 s splits) on every graph topic and on ``/bench/counter``: a
1 kHz stream of sequence-numbered JointState messages published by this process, so
the recorder's drops are counted exactly (sent − recorded).  ramp_cycloid moves run
back and forth meanwhile, 2 s apart (driven as in the ros_graph benchmark, through the
shaper's services).  Printed per rate:

- recorder throughput: messages written per second over the run, per topic rates;
- dropped: counter messages sent but not in the bag (the requirement is 0 at 1 kHz);
- recorder CPU (% of one core, /proc), the largest writer-queue backlog (diagnostics);
- bag size per minute (MB/min), as recorded and re-written with zstd chunk compression;
- `swingfree compare` time per minute of recording (reading + metrics of every move).
"""
import json
import os
import shutil
import tempfile
import threading
import time
from pathlib import Path

from swingfree_ros.ros import environment as ros_env
from swingfree_ros.frontends.bench import RATE, RT_PRIORITY, SECONDS
from swingfree_ros.foundation.graph import recorded_names
from swingfree_ros.foundation.graph import GRAPH_NODES, NodeSpec
from swingfree_ros.ros.launcher import cpu_seconds, ProcessGroup, start_graph

DESCRIPTION = ('recorder on the whole graph at 500 Hz and 1 kHz + a 1 kHz counter stream: '
               'msgs/s, dropped, MB/min, compare s/min')
RECORDER = NodeSpec('recorder_node', 'swingfree_ros.ros.nodes.recorder_node')
COUNTER_TOPIC = '/bench/counter'
COUNTER_HZ = 1000.0
MOVE = {'method': 'ramp_cycloid', 'duration_s': 1.8, 'period_s': 1.4}
ENDS = (0.15, 0.45)
SETTLE_S = 2.0  # after each move: compare fits the residual over at least one period


def add_arguments(parser):
    group = parser.add_argument_group('bags')
    group.add_argument('--bag-rates', type=RATE.argument, nargs='+', default=[500.0, 1000.0],
                       metavar='HZ', help='servo rates to measure (default: 500 1000)')
    group.add_argument('--bag-seconds', type=SECONDS.argument, default=30.0, metavar='S',
                       help='recording time per rate (default: 30)')
    group.add_argument('--bag-rt-priority', type=RT_PRIORITY.argument, default=0, metavar='P',
                       help='nodes under SCHED_FIFO priority P, recorder P/2 (default 0)')


def run(args):
    rates = getattr(args, 'bag_rates', [500.0, 1000.0])
    seconds = getattr(args, 'bag_seconds', 30.0)
    rt_priority = getattr(args, 'bag_rt_priority', 0)
    if not 5.0 <= seconds <= 3600.0:
        raise ValueError(f'--bag-seconds must be in [5, 3600], got {seconds:g}')
    domain_id = ros_env.allocate_domain_id()
    os.environ.update(ros_env.ros_environment(domain_id))
    results = [measure(rate, seconds, rt_priority) for rate in rates]
    if getattr(args, 'json', False):
        print(json.dumps(results, indent=2))
        return
    for result in results:
        _print(result)


def measure(rate_hz, seconds, rt_priority=0):
    """One recording of ``seconds`` with the graph at ``rate_hz``; returns the figures."""
    import rclpy

    from swingfree_ros.frontends.bench.ros_graph import GraphDriver
    work = Path(tempfile.mkdtemp(prefix=f'swingfree_bench_bags_{int(rate_hz)}_'))
    bag_dir = work / 'bag'
    topics = [*recorded_names(), COUNTER_TOPIC]
    env = dict(os.environ)
    with ProcessGroup(env, work / 'logs', rt_priority) as group, \
            ProcessGroup(env, work / 'recorder_logs', rt_priority // 2) as recorder_group:
        start_graph(group, nodes=[n for n in GRAPH_NODES if n.name != RECORDER.name],
                    overrides={'servo_rate_hz': rate_hz})
        recorder = recorder_group.start_node(RECORDER, overrides={
            'bag_dir': str(bag_dir), 'topics': topics})
        context = rclpy.Context()
        rclpy.init(context=context, signal_handler_options=rclpy.SignalHandlerOptions.NO)
        try:
            driver = GraphDriver(context)
            counter = _Counter(driver.node)
            driver.wait_ready(60.0)
            if not _wait(lambda: counter.publisher.get_subscription_count() > 0, driver, 30.0):
                raise TimeoutError('recorder_node did not subscribe to the counter stream')
            driver.spin_for(1.0)
            cpu0, wall0 = cpu_seconds(recorder.pid), time.monotonic()
            counter.start()
            target = ENDS[1]
            moves = 0
            while time.monotonic() - wall0 < seconds:
                driver.move({**MOVE, 'target_m': target})
                driver.spin_for(SETTLE_S)
                target = ENDS[0] if target == ENDS[1] else ENDS[1]
                moves += 1
            counter.stop()
            wall = time.monotonic() - wall0
            recorder_cpu = 100.0 * (cpu_seconds(recorder.pid) - cpu0) / wall
            driver.spin_for(1.5)  # the recorder's last diagnostics and queued messages
            diagnostics = dict(driver.diagnostics.get('/recorder_node', {}))
            driver.close()
        finally:
            rclpy.try_shutdown(context=context)
        code = recorder_group.stop_child(recorder)
        load = os.getloadavg()[0]
    result = _bag_figures(bag_dir, counter.sent)
    result['counter_hz'] = counter.sent / wall
    result.update({'rate_hz': rate_hz, 'rt_priority': rt_priority, 'seconds': wall,
                   'moves': moves, 'recorder_exit_code': code,
                   'recorder_cpu_percent': recorder_cpu,
                   'recorder_queue_max': diagnostics.get('queue_max'),
                   'load_average_1min': load, 'cpus': os.cpu_count(), 'work_dir': str(work)})
    shutil.rmtree(bag_dir.with_name('bag_zstd'), ignore_errors=True)
    return result


def _wait(predicate, driver, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        driver.spin_for(0.05)
    return predicate()


class _Counter:
    """Publishes JointState position [seq] at COUNTER_HZ from a thread; counts what it sent."""

    def __init__(self, node):
        from sensor_msgs.msg import JointState

        from swingfree_ros.ros.nodes.qos import STREAM_QOS
        self._message = JointState
        self.publisher = node.create_publisher(JointState, COUNTER_TOPIC, STREAM_QOS)
        self.sent = 0
        self._running = False
        self._thread = threading.Thread(target=self._loop, daemon=True)

    def start(self):
        self._running = True
        self._thread.start()

    def stop(self):
        self._running = False
        self._thread.join()

    def _loop(self):
        start = time.monotonic()
        while self._running:
            self.publisher.publish(self._message(name=['seq'], position=[float(self.sent)]))
            self.sent += 1
            delay = start + self.sent / COUNTER_HZ - time.monotonic()
            if delay > 0:
                time.sleep(delay)


def _bag_figures(bag_dir, sent):
    from swingfree_ros.bags.compare import compare_bags
    from swingfree_ros.bags.reader import open_bag
    from swingfree_ros.bags.writer import SplitWriter

    with open_bag(bag_dir) as bag:
        duration = bag.duration_s
        counts = dict(bag.counts)
        recorded = bag.counts.get(COUNTER_TOPIC, 0)
        zstd_dir = bag_dir.with_name('bag_zstd')
        with SplitWriter(zstd_dir, compression='zstd', split_period=1e3,
                         split_messages=10**6) as copy:
            for spec in bag.topic_specs():
                copy.add_topic(spec.name, spec.msgtype, spec.qos)
            for topic, timestamp, raw in bag.raw_messages():
                copy.write(topic, timestamp, raw)
    minutes = duration / 60.0
    t0 = time.perf_counter()
    rows = compare_bags([bag_dir])
    compare_s = time.perf_counter() - t0
    return {
        'bag_duration_s': duration, 'messages': sum(counts.values()),
        'throughput_msgs_per_s': sum(counts.values()) / duration,
        'topic_rates_hz': {t: c / duration for t, c in sorted(counts.items())},
        'counter_sent': sent, 'counter_recorded': recorded, 'dropped': sent - recorded,
        'mb_per_min': _size(bag_dir) / 1e6 / minutes,
        'mb_per_min_zstd': _size(zstd_dir) / 1e6 / minutes,
        'compare_s': compare_s, 'compare_s_per_min': compare_s / minutes,
        'moves_compared': sum(1 for r in rows if 'error' not in r),
    }


def _size(path):
    return sum(p.stat().st_size for p in Path(path).rglob('*') if p.is_file())


def _print(r):
    sched = f'SCHED_FIFO {r["rt_priority"]}' if r['rt_priority'] else 'normal'
    print(f'-- graph at {r["rate_hz"]:g} Hz ({sched}), {r["bag_duration_s"]:.1f} s recorded, '
          f'{r["moves"]} moves, load average {r["load_average_1min"]:.2f} on {r["cpus"]} CPUs')
    print(f'recorder throughput: {r["throughput_msgs_per_s"]:.0f} msgs/s '
          f'({r["messages"]} messages), CPU {r["recorder_cpu_percent"]:.0f} % of a core, '
          f'queue max {r["recorder_queue_max"]}, exit {r["recorder_exit_code"]}')
    print(f'counter ({r["counter_hz"]:.0f} Hz achieved): sent {r["counter_sent"]}, recorded '
          f'{r["counter_recorded"]}, dropped {r["dropped"]}')
    rates = ', '.join(f'{t} {hz:.0f} Hz' for t, hz in r['topic_rates_hz'].items())
    print(f'mean rates over the bag: {rates}')
    print(f'bag size: {r["mb_per_min"]:.2f} MB/min as recorded, '
          f'{r["mb_per_min_zstd"]:.2f} MB/min with zstd chunks')
    print(f'compare: {r["compare_s"]:.2f} s for {r["moves_compared"]} moves = '
          f'{r["compare_s_per_min"]:.2f} s per minute of recording')
