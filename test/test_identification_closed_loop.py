"""Identification on the simulated rig in closed loop, and re-planning after a wrong ωn."""
import numpy as np
import pytest

from swingfree_ros.control import ControllerGains
from swingfree_ros.identification import estimate_swing, plan_identification_move
from swingfree_ros.optimal import axis_limits
from swingfree_ros.rig import RigParams
from swingfree_ros.shaping import MoveSpec, plan_move
from swingfree_ros.simulation import simulate_closed_loop

RIG = RigParams.default()
GAINS = ControllerGains.for_rig(RIG)
LIMITS = axis_limits(RIG).for_move(1.0)
SETTLE = 0.3      # s after the move before the free swing is fitted
RECORD = 3.0      # s of potentiometer data


def identify(rig, omega_guess, start=0.15):
    """One identification move on the rig; the estimate from 3 s of the swing potentiometer."""
    plan = plan_identification_move(omega_guess, start, LIMITS)
    sim = simulate_closed_loop(plan, rig, GAINS, settle_s=SETTLE + RECORD + 0.1)
    t_from = sim.move_start + plan.duration + SETTLE
    return estimate_swing(sim.t, sim.theta_measured, t_from, t_from + RECORD,
                          quantum=rig.swing_pot.resolution)


@pytest.mark.parametrize('period, guess', [(0.8, 1.2), (1.4, 0.8), (2.2, 1.2), (3.0, 0.8)])
def test_targets_on_the_simulated_rig(period, guess):
    # short periods need a shorter pendulum (a compound pendulum cannot beat 2π√(r/g))
    rig = RIG.with_pendulum(period_s=period,
                            cg_distance_m=min(0.4, 0.8 * 9.81 * (period / 2 / np.pi) ** 2))
    omega = rig.pendulum.omega_n
    estimate = identify(rig, guess * omega)
    assert estimate.trusted, estimate.reasons
    assert abs(estimate.omega_n / omega - 1.0) < 0.005
    assert abs(estimate.zeta) < 0.01          # the rig's pendulum is undamped
    assert 2.0 < np.degrees(estimate.amplitude) < 8.0


def test_identification_move_stays_inside_stroke_and_limits():
    for start in (0.02, 0.2, 0.45, 0.58):
        plan = plan_identification_move(4.5, start, LIMITS)
        assert LIMITS.violations(plan) == []
        assert (plan.distance > 0) == (start < 0.3)


def test_identification_move_refuses_when_nothing_fits():
    from swingfree_ros.shaping import Limits
    with pytest.raises(ValueError, match='no identification move'):
        plan_identification_move(4.5, 0.3, Limits(0.299, 0.301, 0.5, 2.0))


def residual(plan):
    sim = simulate_closed_loop(plan, RIG, GAINS, settle_s=3.0)
    return sim.metrics()['residual_relative']


@pytest.mark.parametrize('method', ['zv', 'fastest'])
@pytest.mark.parametrize('error', [-0.2, 0.2])
def test_replanning_after_a_wrong_omega(method, error):
    omega = RIG.pendulum.omega_n
    unshaped = residual(plan_move(MoveSpec('cycloid', duration=2.0, start=0.15, distance=0.3,
                                           omega_n=omega)))
    spec = MoveSpec(method, duration=2.0, start=0.15, distance=0.3, omega_n=(1 + error) * omega)
    wrong = residual(plan_move(spec, LIMITS))
    estimate = identify(RIG, spec.omega_n)
    assert estimate.trusted, estimate.reasons
    replanned = plan_move(spec.replace(omega_n=estimate.omega_n,
                                       damping=estimate.zeta_for_shaping), LIMITS)
    after = residual(replanned)
    assert wrong > 0.2 * unshaped          # the wrong ωn really hurts
    assert after < 0.05 * unshaped


class Sequence:
    """Two plans back to back (the second starting ``t2`` s after the first), for the sim."""

    def __init__(self, first, second, t2):
        self.first, self.second, self.t2 = first, second, t2
        self.start, self.target = first.start, second.target
        self.distance = self.target - self.start
        self.duration = t2 + second.duration
        self.position_range = (min(first.position_range[0], second.position_range[0]),
                               max(first.position_range[1], second.position_range[1]))

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        early, late = self.first.sample(t), self.second.sample(t - self.t2)
        return tuple(np.where(t < self.t2, a, b) for a, b in zip(early, late))


def test_the_excited_swing_is_cancelled_with_the_identified_frequency():
    from swingfree_ros.identification import plan_swing_cancel
    from swingfree_ros.metrics import swing_amplitude
    omega = RIG.pendulum.omega_n
    ident = plan_identification_move(1.2 * omega, 0.15, LIMITS)
    sim = simulate_closed_loop(ident, RIG, GAINS, settle_s=SETTLE + RECORD + 0.1)
    t_from = sim.move_start + ident.duration + SETTLE
    estimate = estimate_swing(sim.t, sim.theta_measured, t_from, t_from + RECORD)
    t_cancel = t_from + RECORD + 0.05
    cancel = plan_swing_cancel(estimate, t_cancel, ident.target, LIMITS)
    assert LIMITS.violations(cancel) == []
    both = Sequence(ident, cancel, t_cancel - sim.move_start)
    after = simulate_closed_loop(both, RIG, GAINS, settle_s=3.0)
    before = swing_amplitude(sim.t, sim.theta, t_from, omega)
    left = swing_amplitude(after.t, after.theta, after.move_start + both.duration + 0.3, omega)
    assert np.degrees(before) > 2.0
    assert left < 0.05 * before


def test_session_collects_the_window_and_estimates():
    from swingfree_ros.identification import IdentificationSession
    omega = RIG.pendulum.omega_n
    plan = plan_identification_move(omega, 0.15, LIMITS)
    sim = simulate_closed_loop(plan, RIG, GAINS, settle_s=SETTLE + RECORD + 0.1)
    session = IdentificationSession(plan, sim.move_start, settle=SETTLE, record=RECORD)
    with pytest.raises(ValueError, match='only 0 swing samples'):
        session.estimate()
    done = [session.add(t, th) for t, th in zip(sim.t, sim.theta_measured)]
    assert done[-1] and not done[0]
    assert session.samples == pytest.approx(RECORD * 1000, abs=2)
    estimate = session.estimate()
    assert estimate.trusted and abs(estimate.omega_n / omega - 1) < 0.005
