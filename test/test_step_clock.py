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

"""The simulated axis's step clock: one model step per tick of a jittering timer, however
late the first tick came; a stall is caught up to the limit and the rest skipped."""
import numpy as np
import pytest

from swingfree_ros.foundation.timing import StepClock

DT = 0.002


def _ticks(lateness):
    """Tick times of a timer of period DT, each ``lateness`` periods late."""
    return (np.arange(len(lateness)) + np.asarray(lateness)) * DT


def test_a_late_first_tick_does_not_cost_readings_later():
    rng = np.random.default_rng(3)
    lateness = rng.uniform(0.0, 0.6, 5000)
    lateness[0] = 0.55                  # the grid's first anchor: later than most ticks
    clock = StepClock(DT, max_catch_up=25)
    due = [clock.due(t)[0] for t in _ticks(lateness)]
    assert due[0] == 0                  # the first tick only starts the clock
    assert set(due[1:]) == {1}          # every later tick carries exactly one step
    # the model keeps to the timer: never behind, never ahead by a period or more
    assert clock.steps == len(due) - 1


def test_a_tick_later_than_a_period_carries_two_and_a_burst_after_it_none():
    times = [k * DT for k in range(10)]            # slots 0..9 on time
    times += [11.3 * DT, 11.4 * DT]                # slots 10 and 11 passed; then a burst
    times += [k * DT for k in range(12, 20)]       # on time again
    clock = StepClock(DT, max_catch_up=25)
    due = [clock.due(t)[0] for t in times]
    assert due[10] == 2 and due[11] == 0           # the late tick catches up, the burst waits
    assert set(due[12:]) == {1} and clock.steps == 19


def test_a_stall_is_caught_up_to_the_limit_and_the_rest_skipped():
    clock = StepClock(DT, max_catch_up=25)
    for t in _ticks(np.zeros(10)):
        clock.due(t)
    due, skipped = clock.due(9 * DT + 0.5)      # 0.5 s without a tick: 250 steps owed
    assert (due, skipped) == (25, 225)
    assert clock.due(9 * DT + 0.5 + DT) == (1, 0)   # then on time again


@pytest.mark.parametrize('dt, limit', [(0.0, 5), (-1.0, 5), (0.002, 0)])
def test_nonsense_is_refused(dt, limit):
    with pytest.raises(ValueError):
        StepClock(dt, limit)
