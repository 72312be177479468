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

"""Residual swing of a reference input: the project's one definition (docs/design.md §2).

The analogous system of the paper (eq. 6) gives the swing through ``e = xe - y``:

    e'' + 2 zeta w e' + w^2 e = -y''          (zeta = 0: the paper's eq. 4/6)

With ``y'' = 0`` after the move ends at ``T``, ``e`` is a free (decaying) oscillation
``C exp(-zeta w (t - T)) sin(wd (t - T) + phi)``, ``wd = w sqrt(1 - zeta^2)``.  The
residual is the envelope ``C`` at ``T`` divided by that of an unshaped step of the same
distance ``Y`` ending at ``T``.  Solving by convolution and integrating by parts gives

    residual = exp(-zeta w T) |V(p)| / |Y|,   V(p) = int y'(t) exp(-p t) dt,
    p = -zeta w + i wd,

where ``V`` is the Laplace transform of the reference velocity, velocity steps included
(as Dirac terms of y'').  At zeta = 0 this is ``sqrt(e(T)^2 + (e'(T)/w)^2) / Y`` of
docs/design.md §2 and equals the input-shaping literature's "percentage residual
vibration" (Singer & Seering 1990; Singhose, Seering & Singer 1994), also for zeta > 0.
Swing amplitude in rad = residual * |Y| * w^2 / g.  Plans supply ``V`` in closed form
(``Plan.velocity_transform``), so a sweep over 1000 frequency ratios is one numpy call.

The shapers, the ramp split and the stop are designed against these functions; the
sweeps and band widths of ``swingfree_ros.estimation.analysis`` and every consumer of a residual
(metrics, reports, comparisons) are built on them, so there is one formula.
"""
import numpy as np

from swingfree_ros.foundation.validation import damping_ratio


def complex_frequency(omega, zeta=0.0):
    """p = -zeta w + i w sqrt(1 - zeta^2): the free-oscillation pole of the swing."""
    omega = np.asarray(omega, dtype=float)
    return omega * (-zeta + 1j * np.sqrt(1.0 - zeta * zeta))


#: Largest zeta * omega * T the residual is evaluated for.  The transform V(p) grows like
#: e^(zeta w T) while the factor e^(-zeta w T) shrinks it again; a double overflows beyond
#: e^709, and 600 leaves room for the distance and the profiles' own magnitudes.
MAX_DECAY_EXPONENT = 600.0
#: Largest omega * T (rad): at 1e12 rad a double still resolves the phase to 1e-4 rad.
MAX_PHASE_RAD = 1.0e12


def check_evaluable(omega, zeta, duration):
    """ValueError unless the residual of a move of ``duration`` can be evaluated at the
    swing frequencies ``omega`` (finite, >= 0) with damping ``zeta``: within
    MAX_PHASE_RAD and MAX_DECAY_EXPONENT, so no figure overflows into inf or nan."""
    damping_ratio(zeta)
    omega = np.asarray(omega, dtype=float)
    if omega.size == 0:
        return
    if not (np.all(np.isfinite(omega)) and np.min(omega) >= 0.0):
        raise ValueError(f'swing frequencies must be finite and >= 0 rad/s, got '
                         f'{np.min(omega):g}..{np.max(omega):g} rad/s')
    highest = float(np.max(omega))
    if highest * duration > MAX_PHASE_RAD:
        raise ValueError(f'omega {highest:g} rad/s over {duration:g} s is '
                         f'{highest * duration:.3g} rad of swing phase, beyond the '
                         f'{MAX_PHASE_RAD:g} rad a residual can be evaluated for')
    if zeta * highest * duration > MAX_DECAY_EXPONENT:
        raise ValueError(f'the swing decays by exp(-{zeta * highest * duration:.4g}) during '
                         f'the {duration:g} s move (damping {zeta:g}, omega {highest:g} '
                         f'rad/s), beyond the exp(-{MAX_DECAY_EXPONENT:g}) the residual can '
                         'be evaluated for; shorten the move or lower the damping')


def residual_from_transform(transform, duration, distance, omega, zeta=0.0):
    """Residual from a velocity transform ``transform(p)`` of a move ending at ``duration``."""
    check_evaluable(omega, zeta, duration)
    omega = np.asarray(omega, dtype=float)
    p = complex_frequency(omega, zeta)
    return np.abs(transform(p)) * np.exp(-zeta * omega * duration) / abs(distance)


def impulse_transform(amplitudes, times, p):
    """sum_k A_k exp(-p t_k): the transform of an impulse sequence, vectorised over p.

    Long, evenly spaced sequences (grid-based profiles) use Horner's rule in
    z = exp(-p dt): one multiply-add per impulse instead of one complex exponential.
    """
    p = np.asarray(p, dtype=complex)
    times = np.asarray(times, dtype=float)
    amplitudes = np.asarray(amplitudes)  # may be complex (derivatives of a transform)
    if times.size > 16:
        steps = np.diff(times)
        if np.ptp(steps) <= 1e-12 * max(abs(steps[0]), 1e-300):
            z = np.exp(-p * steps[0])
            total = np.zeros_like(p)
            for amplitude in amplitudes[::-1]:
                total = total * z + amplitude
            return total * np.exp(-p * times[0])
    return (np.exp(-p[..., None] * times) * amplitudes).sum(axis=-1)


def impulse_residual(amplitudes, times, omega, zeta=0.0):
    """Residual of an impulse sequence alone (a shaped unit step): Singhose's V(w, zeta)."""
    times = np.asarray(times, dtype=float)
    return residual_from_transform(lambda p: impulse_transform(amplitudes, times, p),
                                   times[-1], 1.0, omega, zeta)


def residual(plan, omega, zeta=0.0):
    """Residual swing of ``plan`` for swing frequency omega, as a fraction of an unshaped
    step of ``plan.reference_distance`` (a point-to-point move's distance)."""
    return residual_from_transform(plan.velocity_transform, plan.duration,
                                   plan.reference_distance, omega, zeta)
