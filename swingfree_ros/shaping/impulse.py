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

"""Impulse shapers as small pure functions ``(omega, zeta[, tolerance]) -> (amplitudes, times)``.

Amplitudes are positive and sum to 1; times start at 0 (seconds).  ``SHAPERS`` lists one
``Shaper`` record per shaper (its function, description, whether it is exact at the
design frequency, the damping and tolerance ranges it is designed for); ``shaper(name,
...)`` checks the inputs against those ranges and calls the function, which takes them
as checked.  Sources:

* ZV (the paper's two-impulse sequence, section 3.2; Singer & Seering 1990), ZVD and ZVDD
  (Singer & Seering 1990): ``A_k ~ binomial(n, k) K^k``, ``t_k = k pi / wd``,
  ``K = exp(-zeta pi / sqrt(1 - zeta^2))``.
* MZV (the "modified ZV" offered by printer firmware such as Klipper): three impulses 3/8 of
  a damped period apart, undamped amplitudes ``[1 - 1/sqrt2, sqrt2 - 1, 1 - 1/sqrt2]``
  (the phasors at 0, 3pi/4, 3pi/2 cancel).
  These equally spaced shapers stay exact with damping when ``t_k = phi_k / wd`` and
  ``A_k ~ c_k exp(-zeta w t_k)``: the residual sum then reduces to the undamped one.
* EI, 2-hump EI, 3-hump EI (Singhose, Seering & Singer 1994, "Residual vibration reduction
  using vector diagrams to generate shaping inputs", ASME J. Mech. Des. 116; Singhose,
  Porter, Tuttle & Singer 1997, "Vibration reduction using multi-hump input shapers",
  ASME J. Dyn. Syst. Meas. Control 119): undamped closed forms.  With damping the
  defining conditions of those papers (residual = tolerance with zero slope at each hump,
  zero residual at the notches between humps, one hump or notch at the design frequency)
  are solved numerically, starting from the undamped solution.
"""
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable, Optional, Tuple

import numpy as np
from scipy.optimize import fsolve

from swingfree_ros.foundation.validation import (
    DAMPING_RANGE, TOLERANCE_RANGE, damping_ratio, ei_tolerance, positive_number)
from swingfree_ros.shaping.residual import impulse_residual, impulse_transform, complex_frequency


def _equally_spaced(omega, zeta, weights, phase_step):
    """Exact damped form of an undamped shaper with impulses ``phase_step`` apart."""
    wd = omega * np.sqrt(1.0 - zeta * zeta)
    times = np.arange(len(weights)) * phase_step / wd
    amplitudes = np.asarray(weights, dtype=float) * np.exp(-zeta * omega * times)
    return amplitudes / amplitudes.sum(), times


def zv(omega, zeta=0.0):
    """Zero vibration: two impulses half a damped period apart (paper section 3.2)."""
    return _equally_spaced(omega, zeta, [1.0, 1.0], np.pi)


def zvd(omega, zeta=0.0):
    """Zero vibration and derivative: three impulses, one damped period long."""
    return _equally_spaced(omega, zeta, [1.0, 2.0, 1.0], np.pi)


def zvdd(omega, zeta=0.0):
    """ZV with zero first and second derivative: four impulses, 1.5 damped periods."""
    return _equally_spaced(omega, zeta, [1.0, 3.0, 3.0, 1.0], np.pi)


def mzv(omega, zeta=0.0):
    """Three impulses 3/8 damped period apart: 0.75 periods, between ZV and ZVD."""
    a = 1.0 - 1.0 / np.sqrt(2.0)
    return _equally_spaced(omega, zeta, [a, np.sqrt(2.0) - 1.0, a], 0.75 * np.pi)


def _ei_undamped(v):
    return np.array([(1 + v) / 4, (1 - v) / 2, (1 + v) / 4]), np.array([0.0, 0.5, 1.0])


def _ei2_undamped(v):
    x = (v * v * (np.sqrt(1 - v * v) + 1)) ** (1.0 / 3.0)
    a1 = (3 * x * x + 2 * x + 3 * v * v) / (16 * x)
    return np.array([a1, 0.5 - a1, 0.5 - a1, a1]), np.array([0.0, 0.5, 1.0, 1.5])


def _ei3_undamped(v):
    a1 = (1 + 3 * v + 2 * np.sqrt(2 * (v * v + v))) / 16
    a2 = (1 - v) / 4
    return np.array([a1, a2, 1 - 2 * (a1 + a2), a2, a1]), np.array([0.0, 0.5, 1.0, 1.5, 2.0])


# Per EI shaper: undamped closed form (times in periods), what sits at the design
# frequency, and how many notches and humps lie beside it.  Unknowns (n-1 amplitudes,
# n-1 times, the side frequencies) match the equations (two per notch, two per hump).
_EI_FAMILY = {
    'ei': (_ei_undamped, 'hump', 2, 0),
    'ei2': (_ei2_undamped, 'notch', 2, 2),
    'ei3': (_ei3_undamped, 'hump', 4, 2),
}


def _extrema_near_one(amplitudes, times, zeta):
    """Local minima (notches) and maxima (humps) of the residual near ratio 1, not at 1."""
    grid = np.linspace(0.2, 1.8, 3201)
    res = impulse_residual(amplitudes, times, grid, zeta)
    inner = slice(1, -1)
    minima = grid[inner][(res[inner] < res[:-2]) & (res[inner] < res[2:])]
    maxima = grid[inner][(res[inner] > res[:-2]) & (res[inner] > res[2:])]
    return ([w for w in minima if abs(w - 1.0) > 0.02], [w for w in maxima if abs(w - 1.0) > 0.02])


_ZETA_STEP = 0.02


def _unpack(x, n, k_notch):
    amps = np.append(x[:n - 1], 1.0 - np.sum(x[:n - 1]))
    times = np.concatenate([[0.0], x[n - 1:2 * n - 2]])
    return amps, times, x[2 * n - 2:2 * n - 2 + k_notch], x[2 * n - 2 + k_notch:]


@lru_cache(maxsize=256)
def _ei_solution(kind, zeta, tolerance):
    """Unknowns (amplitudes, times, notch and hump frequencies) for omega = 1.

    Undamped: the closed form.  Damped: Newton-type solve continued from the solution at
    the next lower multiple of 0.02 in zeta, down to the undamped one.
    """
    undamped, centre, k_notch, k_humps = _EI_FAMILY[kind]
    amps0, periods = undamped(tolerance)
    n = len(amps0)
    if zeta == 0.0:
        times0 = 2 * np.pi * periods
        notches, humps = _extrema_near_one(amps0, times0, 0.0)
        notches = sorted(notches, key=lambda w: abs(w - 1))[:k_notch]
        humps = sorted(humps, key=lambda w: abs(w - 1))[:k_humps]
        return tuple(np.concatenate([amps0[:-1], times0[1:], sorted(notches), sorted(humps)]))
    previous = max(0.0, round(_ZETA_STEP * np.floor((zeta - 1e-9) / _ZETA_STEP), 10))
    x0 = np.array(_ei_solution(kind, previous, tolerance))

    c = complex_frequency(1.0, zeta)

    def hump_equations(amps, times, w):
        # d/dw ln(residual) = Re(S'/S) - zeta T with S(w) = sum A exp(-c w t).
        value = impulse_transform(amps, times, c * w)
        slope = impulse_transform(-c * amps * times, times, c * w)
        return [impulse_residual(amps, times, w, zeta) - tolerance,
                (slope / value).real - zeta * times[-1]]

    def equations(x):
        amps, times, notch_w, hump_w = _unpack(x, n, k_notch)
        eqs = []
        for w in list(notch_w) + ([1.0] if centre == 'notch' else []):
            value = impulse_transform(amps, times, complex_frequency(w, zeta))
            eqs += [value.real, value.imag]
        for w in list(hump_w) + ([1.0] if centre == 'hump' else []):
            eqs += hump_equations(amps, times, w)
        return eqs

    x, _, ok, _ = fsolve(equations, x0, full_output=True, xtol=1e-13)
    amps, times, _, _ = _unpack(x, n, k_notch)
    if ok != 1 or np.max(np.abs(equations(x))) > 1e-9 or np.any(amps <= 0) \
            or np.any(np.diff(times) <= 0):
        raise _NoSolution(previous)
    return tuple(x)


class _NoSolution(Exception):
    """The continuation in zeta failed; ``last`` is the last damping ratio solved."""

    def __init__(self, last):
        super().__init__(last)
        self.last = last


def _ei_family(kind, omega, zeta, tolerance):
    try:
        solution = _ei_solution(kind, float(zeta), float(tolerance))
    except _NoSolution as failure:
        others = 'zvd/zvdd' if kind == 'ei' else 'zvd/zvdd or ei'
        raise ValueError(f'{kind} shaper (tolerance {tolerance:g}) has no solution for damping '
                         f'ratio {zeta:g}: its defining conditions cannot be met beyond about '
                         f'{failure.last:g} (use {others} for heavier damping)') from None
    amps, times, _, _ = _unpack(np.array(solution), len(_EI_FAMILY[kind][0](tolerance)[0]),
                                _EI_FAMILY[kind][2])
    return amps, times / omega


def ei(omega, zeta=0.0, tolerance=0.05):
    """Extra-insensitive: residual = tolerance at the design, notches either side."""
    return _ei_family('ei', omega, zeta, tolerance)


def ei2(omega, zeta=0.0, tolerance=0.05):
    """Two-hump EI: a notch at the design frequency between two humps at the tolerance."""
    return _ei_family('ei2', omega, zeta, tolerance)


def ei3(omega, zeta=0.0, tolerance=0.05):
    """Three-hump EI: humps at the tolerance at and either side of the design frequency."""
    return _ei_family('ei3', omega, zeta, tolerance)


@dataclass(frozen=True)
class Shaper:
    """One impulse shaper: how it is built, what it is, the inputs it is designed for.

    ``build(omega, zeta[, tolerance]) -> (amplitudes, times)`` takes checked inputs;
    :meth:`impulses` checks them against the shaper's ranges first.  ``exact``: zero
    residual at the design frequency (the EI and 3-hump EI shapers leave the tolerance
    there by design).  ``tolerance_range`` is None for a shaper without a tolerance.
    """

    name: str
    build: Callable
    description: str
    exact: bool
    damping_range: Tuple[float, float] = DAMPING_RANGE
    tolerance_range: Optional[Tuple[float, float]] = None

    @property
    def takes_tolerance(self):
        """Whether the shaper is designed for a residual tolerance (the EI family)."""
        return self.tolerance_range is not None

    def impulses(self, omega, zeta=0.0, tolerance=0.05):
        """(amplitudes, times) for swing frequency ``omega`` (rad/s) and damping ``zeta``;
        ``tolerance`` is used only by a shaper that takes one."""
        omega = positive_number('natural frequency', omega)
        zeta = damping_ratio(zeta, valid=self.damping_range)
        if not self.takes_tolerance:
            return self.build(omega, zeta)
        return self.build(omega, zeta, ei_tolerance(tolerance, valid=self.tolerance_range))


#: name -> Shaper, in the order the methods list them.
SHAPERS = {entry.name: entry for entry in (
    Shaper('zv', zv, 'ZV: two impulses, +0.5 period (the paper\'s sequence)', exact=True),
    Shaper('mzv', mzv, 'MZV: three impulses 3/8 period apart, +0.75 period', exact=True),
    Shaper('zvd', zvd, 'ZVD: three impulses, +1 period, robust to frequency error', exact=True),
    Shaper('zvdd', zvdd, 'ZVDD: four impulses, +1.5 periods, more robust', exact=True),
    Shaper('ei', ei, 'EI: three impulses, +1 period, residual <= tolerance over a wide band',
           exact=False, tolerance_range=TOLERANCE_RANGE),
    Shaper('ei2', ei2, '2-hump EI: four impulses, +1.5 periods, wider band', exact=True,
           tolerance_range=TOLERANCE_RANGE),
    Shaper('ei3', ei3, '3-hump EI: five impulses, +2 periods, widest band', exact=False,
           tolerance_range=TOLERANCE_RANGE),
)}


def shaper(name, omega, zeta=0.0, tolerance=0.05):
    """(amplitudes, times) of the named shaper, its inputs checked (Shaper.impulses)."""
    if name not in SHAPERS:
        raise ValueError(f'unknown shaper {name!r}; choose one of {", ".join(SHAPERS)}')
    return SHAPERS[name].impulses(omega, zeta, tolerance)
