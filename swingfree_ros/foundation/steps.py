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

"""Steps of a procedure that a servo loop runs without ever waiting (no rclpy import).

A procedure that needs planning, moves and recordings in sequence (the
identification and its swing-cancelling passes, the measurement of the swing a
move left) is written as a plain generator that yields these steps; the loop that
drives it (swingfree_ros.servo.shaper_core) resumes it only when the step is complete:

- ``Compute(function, *args)``: run a pure function off the servo loop (a worker
  process); resumes with its result, or raises its exception in the generator;
- ``PlanStep(function, *args)``: the same for a function that returns a plan; resumes
  with it prepared for the servo loop (sampled at the servo period);
- ``Start(prepared, at=None, description=None)``: make a prepared trajectory the
  setpoint source at time ``at`` (or at once), ``description`` going with it into the
  move's published description; resumes with the start time, or raises ``TooLate``
  if ``at`` has already passed;
- ``Record(window, deadline)``: feed measurements to ``window.add(t, swing, link)``
  until it reports complete; resumes with True, or False at ``deadline``;
- ``WaitIdle()``: until no trajectory runs; resumes with the time.

The generator's return value is the procedure's outcome.
"""
from dataclasses import dataclass
from typing import Any, Callable, Optional, Tuple


class TooLate(Exception):
    """A trajectory meant to start at a given time was ready only after it."""


@dataclass(frozen=True)
class Compute:
    function: Callable
    args: Tuple[Any, ...] = ()

    def __init__(self, function, *args):
        object.__setattr__(self, 'function', function)
        object.__setattr__(self, 'args', args)


class PlanStep(Compute):
    pass


@dataclass(frozen=True)
class Start:
    prepared: Any
    at: Optional[float] = None
    description: Optional[dict] = None


@dataclass(frozen=True)
class Record:
    window: Any
    deadline: float


@dataclass(frozen=True)
class WaitIdle:
    pass
