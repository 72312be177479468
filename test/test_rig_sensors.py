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

"""Potentiometers: 12-bit quantisation over the range, gain/offset, seeded noise."""
from dataclasses import replace
import math

import pytest

from swingfree_ros.rig import Potentiometers, RigParams


@pytest.fixture(scope='module')
def rig():
    return RigParams.default()


def _noiseless(rig, **link):
    pot = replace(rig.link_pot, noise_counts_rms=0.0, **link)
    return replace(rig, link_pot=pot, swing_pot=replace(rig.swing_pot, noise_counts_rms=0.0))


def test_readings_are_quantised_to_the_nearest_count(rig):
    pots = Potentiometers(_noiseless(rig))
    res = rig.link_pot.resolution
    for x in (0.0, 0.1234567, 0.3, 0.59):
        reading, _ = pots.measure(x, 0.0)
        assert abs(reading - x) <= 0.5 * res + 1e-15
        counts = (reading - rig.link_pot.range_min) / res
        assert counts == pytest.approx(round(counts), abs=1e-9)
    _, swing = pots.measure(0.0, math.radians(1.0))
    assert abs(swing - math.radians(1.0)) <= 0.5 * rig.swing_pot.resolution + 1e-15
    assert pots.measure(0.0, 0.0)[1] == 0.0


def test_readings_clip_at_the_range_ends(rig):
    pots = Potentiometers(_noiseless(rig))
    top = rig.link_pot.range_min + (2 ** rig.link_pot.bits - 1) * rig.link_pot.resolution
    assert pots.measure(5.0, 0.0)[0] == pytest.approx(top)
    assert pots.measure(-5.0, 0.0)[0] == pytest.approx(rig.link_pot.range_min)


def test_gain_and_offset_errors(rig):
    pots = Potentiometers(_noiseless(rig, gain_error=0.01, offset=0.002))
    reading, _ = pots.measure(0.3, 0.0)
    assert reading == pytest.approx(0.3 * 1.01 + 0.002, abs=0.5 * rig.link_pot.resolution)


def test_noise_is_seeded_and_of_the_stated_size(rig):
    first = Potentiometers(rig, seed=7)
    again = Potentiometers(rig, seed=7)
    other = Potentiometers(rig, seed=8)
    a = [first.measure(0.2, 0.01) for _ in range(2000)]
    assert a == [again.measure(0.2, 0.01) for _ in range(2000)]
    assert a != [other.measure(0.2, 0.01) for _ in range(2000)]
    first.reset()
    assert first.measure(0.2, 0.01) == a[0]
    res = rig.link_pot.resolution
    counts = [(x - 0.2) / res for x, _ in a]
    mean = sum(counts) / len(counts)
    rms = math.sqrt(sum((c - mean) ** 2 for c in counts) / len(counts))
    # 0.5 count noise plus the uniform quantisation error (1/sqrt(12) count)
    assert rms == pytest.approx(math.sqrt(0.25 + 1 / 12), rel=0.15)
