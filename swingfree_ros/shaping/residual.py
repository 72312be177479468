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
sweeps and band widths of ``swingfree_ros.analysis`` and every consumer of a residual
(metrics, reports, comparisons) are built on them, so there is one formula.
"""
import numpy as np


def complex_frequency(omega, zeta=0.0):
    """p = -zeta w + i w sqrt(1 - zeta^2): the free-oscillation pole of the swing."""
    omega = np.asarray(omega, dtype=float)
    return omega * (-zeta + 1j * np.sqrt(1.0 - zeta * zeta))


def check_damping(zeta):
    """Refuse a damping ratio outside [0, 1) (the free swing must oscillate)."""
    if not (np.isfinite(zeta) and 0.0 <= zeta < 1.0):
        raise ValueError(f'damping ratio must be in [0, 1), got {zeta}')


def residual_from_transform(transform, duration, distance, omega, zeta=0.0):
    """Residual from a velocity transform ``transform(p)`` of a move ending at ``duration``."""
    check_damping(zeta)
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
