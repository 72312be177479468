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

"""The fair scheduler's time slice of a thread (Linux; no rclpy import).

Under normal scheduling (SCHED_OTHER) Linux's fair scheduler (EEVDF since 6.6) lets a
running task keep its CPU until its time slice ends (the default is 0.7 ms times a
factor that grows with the number of CPUs: 1.4 ms on two).  A servo loop that wakes up
while every CPU is busy can wait that long for its tick.  Since Linux 6.12 a task may
ask for a shorter slice of its own (``sched_attr.sched_runtime`` for a fair policy,
which the kernel clamps to 0.1..100 ms): its virtual deadline comes sooner, so on
waking it preempts a task with a longer slice.  A tick that runs for a small part of
its period and sleeps the rest costs the other tasks little CPU by doing so.  No
privilege is needed; an older kernel accepts the request and keeps its default, which
``fair_slice_ns`` then shows.
"""
import ctypes
import os
import platform

#: the range the kernel clamps a requested slice to (ns)
SLICE_RANGE_NS = (100_000, 100_000_000)
#: x86_64 and aarch64 system call numbers.
_SYSCALLS = {'x86_64': (314, 315), 'aarch64': (274, 275)}
_SCHED_ATTR_SIZE = 48       # SCHED_ATTR_SIZE_VER0: no utilisation clamps


class _SchedAttr(ctypes.Structure):
    _fields_ = [('size', ctypes.c_uint32), ('sched_policy', ctypes.c_uint32),
                ('sched_flags', ctypes.c_uint64), ('sched_nice', ctypes.c_int32),
                ('sched_priority', ctypes.c_uint32), ('sched_runtime', ctypes.c_uint64),
                ('sched_deadline', ctypes.c_uint64), ('sched_period', ctypes.c_uint64)]


def _syscall(index, *args):
    numbers = _SYSCALLS.get(platform.machine())
    if numbers is None:
        raise OSError(f'fair-scheduler slices are not supported on {platform.machine()}')
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.syscall(numbers[index], *args) != 0:
        errno = ctypes.get_errno()
        raise OSError(errno, os.strerror(errno))


def set_fair_slice(slice_ns: int, thread_id: int = 0):
    """Put thread ``thread_id`` (0: the caller) under SCHED_OTHER with a time slice of
    ``slice_ns`` (0: the kernel's default).  Threads and processes it creates later
    inherit the slice; ``os.sched_setscheduler`` does not reset it."""
    if slice_ns < 0:
        raise ValueError(f'a time slice cannot be negative, got {slice_ns}')
    attr = _SchedAttr(size=_SCHED_ATTR_SIZE, sched_policy=os.SCHED_OTHER,
                      sched_nice=os.getpriority(os.PRIO_PROCESS, thread_id),
                      sched_runtime=int(slice_ns))
    _syscall(0, int(thread_id), ctypes.byref(attr), 0)


def fair_slice_ns(thread_id: int = 0) -> int:
    """The time slice the fair scheduler gives thread ``thread_id`` (0: the caller)."""
    attr = _SchedAttr()
    _syscall(1, int(thread_id), ctypes.byref(attr), _SCHED_ATTR_SIZE, 0)
    return attr.sched_runtime


def slice_granted_ns(slice_ns: int) -> int:
    """The slice a kernel with slices of a task's own gives for a request of ``slice_ns``."""
    return min(max(int(slice_ns), SLICE_RANGE_NS[0]), SLICE_RANGE_NS[1])


def set_fair_slice_of_process(slice_ns: int) -> int:
    """Every thread of this process (the middleware's too) to ``slice_ns``; returns the
    slice the kernel gave the calling thread (unchanged on a kernel without slices)."""
    for thread in os.listdir('/proc/self/task'):
        try:
            set_fair_slice(slice_ns, int(thread))
        except ProcessLookupError:
            pass        # a thread that ended meanwhile
    return fair_slice_ns()
