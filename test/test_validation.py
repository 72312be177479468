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

"""The input checks of foundation.validation: what passes, and the exact refusals."""
import numpy as np
import pytest

from swingfree_ros.foundation.validation import (
    DAMPING_RANGE, TOLERANCE_RANGE, damping_ratio, ei_tolerance, finite, nonnegative, positive,
    positive_number, within)


def refusal(check, *args):
    with pytest.raises(ValueError) as info:
        check(*args)
    return str(info.value)


def test_finite_returns_a_float_and_refuses_what_is_not_a_finite_number():
    assert finite('start', '0.25') == 0.25 and type(finite('start', np.float32(2))) is float
    assert refusal(finite, 'start', 'far') == "start must be a number, got 'far'"
    assert refusal(finite, 'start', None) == 'start must be a number, got None'
    assert refusal(finite, 'period', float('nan')) == 'period must be finite, got nan'
    assert refusal(finite, 'period', '-inf') == 'period must be finite, got -inf'


def test_positive_and_nonnegative_refuse_the_side_they_exclude():
    assert positive('duration', 1e-300) == 1e-300
    assert refusal(positive, 'duration', 0) == 'duration must be > 0, got 0.0'
    assert refusal(positive, 'duration', float('inf')) == 'duration must be finite, got inf'
    assert nonnegative('smoothing', 0) == 0.0
    assert refusal(nonnegative, 'smoothing', -0.1) == 'smoothing must be >= 0, got -0.1'


def test_positive_number_refuses_in_the_callers_words():
    assert positive_number('natural frequency', 4.5) == 4.5
    for bad in (0.0, -1.0, float('nan'), float('inf')):
        assert refusal(positive_number, 'natural frequency', bad) == \
            f'natural frequency must be a positive finite number, got {bad}'
    assert refusal(positive_number, 'min_tau', -1, 'a positive number of seconds') == \
        'min_tau must be a positive number of seconds, got -1'


def test_within_is_closed_and_names_range_and_unit():
    assert within('duration', 1e-3, 1e-3, 1e4, 's') == 1e-3
    assert within('duration', 1e4, 1e-3, 1e4, 's') == 1e4
    assert refusal(within, 'duration', 2e4, 1e-3, 1e4, 's') == \
        'duration 20000 s is outside [0.001, 10000] s'
    assert refusal(within, 'distance', 'x', -1e3, 1e3, 'm').startswith('distance must be a')


def test_damping_range_is_half_open_from_zero_to_one():
    assert DAMPING_RANGE == (0.0, 1.0)
    assert damping_ratio(0) == 0.0 and damping_ratio(np.float64(0.999)) == 0.999
    for bad in (1.0, -1e-12, float('nan'), float('inf')):
        assert refusal(damping_ratio, bad) == f'damping ratio must be in [0, 1), got {bad}'
    assert refusal(damping_ratio, 1.5, 'zeta') == 'zeta must be in [0, 1), got 1.5'
    assert refusal(damping_ratio, 0.5, 'zeta', (0.0, 0.3)) == 'zeta must be in [0, 0.3), got 0.5'


def test_ei_tolerance_range_is_open_from_zero_to_a_half():
    assert TOLERANCE_RANGE == (0.0, 0.5)
    assert ei_tolerance(0.05) == 0.05 and ei_tolerance(0.499) == 0.499
    for bad in (0.0, 0.5, -0.1, float('nan')):
        assert refusal(ei_tolerance, bad) == f'EI tolerance must be in (0, 0.5), got {bad}'
    assert refusal(ei_tolerance, 1.0, 'tolerance') == 'tolerance must be in (0, 0.5), got 1.0'
