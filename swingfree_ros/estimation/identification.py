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

"""The identification procedure: excite a free swing, fit it, cancel what it leaves.

:func:`plan_identification_move` plans a short unshaped move that leaves a swing of a few
degrees whatever the guessed period; :class:`IdentificationSession` collects its free swing
for the fit (swingfree_ros.estimation.swing_estimate) and the link's lag behind the
setpoint.  The excited swing is then removed by swing-free stops planned from the fit
(:func:`plan_swing_cancel`), repeated by :class:`SwingCanceller` while its
:class:`CancelPolicy` asks for another pass.  :func:`identification_procedure` strings it
together as the shaper's identify service, as steps that keep planning and fitting off the
servo loop.
"""
from dataclasses import dataclass, field

import numpy as np

from swingfree_ros.estimation.analysis import complex_frequency, residual
from swingfree_ros.estimation.swing_estimate import (
    estimate_swing, MAX_LAG_S, measure_swing, SwingWindow, tracking_lag)
from swingfree_ros.foundation.params import Bool, Float, setting, Table, table_of, validate_fields
from swingfree_ros.foundation.physics import swing_per_deflection
from swingfree_ros.foundation.steps import Compute, PlanStep, Record, Start, TooLate, WaitIdle
from swingfree_ros.shaping import MoveRejected, MoveSpec, plan_move
from swingfree_ros.shaping.stop import plan_stop

#: default swing amplitude the identification move aims at (deg): ≥ 40 counts of the
#: default potentiometer, small enough that the period is the small-swing one.
IDENT_AMPLITUDE_DEG = 4.0
#: the identification as parameters (IdentifySettings; the move's amplitudes, the recording).
IDENTIFICATION = Table('identification move', [
    Float('amplitude_deg', IDENT_AMPLITUDE_DEG, 'deg', 'Swing the identification move aims '
          'at.', low=1.0, high=15.0),
    Float('min_amplitude_deg', 1.0, 'deg', 'Smallest swing it falls back to when the limits '
          'refuse the larger one.', low=0.0, high=15.0, low_open=True),
    Float('settle_s', 0.3, 's', 'Wait after the move before the free swing is recorded.',
          low=0.0, high=5.0),
    Float('record_s', 3.0, 's', 'Free swing recorded for the fit.', low=0.5, high=60.0),
    Bool('compensate_lag', True, 'Start the swing-cancelling move by the link lag measured '
         'during the identification move (transport + position loop).'),
    Float('grace_s', 2.0, 's', 'Extra wait for swing samples before what has arrived is '
          'estimated.', low=0.0, high=60.0),
    Float('lead_s', 0.05, 's', 'The cancelling move is planned to start this long after it '
          'is asked for.', low=0.0, high=1.0),
])


def plan_identification_move(omega_guess, start, limits=None, amplitude_deg=IDENT_AMPLITUDE_DEG,
                             min_amplitude_deg=IDENTIFICATION['min_amplitude_deg'].default):
    """A short unshaped cycloid that leaves a free swing of about ``amplitude_deg``.

    Its duration is 0.4 of the guessed period: the cycloid's residual stays large (> 0.8
    of a step) even if the guess is 30 % off, so the excitation does not depend on the
    guess being right.  Distance from the residual definition (docs/design.md §2: swing
    amplitude = residual · Y · ωn²/g), direction toward the larger free stroke.  The
    move is planned with ``limits`` (shaping Limits, positions = stroke); if they refuse
    it, the cycloid is lengthened, then the amplitude lowered down to ``min_amplitude_deg``.
    """
    if not (np.isfinite(omega_guess) and omega_guess > 0):
        raise ValueError(f'omega_guess must be > 0 rad/s, got {omega_guess}')
    IDENTIFICATION.validate({'amplitude_deg': amplitude_deg,
                             'min_amplitude_deg': min_amplitude_deg})
    if min_amplitude_deg > amplitude_deg:
        raise ValueError(f'min_amplitude_deg {min_amplitude_deg} must not exceed '
                         f'amplitude_deg {amplitude_deg}')
    low = limits.min_position if limits is not None else None
    high = limits.max_position if limits is not None else None
    room_up = np.inf if high is None else high - start
    room_down = np.inf if low is None else start - low
    sign = 1.0 if room_up >= room_down else -1.0
    period = 2.0 * np.pi / omega_guess
    last_error = None
    for amplitude in np.geomspace(amplitude_deg, min_amplitude_deg, 8):
        for stretch in (0.4, 0.5, 0.6, 0.75):
            unit = plan_move(MoveSpec('cycloid', duration=stretch * period, distance=1.0,
                                      omega_n=omega_guess))
            excitation = float(residual(unit, omega_guess))
            distance = np.radians(amplitude) / (excitation * swing_per_deflection(omega_guess))
            spec = MoveSpec('cycloid', duration=stretch * period, start=start,
                            distance=sign * distance, omega_n=omega_guess)
            try:
                return plan_move(spec, limits)
            except MoveRejected as error:
                last_error = error
    raise ValueError(f'no identification move of at least {min_amplitude_deg} deg fits the '
                     f'limits from {start} m: {last_error}')


def plan_swing_cancel(estimate, t_start, position, limits=None):
    """A move from rest at ``position`` that removes the measured free swing.

    The fitted swing is extrapolated to ``t_start`` and turned into the analogous
    system's state e = θ g/ωn², e' = θ' g/ωn² (θ = (ωn²/g)(xe − y), docs/design.md §1), whose
    phasor the shaping library's swing-free stop cancels (shaping.stop.plan_stop,
    e = −Im(Q)/ωd, e' = −Im(pQ)/ωd) at the identified ωn and ζ.  Returns a StopPlan.
    """
    theta, rate = estimate.swing_at(t_start)
    omega, zeta = estimate.omega_n, estimate.zeta_for_shaping
    per_deflection = swing_per_deflection(omega)
    e, e_dot = theta / per_deflection, rate / per_deflection
    pole = complex_frequency(omega, zeta)
    imag = -e * pole.imag
    real = (-e_dot * pole.imag - pole.real * imag) / pole.imag
    return plan_stop(position, 0.0, omega, zeta, complex(real, imag), limits)


class IdentificationSession(SwingWindow):
    """Swing samples of one identification move, for a node that receives them one by one.

    The free-swing window starts ``settle`` s after the move ends and lasts ``record`` s
    (clock of the sample stamps, the same as ``move_start``).  ``done(t)`` says when the
    window is over; :meth:`estimate` then fits it.  Link samples given to :meth:`add`
    during the move give the position loop's lag (:meth:`lag`).
    """

    def __init__(self, plan, move_start, settle=IDENTIFICATION['settle_s'].default,
                 record=IDENTIFICATION['record_s'].default, quantum=None, policy=None):
        IDENTIFICATION.validate({'settle_s': settle, 'record_s': record})
        self.plan = plan
        self.move_start = float(move_start)
        t_from = self.move_start + plan.duration + settle
        super().__init__(t_from, t_from + record)
        self.quantum, self.policy = quantum, policy
        self._link_t, self._link = [], []

    def add(self, t, theta, link=None):
        if link is not None and self.move_start <= t <= self.t_from:
            self._link_t.append(float(t))
            self._link.append(float(link))
        return super().add(t, theta)

    def estimate(self):
        """SwingEstimate of the window (ValueError if too few samples arrived)."""
        t, theta = self.series()
        return estimate_swing(t, theta, quantum=self.quantum, policy=self.policy)

    def lag(self):
        """:func:`tracking_lag` of the link samples received during the move (s)."""
        return tracking_lag(self._link_t, self._link, self.plan, self.move_start)


#: a cancelling move whose plan comes back after its start time is planned again with
#: twice the lead, until this many attempts have come back too late.
CANCEL_PLAN_ATTEMPTS = 6


@dataclass(frozen=True)
class CancelPolicy:
    """When a swing-cancelling pass is repeated (:class:`SwingCanceller`); checked against
    :data:`CANCEL_POLICY`."""

    threshold_deg: float = setting(0.1, 'deg', 'Swing left after a cancelling move above '
                                   'which another one is made.', low=0.0, high=5.0,
                                   low_open=True)
    max_passes: int = setting(3, '', 'Most swing-cancelling moves after one identification.',
                              low=1, high=10)
    record_periods: float = setting(1.5, 'swing periods', 'Free swing measured after each '
                                    'cancelling move.', low=1.0, high=10.0)
    settle: float = setting(0.3, 's', 'Wait after the link has come to rest before the swing '
                            'left is measured.', low=0.0, high=5.0)
    # more left: the link's timing is not what the cancel assumed, another pass would
    # not converge
    max_share_left: float = setting(0.5, '', 'Share of the cancelled swing a pass may leave '
                                    'at most; more ends the passes.', low=0.0, high=1.0,
                                    low_open=True)

    def __post_init__(self):
        validate_fields(self, CANCEL_POLICY)


#: the cancel policy as parameters (the shaper node declares some of them).
CANCEL_POLICY = table_of(CancelPolicy, 'swing-cancel policy')


class SwingCanceller:
    """Cancel the swing after an identification in passes until what is left is small.

    Over a real network the setpoint reaches the link late, so one cancelling move
    (:func:`plan_swing_cancel`) leaves a few percent of the swing, which an undamped
    pendulum keeps.  Each pass: :meth:`plan` a cancel from the latest description of the
    swing (first the identification's fit, extrapolated ``lag`` s beyond the move's start,
    when the link really starts), feed :attr:`window` the swing samples after it,
    :meth:`measure` the swing left (:func:`measure_swing` at the identified ωn, ζ);
    :attr:`again` says whether another pass is due (above the threshold, passes left, and
    the last pass reduced the swing as expected), :attr:`outcome` why not.
    """

    def __init__(self, estimate, limits=None, policy=None, lag=0.0):
        if not abs(lag) <= MAX_LAG_S:
            raise ValueError(f'lag must be within ±{MAX_LAG_S} s, got {lag}')
        self.identified = estimate
        self.swing = estimate
        self.limits, self.lag = limits, float(lag)
        self.policy = policy or CancelPolicy()
        self.passes = 0
        self.window = None
        self.left = None
        self.cancelled = None       # amplitude (rad) the last pass cancelled

    def plan(self, t_start, position):
        """The next cancelling move from rest at ``position``, started at ``t_start``."""
        cancel = plan_swing_cancel(*self.cancel_arguments(t_start, position))
        self.started(cancel, t_start)
        return cancel

    def cancel_arguments(self, t_start, position):
        """Arguments of :func:`plan_swing_cancel` for the next pass (the planning itself may
        run elsewhere, e.g. in a worker process; then call :meth:`started`)."""
        if self.window is not None and self.left is None:
            raise ValueError('measure the swing left by the previous pass first')
        return self.swing, t_start + self.lag, position, self.limits

    def started(self, cancel, t_start):
        """Book a cancelling pass that starts at ``t_start``: the window of its free swing."""
        self.cancelled = self.swing.amplitude
        self.passes += 1
        t_from = t_start + cancel.duration + self.lag + self.policy.settle
        self.window = SwingWindow(t_from, t_from + self.policy.record_periods
                                  * self.identified.period)
        self.left = None

    def measure(self):
        """SwingEstimate of the swing left after the last pass (from :attr:`window`)."""
        return self.measured(measure_swing(*self.measure_arguments()))

    def measure_arguments(self):
        """Arguments of :func:`measure_swing` for the window of the last pass."""
        t, theta = self.window.series()
        return (t, theta, self.identified.omega_n, self.identified.zeta_for_shaping,
                self.identified.quantum)

    def measured(self, left):
        """Book the swing measured after the last pass (a :func:`measure_swing` result)."""
        self.left = left
        self.swing = left
        return left

    @property
    def left_deg(self):
        """Swing amplitude (deg) measured after the last pass (None before a measurement)."""
        return None if self.left is None else float(np.degrees(self.left.amplitude))

    @property
    def outcome(self):
        """Why there is no further pass, or None while one is due (or nothing is measured)."""
        if self.left is None:
            return None
        if self.left_deg <= self.policy.threshold_deg:
            return 'below the threshold'
        if self.left.amplitude > self.policy.max_share_left * self.cancelled:
            return (f'the last pass left {self.left_deg:.3f} of '
                    f'{np.degrees(self.cancelled):.3f} deg (more than '
                    f'{self.policy.max_share_left:g}): the link does not move when the '
                    'cancel assumes, no more passes')
        if self.passes >= self.policy.max_passes:
            return f'max_passes ({self.policy.max_passes}) reached'
        return None

    @property
    def again(self):
        """True when the last measurement calls for another pass (see :attr:`outcome`)."""
        return self.left is not None and self.outcome is None


@dataclass(frozen=True)
class IdentifySettings:
    """What one identification does (the shaper node's identification_* parameters); the
    fields but ``cancel`` are those of :data:`IDENTIFICATION` (checked)."""

    amplitude_deg: float = IDENTIFICATION['amplitude_deg'].default
    record_s: float = IDENTIFICATION['record_s'].default
    settle_s: float = IDENTIFICATION['settle_s'].default
    compensate_lag: bool = IDENTIFICATION['compensate_lag'].default
    cancel: CancelPolicy = field(default_factory=CancelPolicy)
    grace_s: float = IDENTIFICATION['grace_s'].default
    lead_s: float = IDENTIFICATION['lead_s'].default

    def __post_init__(self):
        IDENTIFICATION.validate({name: getattr(self, name) for name in IDENTIFICATION.names
                                 if name != 'min_amplitude_deg'})


def _estimate(session):
    return session.estimate()


def _lag(session):
    return session.lag()


def identification_procedure(omega_guess, position, limits, settings=None, on_estimate=None):
    """The shaper's identify service as a procedure (swingfree_ros.foundation.steps steps).

    An identification move from ``position`` excites a free swing, which is recorded
    and fitted (:func:`estimate_swing`); a trusted estimate is kept (``on_estimate`` is
    called with every estimate) and the swing cancelled in passes (:class:`SwingCanceller`,
    lag-compensated if asked).  Returns (success, text for the answer); every plan and
    fit runs as a PlanStep/Compute step, off the servo loop.
    """
    settings = settings or IdentifySettings()
    prepared = yield PlanStep(plan_identification_move, omega_guess, position, limits,
                              settings.amplitude_deg)
    start = yield Start(prepared, description={'purpose': 'identification'})
    session = IdentificationSession(prepared.plan, start, settle=settings.settle_s,
                                    record=settings.record_s)
    yield Record(session, session.t_to + settings.grace_s)
    try:
        estimate = yield Compute(_estimate, session)
    except ValueError as error:
        return False, f'identification failed: {error}'
    if on_estimate is not None:
        on_estimate(estimate, None)
    text = (f'omega_n = {estimate.omega_n:.4f} ± {estimate.omega_n_std:.4f} rad/s '
            f'(period {estimate.period:.4f} s), zeta = {estimate.zeta:.4f} ± '
            f'{estimate.zeta_std:.4f}, amplitude {np.degrees(estimate.amplitude):.2f} '
            f'deg over {estimate.cycles:.1f} cycles')
    if not estimate.trusted:
        return False, (f'estimate not trusted ({text}): {"; ".join(estimate.reasons)}; '
                       'parameters unchanged')
    lag, lag_text = 0.0, 'lag not compensated'
    if settings.compensate_lag:
        try:
            lag = yield Compute(_lag, session)
            lag_text = f'link lag {1e3 * lag:.1f} ms compensated'
        except ValueError as error:
            lag_text = f'lag not compensated: {error}'
    canceller = SwingCanceller(estimate, limits, settings.cancel, lag)
    if on_estimate is not None:
        on_estimate(estimate, canceller)
    moves, problem, position = [], '', prepared.plan.target
    lead, late = settings.lead_s, 0
    while True:
        now = yield WaitIdle()
        t_start = now + lead
        try:
            arguments = canceller.cancel_arguments(t_start, position)
            cancel = yield PlanStep(plan_swing_cancel, *arguments)
        except ValueError as error:
            problem = f'; no cancelling move within the limits: {error}'
            break
        try:
            started = yield Start(cancel, t_start, {'purpose': 'swing cancel',
                                                    'pass': canceller.passes + 1})
        except TooLate as error:
            # planned too slowly (a busy machine): again from the new time, with more lead
            late += 1
            if late >= CANCEL_PLAN_ATTEMPTS:
                problem = (f'; the cancelling move was planned too late {late} times (last '
                           f'lead {lead:.3g} s, {error}): the swing is left')
                break
            lead = max(2.0 * lead, IDENTIFICATION['lead_s'].default)
            continue
        canceller.started(cancel.plan, started)
        if cancel.plan.duration > 0.0:
            moves.append(started)
        position = cancel.plan.target
        yield Record(canceller.window, canceller.window.t_to + settings.grace_s)
        try:
            canceller.measured((yield Compute(measure_swing, *canceller.measure_arguments())))
        except ValueError as error:
            problem = f'; the swing left was not measured: {error}'
            break
        if not canceller.again:
            break
    left = ('unknown' if canceller.left_deg is None else
            f'{canceller.left_deg:.3f} deg left (threshold {settings.cancel.threshold_deg:g} '
            f'deg: {canceller.outcome})')
    return True, (f'identified: {text}; cancelling the excited swing: {canceller.passes} '
                  f'pass(es), {left}, {lag_text}{problem}')
