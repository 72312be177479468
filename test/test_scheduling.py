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

"""A thread's fair-scheduler time slice: set, read back, inherited by the threads it
starts, reset to the kernel's default, niceness kept.  Each check runs in a thread of its
own, so the test process keeps its scheduling."""
import os
import threading

import pytest

from swingfree_ros.foundation import scheduling


def _in_a_thread(function):
    """``function()``'s result, called in a new thread (which then ends)."""
    out = {}

    def run():
        try:
            out['result'] = function()
        except BaseException as error:      # re-raised in the caller
            out['error'] = error
    thread = threading.Thread(target=run)
    thread.start()
    thread.join()
    if 'error' in out:
        raise out['error']
    return out['result']


def _slice_of_a_new_thread():
    return _in_a_thread(scheduling.fair_slice_ns)


@pytest.fixture(scope='module')
def default_slice():
    def probe():
        default = scheduling.fair_slice_ns()
        scheduling.set_fair_slice(300_000)
        return default, scheduling.fair_slice_ns()
    default, asked = _in_a_thread(probe)
    if asked != 300_000:
        pytest.skip(f'this kernel ({os.uname().release}) gives a fair task no slice of '
                    'its own (Linux 6.12 or newer does)')
    return default


def test_a_slice_is_set_read_back_and_inherited_by_new_threads(default_slice):
    def run():
        scheduling.set_fair_slice(100_000)
        return scheduling.fair_slice_ns(), _slice_of_a_new_thread()
    assert _in_a_thread(run) == (100_000, 100_000)
    assert _slice_of_a_new_thread() == default_slice        # the caller's is untouched


def test_zero_restores_the_default_and_the_kernel_clamps_to_its_range(default_slice):
    def run(ask):
        scheduling.set_fair_slice(100_000)
        scheduling.set_fair_slice(ask)
        return scheduling.fair_slice_ns()
    assert _in_a_thread(lambda: run(0)) == default_slice
    for ask in (1, 250_000, 10**9):                 # 0.1 ms at least, 100 ms at most
        assert _in_a_thread(lambda: run(ask)) == scheduling.slice_granted_ns(ask)
    assert scheduling.slice_granted_ns(1) == 100_000
    assert scheduling.slice_granted_ns(10**9) == 100_000_000


def test_another_thread_is_set_by_its_id_and_keeps_its_niceness(default_slice):
    started, release, seen = threading.Event(), threading.Event(), {}

    def target():
        os.setpriority(os.PRIO_PROCESS, 0, os.getpriority(os.PRIO_PROCESS, 0) + 3)
        seen['tid'] = threading.get_native_id()
        started.set()
        release.wait(10.0)
        seen['slice'], seen['nice'] = scheduling.fair_slice_ns(), os.getpriority(
            os.PRIO_PROCESS, 0)
    thread = threading.Thread(target=target)
    thread.start()
    started.wait(10.0)
    nice = os.getpriority(os.PRIO_PROCESS, seen['tid'])
    scheduling.set_fair_slice(200_000, seen['tid'])
    release.set()
    thread.join()
    assert seen['slice'] == 200_000 and seen['nice'] == nice
    assert scheduling.fair_slice_ns() == default_slice           # only that thread


def test_a_negative_slice_is_refused():
    with pytest.raises(ValueError, match='negative'):
        scheduling.set_fair_slice(-1)
