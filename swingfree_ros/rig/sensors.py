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

"""Potentiometers of the rig: link position and swing angle (paper §4: servo potentiometers).

Each reading is ``value · (1 + gain_error) + offset`` plus Gaussian noise (in counts),
rounded to the nearest of ``2**bits`` counts over [range_min, range_max] and clipped to
the ends.  The noise comes from one seeded ``random.Random`` so a run is reproducible;
plain floats keep a reading at about a microsecond for the 1 kHz node.
"""
import random


class _Channel:
    def __init__(self, pot):
        self.low, self.res = pot.range_min, pot.resolution
        self.top = 2 ** pot.bits - 1
        self.gain, self.offset, self.noise = 1.0 + pot.gain_error, pot.offset, pot.noise_counts_rms

    def read(self, value, gauss):
        counts = (value * self.gain + self.offset - self.low) / self.res
        if self.noise > 0.0:
            counts += gauss(0.0, self.noise)
        k = int(counts + 0.5) if counts > -0.5 else 0
        k = self.top if k > self.top else k
        return self.low + k * self.res


class Potentiometers:
    """The two potentiometers of a :class:`~swingfree_ros.rig.params.RigParams` rig."""

    def __init__(self, params, seed=0):
        self.link = _Channel(params.link_pot)
        self.swing = _Channel(params.swing_pot)
        self.seed = seed
        self._rng = random.Random(seed)

    def reset(self, seed=None):
        """Restart the noise sequence (the same seed gives the same readings)."""
        self.seed = self.seed if seed is None else seed
        self._rng = random.Random(self.seed)

    def measure(self, x, theta):
        """(link position in m, swing angle in rad) as the potentiometers report them."""
        gauss = self._rng.gauss
        return self.link.read(x, gauss), self.swing.read(theta, gauss)
