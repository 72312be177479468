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

"""Checks of the numbers a caller hands in: finite, positive, within a range, a damping
ratio, an EI tolerance.

Each check returns the value as a float or raises ValueError naming the value as the
caller calls it (``'<name> must be <requirement>, got <value>'``), so a refusal reads
the same whichever module made it.  The damping range and the EI tolerance range are
defined here once; the shapers, the moves, the stop and the metrics check against them.
"""
import math

#: Damping ratios a free swing oscillates with: [low, high).
DAMPING_RANGE = (0.0, 1.0)
#: Residual tolerances an extra-insensitive shaper can be designed for: (low, high).
TOLERANCE_RANGE = (0.0, 0.5)


def finite(name, value):
    """``value`` as a float; ValueError if it is not a number or not finite."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a number, got {value!r}') from None
    if not math.isfinite(number):
        raise ValueError(f'{name} must be finite, got {number}')
    return number


def positive(name, value):
    """A finite number > 0 (ValueError says which of the three it is not)."""
    number = finite(name, value)
    if number <= 0.0:
        raise ValueError(f'{name} must be > 0, got {number}')
    return number


def nonnegative(name, value):
    """A finite number >= 0 (ValueError says which of the three it is not)."""
    number = finite(name, value)
    if number < 0.0:
        raise ValueError(f'{name} must be >= 0, got {number}')
    return number


def positive_number(name, value, requirement='a positive finite number'):
    """A finite number > 0, refused in one sentence: ``<name> must be <requirement>``."""
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f'{name} must be {requirement}, got {value}')
    return float(value)


def within(name, value, low, high, unit):
    """A finite number in [low, high]; the refusal names the range and the unit."""
    number = finite(name, value)
    if not low <= number <= high:
        raise ValueError(f'{name} {number:g} {unit} is outside [{low:g}, {high:g}] {unit}')
    return number


def damping_ratio(value, name='damping ratio', valid=DAMPING_RANGE):
    """A damping ratio in ``valid`` (half-open, [0, 1) by default: the swing oscillates)."""
    low, high = valid
    if not (math.isfinite(value) and low <= value < high):
        raise ValueError(f'{name} must be in [{low:g}, {high:g}), got {value}')
    return float(value)


def ei_tolerance(value, name='EI tolerance', valid=TOLERANCE_RANGE):
    """An EI shaper's residual tolerance in ``valid`` (open, (0, 0.5) by default)."""
    low, high = valid
    if not (math.isfinite(value) and low < value < high):
        raise ValueError(f'{name} must be in ({low:g}, {high:g}), got {value}')
    return float(value)
