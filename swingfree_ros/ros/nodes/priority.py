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

"""How a node process is scheduled: SCHED_FIFO where permitted, else normal scheduling
with a short time slice (``rt_priority``, ``fair_slice_us``)."""
import os

from swingfree_ros.foundation import scheduling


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


def schedule_process(nodes):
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
