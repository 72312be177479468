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

"""Metrics of one move from plain time series (simulation, bags, ROS tests alike).

The residual swing is the project's one definition (docs/design.md §2) applied to a
swing *signal* instead of a planned reference: after the move ends the swing is a
free oscillation, so its amplitude is found by a linear least-squares fit of

    θ(t) ≈ c + exp(−ζ ω s) (A cos ω_d s + B sin ω_d s),   s = t − t_from,

with a small search over ω around the expected frequency (the true pendulum may
differ from the shaper's model; a held link also shifts it slightly).  Fitting the
whole tail averages out potentiometer quantisation and noise, and ``c`` absorbs an
offset.  The amplitude converts to the relative residual through
θ = (ωn²/g)(xe − y) (paper eq. 6): ``residual = amplitude · g / (ωn² |Y|)``.

Gaps in the stamps (a simulated axis that fell behind and paused its model, lost
samples) split the signal into segments: each segment gets its own A, B (amplitude
and phase), so the time lost in a gap cannot shift the phase of what follows it.
"""
import math

import numpy as np

from swingfree_ros.foundation.physics import GRAVITY, swing_per_deflection
from swingfree_ros.foundation.timing import GAP_PERIODS
from swingfree_ros.foundation.validation import damping_ratio, positive_number

#: what a swing frequency must be, for refusals.
_FREQUENCY = 'a positive frequency in rad/s'
#: samples of the coarse frequency search on each side of the expected ω (2.5 % apart
#: at the default search: far finer than the width of the fit's minimum).
_SEARCH_POINTS = 12


#: segments with fewer samples than this are left out of a fit (a few samples between
#: two gaps cannot fix their own amplitude and phase).
MIN_SEGMENT_SAMPLES = 8


def segments(t):
    """Segment index of every sample: a new segment after each gap in the stamps.

    A gap is a step over GAP_PERIODS times the median sample interval (the same
    definition as the loop statistics of swingfree_ros.foundation.timing).  Segments shorter
    than MIN_SEGMENT_SAMPLES get index -1 (left out).
    """
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        return np.zeros(t.size, dtype=int)
    steps = np.diff(t)
    labels = np.concatenate(([0], np.cumsum(steps > GAP_PERIODS * np.median(steps))))
    counts = np.bincount(labels)
    keep = np.flatnonzero(counts >= MIN_SEGMENT_SAMPLES)
    index = np.full(counts.size, -1)
    index[keep] = np.arange(keep.size)
    return index[labels]


def swing_basis(s, omega_d, sigma, segment=None):
    """Columns of the free-swing model θ(s) = e^{−σs}(A_k cos ωd s + B_k sin ωd s) + c.

    ``segment`` (from :func:`segments`; default: one segment) gives each gap-free
    segment k its own A_k, B_k: columns (A_0, B_0, A_1, B_1, ..., c).  Shape (N, 2K+1)
    for scalar ``omega_d``/``sigma``, (F, N, 2K+1) for arrays of F; shared by this
    module's amplitude fit and the identification's frequency fit.  Samples with
    segment -1 get all-zero rows (drop them before fitting).
    """
    omega_d = np.asarray(omega_d, dtype=float)[..., None]
    decay = np.exp(-np.asarray(sigma, dtype=float)[..., None] * s)
    phase = omega_d * s
    cos, sin = decay * np.cos(phase), decay * np.sin(phase)
    if segment is None:
        return np.stack((cos, sin, np.ones_like(phase)), axis=-1)
    segment = np.asarray(segment)
    columns = []
    for k in range(int(segment.max()) + 1):
        mask = segment == k
        columns += [cos * mask, sin * mask]
    return np.stack(columns + [np.ones_like(phase)], axis=-1)


def longest_segment(segment):
    """Index of the segment with the most samples (its A, B are the best determined)."""
    counts = np.bincount(segment[segment >= 0])
    return int(np.argmax(counts))


def _fit(s, theta, omegas, zeta, segment):
    """Amplitudes at s = 0 and sums of squared residuals of the fit at each frequency.

    Vectorised over ``omegas`` through the normal equations (the basis is well
    conditioned over a window of a period or more); the amplitude is that of the
    longest gap-free segment.
    """
    omegas = np.atleast_1d(np.asarray(omegas, dtype=float))
    wd = omegas * math.sqrt(1.0 - zeta * zeta)
    basis = swing_basis(s, wd, zeta * omegas, segment).transpose(0, 2, 1)  # (F, M, N)
    gram = basis @ basis.transpose(0, 2, 1)                                # (F, M, M)
    rhs = basis @ theta                                                    # (F, M)
    coef = np.linalg.solve(gram, rhs[..., None])[..., 0]
    sse = float(theta @ theta) - np.einsum('fi,fi->f', coef, rhs)
    k = longest_segment(segment)
    return np.hypot(coef[:, 2 * k], coef[:, 2 * k + 1]), sse


def swing_amplitude(t, theta, t_from, omega, zeta=0.0, search=0.3):
    """Amplitude (rad) of the free swing in ``theta`` from ``t_from`` on.

    ``omega`` is the expected swing frequency (rad/s); the fit searches ±``search``
    (relative) around it and keeps the best frequency.  Needs at least one period of
    data after ``t_from``.
    """
    t = np.asarray(t, dtype=float)
    theta = np.asarray(theta, dtype=float)
    if t.shape != theta.shape or t.ndim != 1:
        raise ValueError('t and theta must be 1-D arrays of the same length')
    omega = positive_number('omega', omega, _FREQUENCY)
    zeta = damping_ratio(zeta, 'zeta')
    if not 0.0 <= search < 0.9:
        raise ValueError(f'search must be in [0, 0.9), got {search!r}')
    keep = t >= t_from
    segment = segments(t[keep])
    keep[keep] = segment >= 0
    segment = segment[segment >= 0]
    s = t[keep] - t_from
    if s.size < 8 or s[-1] - s[0] < 2.0 * math.pi / (omega * (1.0 + search)):
        raise ValueError(f'need at least one swing period of data after t_from = {t_from} s '
                         f'(have {s[-1] - s[0] if s.size else 0.0:.3f} s)')
    values = theta[keep]
    if search == 0.0:
        return float(_fit(s, values, omega, zeta, segment)[0][0])
    grid = omega * np.linspace(1.0 - search, 1.0 + search, 2 * _SEARCH_POINTS + 1)
    for _ in range(3):
        # parabola through the three best grid points, then a finer grid around it
        errors = _fit(s, values, grid, zeta, segment)[1]
        best = min(max(int(np.argmin(errors)), 1), grid.size - 2)
        e0, e1, e2 = errors[best - 1], errors[best], errors[best + 1]
        spacing = grid[1] - grid[0]
        curvature = e0 - 2.0 * e1 + e2
        shift = 0.5 * (e0 - e2) / curvature if curvature > 0.0 else 0.0
        w = grid[best] + min(max(shift, -1.0), 1.0) * spacing
        grid = w + 0.25 * spacing * np.linspace(-2.0, 2.0, 5)
    return float(_fit(s, values, w, zeta, segment)[0][0])


def state_amplitude(theta, theta_rate, omega):
    """Amplitude (rad) of a free swing from its state, sample by sample: ``sqrt(θ² +
    (θ'/ω)²)`` (the residual's definition, docs/design.md §2, at ζ = 0).

    Needs the swing rate (a simulation's ground truth), but no window of a period
    without gaps, which a fit of the swing (:func:`swing_amplitude`) does.
    """
    theta = np.asarray(theta, dtype=float)
    theta_rate = np.asarray(theta_rate, dtype=float)
    if theta.shape != theta_rate.shape:
        raise ValueError('theta and theta_rate must have the same shape')
    omega = positive_number('omega', omega, _FREQUENCY)
    return np.hypot(theta, theta_rate / omega)


def excited_swing(t, position, omega, g=GRAVITY):
    """Amplitude (rad) of the swing a link motion puts into a load at rest (paper eq. 6).

    The project's residual definition (shaping.residual) applied to a measured motion
    that starts and ends at rest: ``|V| ωn²/g`` with ``V = ∫ v e^{-iωt} dt``, here from
    the positions (by parts: ``Δx(T) e^{-iωT} + iω ∫ (x − x0) e^{-iωt} dt``,
    trapezoidal), which a sampled velocity that chatters faster than the samples would
    not give.  The pendulum is linear, so this is also the swing the motion adds to a
    load that already swings, whatever its phase; the change of the fitted amplitude
    would hide a motion in quadrature with the swing.
    """
    t = np.asarray(t, dtype=float)
    position = np.asarray(position, dtype=float)
    if t.shape != position.shape or t.ndim != 1 or t.size < 2:
        raise ValueError('t and position must be 1-D arrays of the same length (2 or more)')
    omega = positive_number('omega', omega, _FREQUENCY)
    moved = position - position[0]
    turn = np.exp(-1j * omega * (t - t[0]))
    transform = moved[-1] * turn[-1] + 1j * omega * np.trapezoid(moved * turn, t)
    return float(abs(transform) * swing_per_deflection(omega, g))


def residual_from_amplitude(amp_rad, distance, omega_n, g=GRAVITY):
    """Relative residual (1.0 = unshaped step) from a swing amplitude: θ = (ωn²/g)(xe − y)."""
    if distance == 0.0:
        raise ValueError('distance must be non-zero')
    omega_n = positive_number('omega_n', omega_n, 'positive')
    return float(amp_rad) / (swing_per_deflection(omega_n, g) * abs(distance))


def move_metrics(t, setpoint, position, swing, *, move_start, duration, distance, target,
                 omega_n, command=None, swing_true=None, position_true=None, zeta=0.0,
                 settle_s=0.3, final_window_s=0.2):
    """Figures of one move from time series (s, m, rad, spool fraction).

    ``swing``/``position`` are what the potentiometers read; the optional ``*_true``
    series (simulation ground truth) add the same figures from the true state.  The
    residual is fitted from ``move_start + duration + settle_s`` on (the position loop
    lags the reference by a few tens of ms); tracking error is taken over the move
    and the settle time.
    """
    t = np.asarray(t, dtype=float)
    setpoint = np.asarray(setpoint, dtype=float)
    position = np.asarray(position, dtype=float)
    swing = np.asarray(swing, dtype=float)
    if not (t.shape == setpoint.shape == position.shape == swing.shape):
        raise ValueError('t, setpoint, position and swing must have the same length')
    end = move_start + duration
    t_from = end + settle_s
    before = t < move_start
    zero = float(np.mean(swing[before])) if np.any(before) else 0.0
    after_start = t >= move_start
    amp = swing_amplitude(t, swing, t_from, omega_n, zeta)
    out = {
        'move_time_s': float(duration),
        'peak_swing_deg': math.degrees(float(np.max(np.abs(swing[after_start] - zero)))),
        'residual_swing_deg': math.degrees(amp),
        'residual_relative': residual_from_amplitude(amp, distance, omega_n),
    }
    if swing_true is not None:
        swing_true = np.asarray(swing_true, dtype=float)
        amp_true = swing_amplitude(t, swing_true, t_from, omega_n, zeta)
        out.update({
            'peak_swing_true_deg': math.degrees(float(np.max(np.abs(swing_true[after_start])))),
            'residual_swing_true_deg': math.degrees(amp_true),
            'residual_relative_true': residual_from_amplitude(amp_true, distance, omega_n),
        })
    window = (t >= move_start) & (t <= t_from)
    error = (setpoint - position)[window]
    out['max_tracking_error_m'] = float(np.max(np.abs(error)))
    out['rms_tracking_error_m'] = float(np.sqrt(np.mean(error ** 2)))
    final = t >= t[-1] - final_window_s
    out['final_position_error_m'] = float(np.mean(position[final]) - target)
    if position_true is not None:
        position_true = np.asarray(position_true, dtype=float)
        error_true = (setpoint - position_true)[window]
        out['max_tracking_error_true_m'] = float(np.max(np.abs(error_true)))
        out['final_position_error_true_m'] = float(np.mean(position_true[final]) - target)
    if command is not None:
        command = np.asarray(command, dtype=float)
        dt = np.diff(t, append=t[-1] + (t[-1] - t[-2] if t.size > 1 else 0.0))
        out['peak_command'] = float(np.max(np.abs(command)))
        out['saturation_time_s'] = float(np.sum(dt[np.abs(command) >= 1.0 - 1e-9]))
    return out


def align_recording(recording):
    """A recording's series on the potentiometer time base.

    ``recording`` is per topic ``{'t': s, field: array}``: ``joint_states`` (link,
    swing: what the potentiometers read, stamped by the simulator), ``setpoint``
    (position) and, when recorded, ``true_state`` (link, swing) and ``valve_command`` (u).
    The potentiometer samples are what a real rig would give, so the other series are
    interpolated onto their times.  Returns ``t``, ``link``, ``swing``, ``setpoint`` and,
    for non-empty optional topics, ``link_true``, ``swing_true``, ``command``.
    """
    js, sp = recording['joint_states'], recording['setpoint']
    t = np.asarray(js['t'], dtype=float)
    if t.size == 0 or np.asarray(sp['t']).size == 0:
        raise ValueError('recording: joint_states and setpoint need at least one sample')
    out = {'t': t, 'link': np.asarray(js['link'], dtype=float),
           'swing': np.asarray(js['swing'], dtype=float),
           'setpoint': np.interp(t, sp['t'], sp['position'])}
    true = recording.get('true_state')
    if true is not None and np.asarray(true['t']).size:
        out['link_true'] = np.interp(t, true['t'], true['link'])
        out['swing_true'] = np.interp(t, true['t'], true['swing'])
    commands = recording.get('valve_command')
    if commands is not None and np.asarray(commands['t']).size:
        out['command'] = np.interp(t, commands['t'], commands['u'])
    return out


def recording_metrics(move, recording):
    """:func:`move_metrics` of one recorded move (live topics or a bag alike).

    ``move``: the shaper's move description fields ``start_time``, ``duration``, ``distance``,
    ``target``, ``omega_n`` and ``damping`` (the shaper's model: the fit searches
    around its frequency) and, for a multi-point trajectory, ``reference_distance`` (its
    residual is relative to a step of its largest excursion, as the plan's);
    ``recording``: as for :func:`align_recording`.
    """
    series = align_recording(recording)
    return move_metrics(
        series['t'], series['setpoint'], series['link'], series['swing'],
        move_start=move['start_time'], duration=move['duration'],
        distance=move.get('reference_distance') or move['distance'], target=move['target'],
        omega_n=move['omega_n'], zeta=move.get('damping') or 0.0,
        command=series.get('command'), swing_true=series.get('swing_true'),
        position_true=series.get('link_true'))


def recorded_motion(recording, omega_n, damping=0.0):
    """A move description (the fields :func:`recording_metrics` reads) of the motion in a
    recording's setpoint stream, for motion no plan describes (operator commands).

    The motion runs from the first to the last setpoint with a non-zero velocity; its
    residual is relative to a step of its largest excursion from where it started, as
    for a multi-point trajectory.  ValueError if the setpoint never moves.
    """
    sp = recording['setpoint']
    t = np.asarray(sp['t'], dtype=float)
    moving = np.flatnonzero(np.asarray(sp['velocity'], dtype=float) != 0.0)
    if moving.size == 0:
        raise ValueError('the recorded setpoint never moves')
    first, last = moving[0], min(moving[-1] + 1, t.size - 1)
    position = np.asarray(sp['position'], dtype=float)
    start = float(position[max(first - 1, 0)])
    excursion = float(np.max(np.abs(position[first:last + 1] - start)))
    return {'start_time': float(t[first]), 'duration': float(t[last] - t[first]),
            'start': start, 'target': float(position[last]),
            'distance': float(position[last]) - start, 'reference_distance': excursion,
            'omega_n': float(omega_n), 'damping': float(damping)}
