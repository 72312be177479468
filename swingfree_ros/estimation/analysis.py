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

"""Residual swing of a planned reference across frequencies: sweeps and band widths.

Built on the one residual definition, :mod:`swingfree_ros.shaping.residual` (derivation
there); ``residual``, ``impulse_residual``, ``impulse_transform`` and
``complex_frequency`` are that module's functions, offered here with the sweeps.
"""
import numpy as np
from scipy.optimize import brentq

from swingfree_ros.foundation.physics import GRAVITY, swing_per_deflection
from swingfree_ros.shaping.residual import (  # noqa: F401 (the residual API, one definition)
    check_evaluable, complex_frequency, impulse_residual, impulse_transform, residual)


def residual_vs_ratio(plan, ratios, zeta=None):
    """Residual at w' = ratio * w_n (the plan's design frequency); the paper's Figs 6, 9, 10.

    ``zeta`` defaults to the plan's design damping ratio.
    """
    zeta = plan.damping if zeta is None else zeta
    ratios = np.asarray(ratios, dtype=float)
    if ratios.size:     # checked before the product, which would overflow with a warning
        check_evaluable([float(np.min(ratios)) * plan.omega_n,
                         float(np.max(ratios)) * plan.omega_n], zeta, plan.duration)
    return residual(plan, ratios * plan.omega_n, zeta)


def band_width(curve, tolerance=0.05, span=(0.2, 3.0), points=2801):
    """Ratio interval (low, high) around 1 where ``curve(ratio) <= tolerance``.

    ``curve`` maps an array of frequency ratios to residuals.  The boundaries are refined
    with Brent's method; a tiny relative slack keeps shapers whose hump touches the
    tolerance at the design (EI, 3-hump EI) counted as inside.  Returns ``(nan, nan)`` when
    the residual at ratio 1 is above the tolerance; an edge beyond ``span`` is reported as
    the end of ``span``.
    """
    limit = tolerance * (1.0 + 1e-7)
    if curve(np.array([1.0]))[0] > limit:
        return float('nan'), float('nan')
    grid = np.linspace(span[0], span[1], points)
    over = curve(grid) > limit
    centre = int(np.searchsorted(grid, 1.0))
    below = np.nonzero(over[:centre])[0]
    above = np.nonzero(over[centre:])[0]

    def edge(a, b):
        return brentq(lambda r: curve(np.array([r]))[0] - limit, a, b, xtol=1e-12)

    low = edge(grid[below[-1]], grid[below[-1] + 1]) if below.size else span[0]
    high = edge(grid[centre + above[0] - 1], grid[centre + above[0]]) if above.size \
        else span[1]
    return float(low), float(high)


def plan_band_width(plan, tolerance=0.05, zeta=None):
    """band_width of a plan's residual vs frequency ratio."""
    return band_width(lambda r: residual_vs_ratio(plan, r, zeta), tolerance)


def swing_amplitude_deg(residual_value, distance, omega, g=GRAVITY):
    """Swing angle amplitude (degrees) of a residual (docs/design.md §2:
    theta = res |Y| w^2 / g)."""
    return np.degrees(np.asarray(residual_value) * abs(distance) * swing_per_deflection(omega, g))
