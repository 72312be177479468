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

"""Identify the swing's natural frequency ωn and damping ratio ζ from a potentiometer signal.

The paper (Alici et al. 2000, §3) assumes ωn is known exactly; a new load, hook or
length changes it.  The estimator fits the free response of the linearised swing
(paper eq. 4 with a viscous term, i.e. the impulse response of eq. 13)

    θ(t) = c + exp(−σ s) (A cos ωd s + B sin ωd s),   s = t − t0,
    ωn = sqrt(ωd² + σ²),  ζ = σ / ωn,

by nonlinear least squares (scipy.optimize.least_squares).  The offset ``c`` absorbs a
potentiometer zero error.  The start values come from the peak of a Hann-windowed,
zero-padded spectrum refined by a small variable-projection grid (for each trial
(ωd, σ) the linear parameters A, B, c are solved exactly), so one cycle of data is
enough to converge.  A recording with gaps in its stamps (a paused simulation, lost
samples) is fitted per gap-free segment with shared ωn, ζ and c and a phase of its own
(metrics.segments), so a gap never shifts the phase of what follows.  Uncertainty: the
Gauss-Newton covariance s²(JᵀJ)⁻¹, inflated by the residual's autocorrelation (12-bit
quantisation makes the residual far from white), propagated to (ωn, ζ).  A real pendulum
swings slower at large amplitude (T ≈ T0 (1 + θ0²/16), the first term of the
elliptic-integral series); the fit's frequency is corrected by that term (0.07 % at 6°), and
the identification move (swingfree_ros.estimation.identification) aims at a few degrees so
the higher terms vanish.  :class:`TrustPolicy` says when an estimate is good enough to shape
with.  Beside the fit: the swing at a known frequency (:func:`measure_swing`), the start of the
free swing in a recording (:func:`free_swing_start`), the link's lag behind its setpoint
(:func:`tracking_lag`) and a window that collects swing samples one by one
(:class:`SwingWindow`).
"""
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from swingfree_ros.estimation.analysis import complex_frequency
from swingfree_ros.estimation.metrics import longest_segment, segments, swing_basis

#: plausible swing frequencies (rad/s): periods from about 0.3 s to 6 s.
OMEGA_RANGE = (1.0, 20.0)
#: plausible damping ratios of a pendulum on a pivot.
ZETA_RANGE = (-0.01, 0.3)


@dataclass(frozen=True)
class TrustPolicy:
    """Thresholds of the trust verdict (defaults match the project's accuracy targets)."""

    min_cycles: float = 0.75
    min_amplitude_counts: float = 10.0
    min_fit_r2: float = 0.95
    max_omega_rel_std: float = 0.0025
    max_zeta_std: float = 0.005
    omega_range: tuple = OMEGA_RANGE
    zeta_range: tuple = ZETA_RANGE


@dataclass(frozen=True)
class SwingEstimate:
    """Result of :func:`estimate_swing`; ``trusted`` is False with ``reasons`` saying why."""

    omega_n: float
    zeta: float
    omega_n_std: float
    zeta_std: float
    amplitude: float
    offset: float
    cycles: float
    r2: float
    rms_residual: float
    quantum: float
    t_from: float
    t_to: float
    samples: int
    reasons: tuple = field(default_factory=tuple)
    #: the fitted free swing θ − c = e^{−σ s}(A cos ωd s + B sin ωd s), s = t − t_from,
    #: of the last gap-free segment: (A, B, ωd, σ), to extrapolate the swing's phase
    #: (:func:`plan_swing_cancel`).
    fit: tuple = (0.0, 0.0, 0.0, 0.0)

    @property
    def trusted(self):
        return not self.reasons

    @property
    def period(self):
        return 2.0 * np.pi / self.omega_n

    def swing_at(self, t):
        """(θ − offset, θ') of the fitted free swing at time t (rad, rad/s)."""
        a, b, omega_d, sigma = self.fit
        s = t - self.t_from
        decay = np.exp(-sigma * s)
        c, n = np.cos(omega_d * s), np.sin(omega_d * s)
        theta = decay * (a * c + b * n)
        rate = decay * ((b * omega_d - a * sigma) * c - (a * omega_d + b * sigma) * n)
        return float(theta), float(rate)

    @property
    def zeta_for_shaping(self):
        """ζ clipped at 0: a slightly negative fit of an undamped swing is noise."""
        return max(0.0, self.zeta)

    def summary(self):
        """JSON-ready dict."""
        return {
            'omega_n': self.omega_n, 'omega_n_std': self.omega_n_std,
            'period': self.period, 'zeta': self.zeta, 'zeta_std': self.zeta_std,
            'amplitude_rad': self.amplitude, 'amplitude_deg': float(np.degrees(self.amplitude)),
            'offset_rad': self.offset, 'cycles': self.cycles, 'r2': self.r2,
            'rms_residual_rad': self.rms_residual, 'quantum_rad': self.quantum,
            't_from': self.t_from, 't_to': self.t_to, 'samples': self.samples,
            'trusted': self.trusted, 'reasons': list(self.reasons),
        }

    def describe(self):
        """One human-readable line."""
        verdict = 'trusted' if self.trusted else 'NOT trusted: ' + '; '.join(self.reasons)
        return (f'omega_n = {self.omega_n:.4f} ± {self.omega_n_std:.4f} rad/s '
                f'(period {self.period:.4f} s), zeta = {self.zeta:.4f} ± {self.zeta_std:.4f}, '
                f'amplitude {np.degrees(self.amplitude):.2f} deg, {self.cycles:.1f} cycles, '
                f'R² {self.r2:.4f} — {verdict}')


def _validate_signal(t, theta):
    t = np.asarray(t, dtype=float)
    theta = np.asarray(theta, dtype=float)
    if t.ndim != 1 or t.shape != theta.shape:
        raise ValueError(f'time and swing signal must be 1-D of equal length, got shapes '
                         f'{t.shape} and {theta.shape}')
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(theta))):
        raise ValueError('time and swing signal must be finite')
    if t.size >= 2 and np.any(np.diff(t) <= 0):
        raise ValueError('time stamps must be strictly increasing')
    return t, theta


def _quantum(theta):
    """Typical (median) spacing of the signal's levels: the count size if it is gridded."""
    levels = np.unique(theta)
    steps = np.diff(levels)
    steps = steps[steps > 1e-12 * max(1.0, float(np.max(np.abs(levels))))]
    return float(np.median(steps)) if steps.size else 0.0


def _uniform(s, x):
    """Resample onto a uniform grid (bags have jitter) for the spectral seed."""
    dt = float(np.median(np.diff(s)))
    grid = np.arange(0.0, s[-1] + 0.5 * dt, dt)
    return grid, np.interp(grid, s, x), dt


def _spectral_peak(s, x, omega_range):
    """Frequency (rad/s) of the windowed, zero-padded spectrum's peak inside omega_range."""
    _, xu, dt = _uniform(s, x - np.median(x))
    window = np.hanning(xu.size)
    n_fft = 1 << int(np.ceil(np.log2(max(xu.size, 16) * 16)))
    spectrum = np.abs(np.fft.rfft((xu - np.mean(xu)) * window, n_fft))
    omega = 2.0 * np.pi * np.fft.rfftfreq(n_fft, dt)
    inside = np.flatnonzero((omega >= omega_range[0]) & (omega <= omega_range[1]))
    if inside.size < 3:
        raise ValueError(f'sample rate too low for the omega range {omega_range} rad/s')
    k = inside[np.argmax(spectrum[inside])]
    if 0 < k < spectrum.size - 1:
        a, b, c = spectrum[k - 1], spectrum[k], spectrum[k + 1]
        denom = a - 2.0 * b + c
        shift = 0.5 * (a - c) / denom if denom != 0 else 0.0
        return float(omega[k] + shift * (omega[1] - omega[0]))
    return float(omega[k])


def _seed(s, x, omega_peak, segment):
    """Variable-projection grid around the spectral peak: best (ωd, σ, A_0, B_0, ..., c)."""
    best = None
    for omega_d in omega_peak * np.geomspace(0.6, 1.6, 41):
        for zeta in (0.0, 0.02, 0.05, 0.1, 0.2):
            sigma = zeta * omega_d
            basis = swing_basis(s, omega_d, sigma, segment)
            coef, *_ = np.linalg.lstsq(basis, x, rcond=None)
            cost = float(np.sum((basis @ coef - x) ** 2))
            if best is None or cost < best[0]:
                best = (cost, np.concatenate(([omega_d, sigma], coef)))
    return best[1]


def _model(p, s, segment):
    """θ(s) for p = (ωd, σ, A_0, B_0, ..., c): the linear coefficients of swing_basis."""
    return swing_basis(s, p[0], p[1], segment) @ p[2:]


def _effective_samples(r):
    """Sample count corrected for residual autocorrelation (sum of ρ_k to its first zero)."""
    r = r - np.mean(r)
    n = r.size
    var = float(np.dot(r, r))
    if var == 0.0:
        return float(n)
    n_fft = 1 << int(np.ceil(np.log2(2 * n)))
    f = np.fft.rfft(r, n_fft)
    rho = np.fft.irfft(f * np.conj(f), n_fft)[:n] / var
    stop = np.flatnonzero(rho <= 0.0)
    lag_end = int(stop[0]) if stop.size else n
    tau_int = 1.0 + 2.0 * float(np.sum(rho[1:lag_end]))
    return max(1.0, n / max(1.0, tau_int))


def estimate_swing(t, theta, t_from=None, t_to=None, quantum=None, policy=None,
                   amplitude_correction=True):
    """Estimate ωn (rad/s) and ζ from a free swing oscillation θ(t) (rad).

    ``t_from``/``t_to`` select the free-oscillation window (default: all of it); use the
    end of the exciting move (:func:`free_swing_start`).  ``quantum`` is the
    potentiometer's count size in rad (default: inferred from the signal's levels).
    ``amplitude_correction`` turns the fitted frequency into the small-swing ωn.
    Raises ValueError for unusable input; a poor but computable estimate is returned
    with ``trusted`` False and the reasons.
    """
    policy = policy or TrustPolicy()
    t, theta = _validate_signal(t, theta)
    lo = t[0] if t_from is None else float(t_from)
    hi = t[-1] if t_to is None else float(t_to)
    keep = (t >= lo) & (t <= hi)
    if np.count_nonzero(keep) < 20:
        raise ValueError(f'need at least 20 samples in the window [{lo:.3f}, {hi:.3f}] s, '
                         f'got {np.count_nonzero(keep)}')
    segment = segments(t[keep])
    keep[keep] = segment >= 0
    segment = segment[segment >= 0]
    if segment.size < 20:
        raise ValueError('need at least 20 samples in gap-free stretches of the window, got '
                         f'{segment.size}')
    s = t[keep] - t[keep][0]
    x = theta[keep]
    q = _quantum(x) if quantum is None else float(quantum)
    if not 0.0 <= q <= 2.0 * np.pi:     # a count wider than a full turn is not a count
        raise ValueError(f'quantum must be in [0, 2 pi] rad, got {q}')
    if np.ptp(x) == 0.0:
        raise ValueError('swing signal is constant in the window: nothing to identify')
    longest = segment == longest_segment(segment)
    omega_peak = _spectral_peak(s[longest] - s[longest][0], x[longest], policy.omega_range)
    p0 = _seed(s, x, omega_peak, segment)
    scale = np.concatenate(([p0[0], p0[0]], np.full(p0.size - 2, np.ptp(x))))
    fit = least_squares(lambda p: _model(p, s, segment) - x, p0, x_scale=scale, method='lm')
    omega_d, sigma = abs(fit.x[0]), fit.x[1]
    c = fit.x[-1]
    k = longest_segment(segment)
    a, b = fit.x[2 + 2 * k], fit.x[3 + 2 * k]
    a_last, b_last = fit.x[-3], fit.x[-2]
    residual = fit.fun
    n = s.size
    dof = max(1, n - fit.x.size)
    ssr = float(np.dot(residual, residual))
    sst = float(np.sum((x - np.mean(x)) ** 2))
    r2 = 1.0 - ssr / sst if sst > 0 else 0.0
    jac = fit.jac
    try:
        cov = np.linalg.inv(jac.T @ jac) * ssr / dof * (n / _effective_samples(residual))
    except np.linalg.LinAlgError:
        cov = np.full((fit.x.size, fit.x.size), np.inf)
    amplitude = float(np.hypot(a, b))
    omega_n = float(np.hypot(omega_d, sigma))
    zeta = float(sigma / omega_n)
    if amplitude_correction:
        # a pendulum swings slower at amplitude θ0: T ≈ T0 (1 + θ0²/16); use the mean
        # amplitude over the window so ωn is the small-swing value the shapers need
        mean_amplitude = amplitude * float(np.mean(np.exp(-sigma * s)))
        omega_n *= 1.0 + mean_amplitude ** 2 / 16.0
    grad_w = np.array([omega_d / omega_n, sigma / omega_n])
    grad_z = np.array([-sigma * omega_d / omega_n ** 3, omega_d ** 2 / omega_n ** 3])
    sub = cov[0:2, 0:2]
    omega_std = float(np.sqrt(max(0.0, grad_w @ sub @ grad_w)))
    zeta_std = float(np.sqrt(max(0.0, grad_z @ sub @ grad_z)))
    span = float(np.sum(np.diff(s)[np.diff(segment) == 0])) + float(np.median(np.diff(s)))
    cycles = float(omega_d * span / (2.0 * np.pi))
    reasons = _verdict(policy, omega_n, zeta, omega_std, zeta_std, amplitude, cycles, r2, q)
    return SwingEstimate(
        omega_n=omega_n, zeta=zeta, omega_n_std=omega_std, zeta_std=zeta_std,
        amplitude=amplitude, offset=float(c), cycles=cycles, r2=float(r2),
        rms_residual=float(np.sqrt(ssr / n)), quantum=q, t_from=float(t[keep][0]),
        t_to=float(t[keep][-1]), samples=int(n), reasons=tuple(reasons),
        fit=(float(a_last), float(b_last), float(omega_d), float(sigma)))


def _verdict(policy, omega_n, zeta, omega_std, zeta_std, amplitude, cycles, r2, quantum):
    reasons = []
    if cycles < policy.min_cycles:
        reasons.append(f'too few cycles: {cycles:.2f} < {policy.min_cycles:g} '
                       '(record the free swing longer)')
    if quantum > 0 and amplitude < policy.min_amplitude_counts * quantum:
        reasons.append(f'amplitude too small vs quantisation: {amplitude / quantum:.1f} counts '
                       f'< {policy.min_amplitude_counts:g} (excite the swing more)')
    if r2 < policy.min_fit_r2:
        reasons.append(f'poor fit: R² {r2:.3f} < {policy.min_fit_r2:g} '
                       '(not a free damped oscillation?)')
    w_lo, w_hi = policy.omega_range
    if not w_lo <= omega_n <= w_hi:
        reasons.append(f'omega_n {omega_n:.3f} rad/s outside the plausible range '
                       f'[{w_lo:g}, {w_hi:g}]')
    z_lo, z_hi = policy.zeta_range
    if not z_lo <= zeta <= z_hi:
        reasons.append(f'zeta {zeta:.4f} outside the plausible range [{z_lo:g}, {z_hi:g}]')
    if not omega_std <= policy.max_omega_rel_std * omega_n:
        reasons.append(f'omega_n too uncertain: ±{100 * omega_std / omega_n:.2f} % '
                       f'> ±{100 * policy.max_omega_rel_std:g} %')
    if not zeta_std <= policy.max_zeta_std:
        reasons.append(f'zeta too uncertain: ±{zeta_std:.4f} > ±{policy.max_zeta_std:g}')
    return reasons


#: the link is at rest within this of its final position (m): where a free swing starts.
FREE_SWING_TOLERANCE_M = 1e-3


def free_swing_start(t, link, tolerance=FREE_SWING_TOLERANCE_M, settle=0.05):
    """Time after which the link stays within ``tolerance`` (m) of its final position.

    The swing after that is a free oscillation; ``settle`` (s) skips the last
    controller transient.  Used when a recording has no move metadata.
    """
    t, link = _validate_signal(t, link)
    if tolerance <= 0:
        raise ValueError(f'tolerance must be > 0 m, got {tolerance}')
    moving = np.flatnonzero(np.abs(link - link[-1]) > tolerance)
    start = t[0] if moving.size == 0 else t[min(moving[-1] + 1, t.size - 1)]
    return float(start + settle)


#: a lag beyond this (s) is not a position loop's: a clock or stamping problem.
MAX_LAG_S = 0.2


def tracking_lag(t, link, plan, move_start, resolution=1e-3):
    """How late (s) the measured link follows the setpoint of ``plan`` started at ``move_start``.

    The shift d (and offset) that best fits x(t) = x_ref(t − d) + b in least squares, on a
    ``resolution`` grid within ±MAX_LAG_S refined by a parabola: the low-frequency group
    delay of transport + position loop, i.e. the phase error a swing-cancelling move would
    otherwise make at ωn (slightly negative when the feed-forward leads).  ValueError if
    the move was not sampled, the best shift is at the edge of the range or the link does
    not follow the setpoint (rms misfit over 10 % of the link's motion).
    """
    t, link = _validate_signal(t, link)
    _, velocity, _ = plan.sample(t - move_start)
    moving = np.abs(velocity) > 0.2 * np.max(np.abs(velocity), initial=0.0)
    if np.count_nonzero(moving) < 20:
        raise ValueError(f'only {np.count_nonzero(moving)} link samples while the move ran: '
                         'cannot measure the lag')
    lags = np.arange(-MAX_LAG_S, MAX_LAG_S + 0.5 * resolution, resolution)
    error = link - plan.sample(t[None, :] - move_start - lags[:, None])[0]
    error -= np.mean(error, axis=1, keepdims=True)
    sse = np.sum(error ** 2, axis=1)
    k = int(np.argmin(sse))
    if k in (0, lags.size - 1):
        raise ValueError(f'the link lags the setpoint by more than ±{MAX_LAG_S} s '
                         '(clocks or stamps wrong?): cannot measure the lag')
    misfit = np.sqrt(sse[k] / t.size)
    if misfit > 0.1 * np.std(link):
        raise ValueError(f'the link does not follow the setpoint (rms misfit {misfit:.3g} m): '
                         'cannot measure the lag')
    e0, e1, e2 = sse[k - 1], sse[k], sse[k + 1]
    curvature = e0 - 2.0 * e1 + e2
    shift = 0.5 * (e0 - e2) / curvature if curvature > 0.0 else 0.0
    return float(lags[k] + shift * resolution)


def measure_swing(t, theta, omega, zeta=0.0, quantum=None):
    """The free swing in (t, θ) at a known ωn and ζ, as a SwingEstimate (no frequency fit).

    The linear part of :func:`estimate_swing`'s model, θ = c + e^{−σs}(A cos ωd s + B sin ωd
    s): with the frequency known (identified), a short or sub-degree swing still gives a
    reliable amplitude and phase.  The amplitude is that of metrics.swing_amplitude at the
    same frequency without search.
    """
    t, theta = _validate_signal(t, theta)
    segment = segments(t)
    t, theta, segment = t[segment >= 0], theta[segment >= 0], segment[segment >= 0]
    if t.size < 20:
        raise ValueError(f'need at least 20 swing samples (in gap-free stretches), got '
                         f'{t.size}')
    pole = complex_frequency(omega, zeta)
    omega_d, sigma = float(pole.imag), float(-pole.real)
    s = t - t[0]
    basis = swing_basis(s, omega_d, sigma, segment)
    coef, *_ = np.linalg.lstsq(basis, theta, rcond=None)
    error = basis @ coef - theta
    ssr = float(error @ error)
    sst = float(np.sum((theta - np.mean(theta)) ** 2))
    span = float(np.sum(np.diff(s)[np.diff(segment) == 0])) + float(np.median(np.diff(s)))
    k = longest_segment(segment)
    a, b, c = coef[2 * k], coef[2 * k + 1], coef[-1]
    return SwingEstimate(
        omega_n=float(omega), zeta=float(zeta), omega_n_std=0.0, zeta_std=0.0,
        amplitude=float(np.hypot(a, b)), offset=float(c),
        cycles=float(omega_d * span / (2.0 * np.pi)), r2=1.0 - ssr / sst if sst > 0 else 0.0,
        rms_residual=float(np.sqrt(ssr / t.size)),
        quantum=_quantum(theta) if quantum is None else float(quantum),
        t_from=float(t[0]), t_to=float(t[-1]), samples=int(t.size),
        fit=(float(coef[-3]), float(coef[-2]), omega_d, sigma))


class SwingWindow:
    """Swing samples inside [t_from, t_to] (clock of the sample stamps), received one by one."""

    def __init__(self, t_from, t_to):
        if not t_to > t_from:
            raise ValueError(f'the window must end after it starts, got [{t_from}, {t_to}] s')
        self.t_from, self.t_to = float(t_from), float(t_to)
        self._t, self._theta = [], []

    def add(self, t, theta, link=None):
        """Keep a sample inside the window; True once the window is complete."""
        if self.t_from <= t <= self.t_to and (not self._t or t > self._t[-1]):
            self._t.append(float(t))
            self._theta.append(float(theta))
        return t >= self.t_to

    @property
    def samples(self):
        return len(self._t)

    def series(self):
        """(t, θ) arrays of the window (ValueError if too few samples arrived)."""
        if len(self._t) < 20:
            raise ValueError(f'only {len(self._t)} swing samples arrived in the '
                             f'{self.t_to - self.t_from:.2f} s window (are joint_states '
                             'published?)')
        return np.array(self._t), np.array(self._theta)
