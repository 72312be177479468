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

"""Closed-loop position controller of the link (paper Fig. 12; docs/design.md §5).

    u = sat( ramp · dz( Kp e + Kff± v_ref + Ki ∫e ), ±1 ),   e = x_ref − x_meas

* P is the default (Kp = 40 1/m: ≈ 3.7 Hz closed-loop bandwidth on the default rig).
* Feed-forward is direction dependent because the asymmetric cylinder runs faster
  extending than retracting at the same spool opening; :meth:`ControllerGains.for_rig`
  sets it to the inverse full-spool speeds of a rig.
* :func:`gains_for_rig` gives the default gains of either kind of rig file; for a
  limits-only file (:meth:`ControllerGains.for_limits`) Kp follows from the valve's lag.
* The integral uses conditional integration (anti-windup): it stops integrating
  while the output is saturated in the direction of the error, and is clamped.
* Overlap compensation ``dz`` adds the valve's dead zone to every command outside a
  small linear band around zero so a small error already opens the valve.
* Enable/disable ramp the output linearly instead of stepping the valve.

:func:`loop_margins` linearises rig + controller and gives the bandwidth and margins,
which is how docs/rig.md says to retune.
"""
from dataclasses import dataclass
import math

import numpy as np

from swingfree_ros.foundation.params import setting, table_of, validate_fields
from swingfree_ros.rig.hydraulics import CompressibleAxis, full_spool_speeds
from swingfree_ros.rig.params import RigLimits

#: the limits-only rule: the loop crosses over at this many times 1 / valve lag, which
#: leaves a phase margin of 90 deg - atan(0.5) = 63 deg on the slower direction.
LAG_CROSSOVER = 0.5


@dataclass(frozen=True)
class ControllerGains:
    """The controller's gains; every field is a parameter of :data:`GAINS` (checked)."""

    kp_per_m: float = setting(40.0, '1/m', 'Proportional gain (spool fraction per m of '
                              'error).', low=0.0, high=1e4)
    kff_extend_s_per_m: float = setting(0.0, 's/m', 'Velocity feed-forward when extending.',
                                        low=0.0, high=100.0)
    kff_retract_s_per_m: float = setting(0.0, 's/m', 'Velocity feed-forward when '
                                         'retracting.', low=0.0, high=100.0)
    ki_per_m_s: float = setting(0.0, '1/(m s)', 'Integral gain; 0 = P + feed-forward only.',
                                low=0.0, high=1e5)
    integral_limit: float = setting(0.2, '', 'Largest integral contribution to the command.',
                                    low=0.0, high=1.0)
    overlap_compensation: float = setting(0.0, '', 'Valve overlap added to the command '
                                          'outside the linear band (spool fraction).',
                                          low=0.0, high=0.5)
    overlap_band: float = setting(0.005, '', 'Command band around zero scaled linearly '
                                  '(spool fraction; no chatter).', low=1e-6, high=0.5)
    enable_ramp_s: float = setting(0.2, 's', 'Ramp time of enable/disable.', low=0.0,
                                   high=60.0)

    def __post_init__(self):
        validate_fields(self, GAINS)

    @classmethod
    def for_rig(cls, params, feedforward=True, overlap=True, **overrides):
        """Gains with feed-forward = 1 / full-spool speed and the rig's overlap compensated."""
        values = {}
        if feedforward:
            extend, retract = full_spool_speeds(params)
            values.update(kff_extend_s_per_m=1.0 / extend, kff_retract_s_per_m=1.0 / retract)
        if overlap:
            values['overlap_compensation'] = params.valve.overlap
        values.update(overrides)
        return cls(**values)

    @classmethod
    def for_limits(cls, limits, **overrides):
        """Gains for a limits-only rig file (rig.params.RigLimits), the rule of docs/rig.md.

        Feed-forward: the inverse speeds at full command.  Kp: the link as an integrator
        behind a first-order valve lag tau, x/u = v / (s (tau s + 1)), crossing over at
        LAG_CROSSOVER / tau with the slower direction's speed v.  No overlap compensation
        (the file gives none).  ValueError without ``valve_lag_s``.
        """
        if limits.valve_lag_s is None:
            raise ValueError("the rig file gives no limits.valve_lag_s: the controller's "
                             'default gains follow from the valve lag (docs/rig.md)')
        extend, retract = limits.max_velocity_extend_m_s, limits.max_velocity_retract_m_s
        crossover = LAG_CROSSOVER / limits.valve_lag_s
        values = {'kp_per_m': crossover * math.hypot(1.0, LAG_CROSSOVER) / min(extend, retract),
                  'kff_extend_s_per_m': 1.0 / extend, 'kff_retract_s_per_m': 1.0 / retract}
        values.update(overrides)
        return cls(**values)


def gains_for_rig(rig, **overrides):
    """The controller's default gains on a rig file of either kind (rig.load_rig)."""
    if isinstance(rig, RigLimits):
        return ControllerGains.for_limits(rig, **overrides)
    return ControllerGains.for_rig(rig, **overrides)


#: the gains as parameters (the controller node declares them from this table).
GAINS = table_of(ControllerGains, 'controller gains')


class PositionController:
    """Stateful controller; call :meth:`update` once per servo tick."""

    def __init__(self, gains=None, enabled=True):
        self.gains = ControllerGains() if gains is None else gains
        self.reset(enabled)

    def reset(self, enabled=True):
        """Clear the integral; ``enabled`` starts fully on (True) or off (False), no ramp."""
        self.integral = 0.0
        self.enabled = enabled
        self.ramp = 1.0 if enabled else 0.0
        self.saturated = False

    def enable(self):
        self.enabled = True

    def disable(self):
        self.enabled = False

    def update(self, x_ref, v_ref, x_meas, dt):
        """Spool command in [-1, 1] for this tick (held until the next)."""
        g = self.gains
        rate = math.inf if g.enable_ramp_s == 0.0 else dt / g.enable_ramp_s
        target = 1.0 if self.enabled else 0.0
        self.ramp = min(target, self.ramp + rate) if self.ramp < target else \
            max(target, self.ramp - rate)
        error = x_ref - x_meas
        kff = g.kff_extend_s_per_m if v_ref >= 0.0 else g.kff_retract_s_per_m
        raw = g.kp_per_m * error + kff * v_ref
        if g.ki_per_m_s > 0.0 and self.ramp > 0.0:
            pushing_out = self.saturated and (raw + self.integral) * error > 0.0
            if not pushing_out:
                limit = g.integral_limit
                self.integral = min(limit, max(-limit, self.integral
                                               + g.ki_per_m_s * error * dt))
            raw += self.integral
        u = self.ramp * compensate_overlap(raw, g.overlap_compensation, g.overlap_band)
        self.saturated = abs(u) >= 1.0
        return 1.0 if u > 1.0 else (-1.0 if u < -1.0 else u)


def compensate_overlap(u, overlap, band):
    """Dead-zone inverse: ``u ± overlap`` outside ``|u| < band``, linear inside it."""
    if overlap == 0.0:
        return u
    if u >= band:
        return u + overlap
    if u <= -band:
        return u - overlap
    return u * (1.0 + overlap / band)


def loop_margins(params, gains=None, rate_hz=None):
    """Bandwidth (Hz), gain margin (dB) and phase margin (deg) of the linearised loop.

    The full model is linearised numerically about its start position at the holding
    pressures with the valve just past its overlap (four edges active, as the overlap
    compensation makes the controller see it); the Jacobians of the extending and the
    retracting side are averaged because a small oscillation uses both, and the spool
    stage is exact.  ``rate_hz`` adds the zero-order hold's half-sample delay.
    """
    gains = ControllerGains() if gains is None else gains
    axis = CompressibleAxis(params)
    x0 = params.cylinder.start_position_m
    p1, p2 = axis.equilibrium_pressures
    base = np.array([x0, 0.0, 0.0, 0.0, p1, p2])
    scale = np.array([1e-6, 1e-6, 1e-6, 1e-6, 10.0, 10.0])
    a = np.zeros((8, 8))
    for side in (1.0, -1.0):
        # the Jacobian just past the overlap on this side, averaged over both directions
        s0 = side * (params.valve.overlap + 1e-9)
        for j in range(6):
            up, down = base.copy(), base.copy()
            up[j] += scale[j]
            down[j] -= scale[j]
            a[:6, j] += 0.25 * (np.array(axis.derivatives(*up, s0))
                                - np.array(axis.derivatives(*down, s0))) / scale[j]
        ds = side * 1e-6
        a[:6, 6] += 0.5 * (np.array(axis.derivatives(*base, s0 + ds))
                           - np.array(axis.derivatives(*base, s0))) / ds
    wn = 2.0 * math.pi * params.valve.spool_frequency_hz
    a[6, 7] = 1.0
    a[7, 6], a[7, 7] = -wn ** 2, -2.0 * params.valve.spool_damping * wn
    b = np.zeros(8)
    b[7] = wn ** 2
    freq = np.logspace(-1.0, 3.0, 6000)
    w = 2.0 * math.pi * freq
    eye = np.eye(8)
    plant = np.array([np.linalg.solve(1j * wk * eye - a, b)[0] for wk in w])
    controller = gains.kp_per_m + gains.ki_per_m_s / (1j * w)
    loop = controller * plant
    if rate_hz:
        loop = loop * np.exp(-0.5j * w / rate_hz)
    mag = np.abs(loop)
    phase = np.unwrap(np.angle(loop))
    closed = np.abs(loop / (1.0 + loop))
    crossover = int(np.argmax(mag < 1.0))
    phase_margin = 180.0 + math.degrees(phase[crossover])
    below = np.nonzero(phase < -math.pi)[0]
    gain_margin = -20.0 * math.log10(mag[below[0]]) if below.size else math.inf
    bandwidth = freq[int(np.argmax(closed < 1.0 / math.sqrt(2.0)))]
    return {'bandwidth_hz': float(bandwidth), 'gain_margin_db': float(gain_margin),
            'phase_margin_deg': float(phase_margin),
            'crossover_hz': float(freq[crossover])}


#: how much longer than their receipt times say the senders' stamps may make the interval
#: between two messages of a stream (s): messages that reached a starved receiver together
#: carry the motion of the time between their stamps, but a stamp buys no more than this
STAMP_CREDIT_S = 0.05


def motion_time(received_dt, stamped_dt):
    """The time a stream's value may have moved in between two of its messages.

    Their receipt times say it, unless they arrived bunched (a receiver short of CPU
    takes several at once): then the senders' stamps, by at most STAMP_CREDIT_S more.
    """
    return max(received_dt, min(stamped_dt, received_dt + STAMP_CREDIT_S))


#: a position may seem to move this much faster than the rig can (m/s per m/s), plus one
#: sensor count of slack, before it counts as a jump (a glitch, a restart elsewhere).
JUMP_SPEED_FACTOR = 2.0
JUMP_SLACK_M = 1e-3


class JumpFilter:
    """Tells a glitch of a position sensor from a move.

    A reading farther from the last accepted one than the axis could have moved since
    (``speed_factor`` times its ``max_speed``, plus ``slack``; the time from
    :func:`motion_time`) is refused; only when ``confirmations`` readings in a row agree
    on the new place (a sensor or a simulated axis restarted elsewhere) is it accepted —
    ``accept`` then says it was a jump, so a loop can hold the new place instead of
    chasing anything.
    """

    def __init__(self, max_speed, speed_factor=JUMP_SPEED_FACTOR, slack=JUMP_SLACK_M,
                 confirmations=5):
        self.max_speed, self.speed_factor = float(max_speed), float(speed_factor)
        self.slack, self.confirmations = float(slack), int(confirmations)
        self.position = self.time = self.stamp = None
        self._jumped = []

    def reset(self):
        """Forget the last reading (after a sensor outage any first reading is taken)."""
        self.position = self.time = self.stamp = None
        self._jumped.clear()

    def accept(self, position, time, stamp=0.0):
        """(taken, jumped) for a reading received at ``time`` and stamped ``stamp`` (s)."""
        if self.position is not None:
            elapsed = motion_time(time - self.time, stamp - self.stamp)
            allowed = self.speed_factor * self.max_speed * elapsed + self.slack
            if abs(position - self.position) > allowed:
                if self._jumped and abs(position - self._jumped[-1]) > self.slack:
                    self._jumped.clear()
                self._jumped.append(position)
                if len(self._jumped) < self.confirmations:
                    return False, False
                self._jumped.clear()
                self.position, self.time, self.stamp = position, time, stamp
                return True, True
        self._jumped.clear()
        self.position, self.time, self.stamp = position, time, stamp
        return True, False
