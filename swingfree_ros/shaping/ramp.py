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

"""Method 1 of the paper: a ramp superimposed on a base profile (section 3.1).

The move is ``Y1 base(t/tau) + Y2 t/tau`` with ``Y1 + Y2 = Y``.  Its velocity transform is
``Y1 L_base(p tau) + Y2 L_ramp(p tau)``; zero residual needs this to vanish at the swing
pole p.  For a base whose velocity is symmetric about tau/2 both transforms carry the
phase ``exp(-p tau / 2)`` and, undamped, the ratio is real, so

    Y1 = -Y L_ramp / (L_base - L_ramp)

is exact; for the cycloid it is the paper's eq. 12, ``Y1 = Y (1 - (tn/tau)^2)``.  With
damping the ratio is complex and no real split cancels the swing exactly; the real Y1 of
least residual is used instead (the residual it leaves is reported by the plan).
"""
import numpy as np

from swingfree_ros.shaping.residual import complex_frequency
from swingfree_ros.shaping.profiles import PROFILES


def _least_residual_split(distance, s, base):
    a = complex(PROFILES[base].laplace(s))
    b = complex(PROFILES['ramp'].laplace(s))
    d = a - b
    return np.real(-distance * b * np.conj(d)) / abs(d) ** 2, abs(d)


def ramp_split(base, distance, tau, omega, zeta=0.0):
    """Y1 (the base profile's share of ``distance``) of a swing-free ramp + base move."""
    s = complex_frequency(omega, zeta) * tau
    y1, gap = _least_residual_split(distance, s, base)
    if gap < 1e-9:
        # Both transforms vanish together (cycloid with tau = k periods, k >= 2): every
        # split is swing-free; take the continuous limit (eq. 12 for the cycloid).
        h = 1e-5
        y1 = 0.5 * (_least_residual_split(distance, s * (1 + h), base)[0]
                    + _least_residual_split(distance, s * (1 - h), base)[0])
    return float(y1)
