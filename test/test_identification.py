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

"""Estimator of ωn and ζ on synthetic potentiometer signals (12-bit quantiser + noise + offset)."""
import numpy as np
import pytest

from swingfree_ros.estimation.swing_estimate import estimate_swing, free_swing_start, TrustPolicy

COUNT = np.radians(0.08)  # docs/design.md §4: swing potentiometer ≈ 0.08°/count


def quantised_swing(period, zeta, amplitude_deg=3.0, duration=3.0, rate=1000.0, offset=0.01,
                    noise_counts=0.5, seed=0):
    """A damped free swing read through a 12-bit potentiometer with noise before the ADC."""
    rng = np.random.default_rng(seed)
    omega = 2.0 * np.pi / period
    t = np.arange(0.0, duration, 1.0 / rate)
    phase = rng.uniform(0.0, 2.0 * np.pi)
    theta = offset + np.radians(amplitude_deg) * np.exp(-zeta * omega * t) * np.cos(
        omega * np.sqrt(1.0 - zeta ** 2) * t + phase)
    counts = np.round((theta + rng.normal(0.0, noise_counts * COUNT, t.size)) / COUNT)
    return t, counts * COUNT, omega


@pytest.mark.parametrize('period', [0.8, 1.4, 2.2, 3.0])
@pytest.mark.parametrize('zeta', [0.0, 0.03])
def test_accuracy_targets_from_three_seconds(period, zeta):
    t, theta, omega = quantised_swing(period, zeta, seed=int(period * 10 + zeta * 100))
    estimate = estimate_swing(t, theta, quantum=COUNT)
    assert abs(estimate.omega_n / omega - 1.0) < 0.005
    assert abs(estimate.zeta - zeta) < 0.01
    assert estimate.trusted, estimate.reasons
    assert abs(estimate.offset - 0.01) < 2 * COUNT


def test_uncertainty_covers_the_error_across_seeds():
    errors, stds = [], []
    for seed in range(12):
        t, theta, omega = quantised_swing(1.4, 0.01, amplitude_deg=1.5, noise_counts=2.0,
                                          seed=seed)
        estimate = estimate_swing(t, theta)
        errors.append(estimate.omega_n - omega)
        stds.append(estimate.omega_n_std)
    # the reported 1-sigma is of the same order as the actual scatter (not 10x optimistic)
    assert np.std(errors) < 3.0 * np.mean(stds)
    assert np.mean(stds) < 10.0 * np.std(errors)


def test_quantum_is_inferred_from_the_levels():
    t, theta, _ = quantised_swing(1.4, 0.0)
    assert estimate_swing(t, theta).quantum == pytest.approx(COUNT, rel=1e-6)


def test_small_amplitude_is_not_trusted():
    t, theta, _ = quantised_swing(1.4, 0.0, amplitude_deg=0.4)
    estimate = estimate_swing(t, theta, quantum=COUNT)
    assert not estimate.trusted
    assert any('quantisation' in r for r in estimate.reasons)


def test_too_few_cycles_is_not_trusted():
    t, theta, _ = quantised_swing(3.0, 0.0, duration=1.5)
    estimate = estimate_swing(t, theta, quantum=COUNT)
    assert any('too few cycles' in r for r in estimate.reasons)


def test_noise_only_is_a_poor_fit():
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 3.0, 1e-3)
    theta = np.round(rng.normal(0.0, 3 * COUNT, t.size) / COUNT) * COUNT
    estimate = estimate_swing(t, theta, quantum=COUNT)
    assert not estimate.trusted
    assert any('poor fit' in r for r in estimate.reasons)


def test_implausible_range_is_reported():
    t, theta, _ = quantised_swing(1.4, 0.0)
    policy = TrustPolicy(omega_range=(1.0, 20.0))
    assert estimate_swing(t, theta, policy=policy).trusted
    narrow = TrustPolicy(omega_range=(1.0, 4.0))
    estimate = estimate_swing(t, theta, policy=narrow)
    assert any('outside the plausible range' in r for r in estimate.reasons)


def test_window_selection_ignores_the_forced_part():
    t, theta, omega = quantised_swing(1.4, 0.0, duration=4.0)
    theta = theta.copy()
    theta[t < 1.0] = 0.3 * np.sin(9.0 * t[t < 1.0])  # not a free swing
    estimate = estimate_swing(t, theta, t_from=1.0)
    assert abs(estimate.omega_n / omega - 1.0) < 0.005
    assert estimate.t_from >= 1.0


def test_free_swing_start_finds_the_end_of_the_link_move():
    t = np.arange(0.0, 3.0, 1e-3)
    link = np.clip(t / 1.2, 0.0, 1.0) * 0.3
    assert free_swing_start(t, link, tolerance=1e-3, settle=0.0) == pytest.approx(1.196, abs=2e-3)


@pytest.mark.parametrize('bad', [
    dict(t=[0.0, 1.0], theta=[0.0]),
    dict(t=np.arange(10.0), theta=np.zeros(10)),
    dict(t=np.arange(100.0)[::-1], theta=np.sin(np.arange(100.0))),
])
def test_bad_input_raises_value_error(bad):
    with pytest.raises(ValueError):
        estimate_swing(bad['t'], bad['theta'])


def test_constant_signal_raises():
    t = np.arange(0.0, 3.0, 1e-3)
    with pytest.raises(ValueError, match='constant'):
        estimate_swing(t, np.zeros_like(t))


def test_measure_swing_at_a_known_frequency_matches_the_metrics_definition():
    from swingfree_ros.estimation.swing_estimate import measure_swing
    from swingfree_ros.estimation.metrics import swing_amplitude
    t, theta, omega = quantised_swing(1.4, 0.0, amplitude_deg=0.5, duration=2.1, seed=7)
    left = measure_swing(t, theta, omega, quantum=COUNT)
    assert np.degrees(left.amplitude) == pytest.approx(0.5, abs=0.01)
    assert left.amplitude == pytest.approx(swing_amplitude(t, theta, t[0], omega, search=0.0),
                                           rel=1e-6)
    # the phase is right too: the fit predicts the noise-free swing a period later
    rng = np.random.default_rng(7)
    phase = rng.uniform(0.0, 2.0 * np.pi)
    later = t[-1] + 1.4
    truth = np.radians(0.5) * np.cos(omega * later + phase)
    assert left.swing_at(later)[0] == pytest.approx(truth, abs=np.radians(0.01))


def test_tracking_lag_of_a_delayed_link():
    from swingfree_ros.estimation.swing_estimate import tracking_lag
    from swingfree_ros.shaping import MoveSpec, plan_move
    plan = plan_move(MoveSpec('cycloid', duration=0.6, start=0.15, distance=0.05, omega_n=4.5))
    t = np.arange(0.0, 1.0, 2e-3)
    quantum = 0.163e-3
    link = np.round((plan.sample(t - 0.1 - 0.025)[0] + 2e-4) / quantum) * quantum
    assert tracking_lag(t, link, plan, 0.1) == pytest.approx(0.025, abs=1e-3)
    with pytest.raises(ValueError, match='more than'):
        tracking_lag(t, plan.sample(t - 0.1 - 0.5)[0], plan, 0.1)
    with pytest.raises(ValueError, match='does not follow'):
        tracking_lag(t, plan.sample(t - 0.12)[0] + 0.006 * np.sin(60.0 * t), plan, 0.1)
    with pytest.raises(ValueError, match='cannot measure the lag'):
        tracking_lag(t[t > 0.8], link[t > 0.8], plan, 0.1)


@pytest.mark.parametrize('bad', [dict(threshold_deg=0.0), dict(max_passes=0),
                                 dict(max_passes=2.5), dict(record_periods=0.5),
                                 dict(settle=-1.0), dict(max_share_left=0.0)])
def test_cancel_policy_rejects_bad_values(bad):
    from swingfree_ros.estimation.identification import CancelPolicy
    with pytest.raises(ValueError, match=next(iter(bad))):
        CancelPolicy(**bad)


def test_canceller_measures_before_the_next_pass():
    from swingfree_ros.estimation.identification import SwingCanceller
    t, theta, _ = quantised_swing(1.4, 0.0, amplitude_deg=3.0)
    estimate = estimate_swing(t, theta, quantum=COUNT)
    canceller = SwingCanceller(estimate)
    cancel = canceller.plan(3.0, 0.3)
    assert cancel.duration > 0 and canceller.passes == 1
    assert canceller.window.t_from == pytest.approx(3.0 + cancel.duration + 0.3)
    assert canceller.window.t_to - canceller.window.t_from == pytest.approx(1.5 * 1.4, rel=0.01)
    assert not canceller.again and canceller.left_deg is None and canceller.outcome is None
    with pytest.raises(ValueError, match='measure'):
        canceller.plan(8.0, cancel.target)
    with pytest.raises(ValueError, match='lag'):
        SwingCanceller(estimate, lag=1.0)


def _identify_on_a_slow_planner(plan_delay_s, rate=500.0):
    """identification_procedure driven as the shaper's servo loop drives it, with every plan
    ready only ``plan_delay_s`` after it was asked for (a busy machine); the load swings
    freely after the identification move and each cancelling pass leaves 0.01 deg.
    Returns the outcome and the lead (s) of every cancelling move planned."""
    from swingfree_ros.estimation.identification import IdentificationSession, \
        identification_procedure
    from swingfree_ros.foundation.steps import Compute, PlanStep, Record, Start, TooLate, WaitIdle
    from swingfree_ros.servo.shaper_core import prepare
    from swingfree_ros.shaping import Limits

    omega = 4.5
    procedure = identification_procedure(omega, 0.15, Limits(0.0, 0.6, 0.4, 5.0))
    now, idle_since, busy_until, leads = 100.0, None, 0.0, []
    step = next(procedure)
    try:
        while True:
            if isinstance(step, PlanStep):
                now += plan_delay_s
                step = procedure.send(prepare(step.function, step.args, rate))
            elif isinstance(step, Compute):
                step = procedure.send(step.function(*step.args))
            elif isinstance(step, Start) and step.at is not None and now > step.at:
                leads.append(step.at - idle_since)
                step = procedure.throw(TooLate(f'{now - step.at:.3f} s late'))
            elif isinstance(step, Start):
                if step.at is not None:
                    leads.append(step.at - idle_since)
                    now = step.at
                plan, started = step.prepared.plan, now
                busy_until = now + plan.duration
                step = procedure.send(started)
            elif isinstance(step, Record):
                window = step.window
                identifying = isinstance(window, IdentificationSession)
                amplitude = np.radians(4.0 if identifying else 0.01)
                for t in np.arange(now, window.t_to + 1.0 / rate, 1.0 / rate):
                    link = float(plan.sample(t - started)[0])
                    theta = amplitude * np.sin(omega * (t - busy_until)) if t > busy_until \
                        else 0.0
                    if window.add(t, np.round(theta / COUNT) * COUNT if identifying
                                  else theta, link):
                        break
                now = window.t_to
                step = procedure.send(True)
            elif isinstance(step, WaitIdle):
                now = idle_since = max(now, busy_until)
                step = procedure.send(now)
    except StopIteration as done:
        return done.value, leads


def test_a_cancelling_move_planned_too_late_is_planned_again_with_more_lead():
    (success, message), leads = _identify_on_a_slow_planner(0.3)
    assert success, message
    assert leads == pytest.approx([0.05, 0.1, 0.2, 0.4])
    assert '1 pass(es), 0.010 deg left' in message


def test_an_identification_whose_cancelling_moves_always_come_too_late_still_answers():
    (success, message), leads = _identify_on_a_slow_planner(10.0)
    assert success, message                   # the estimate stands; the swing is left
    assert leads == pytest.approx([0.05, 0.1, 0.2, 0.4, 0.8, 1.6])
    assert 'planned too late 6 times' in message and 'the swing is left' in message
