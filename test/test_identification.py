"""Estimator of ωn and ζ on synthetic potentiometer signals (12-bit quantiser + noise + offset)."""
import numpy as np
import pytest

from swingfree_ros.identification import estimate_swing, free_swing_start, TrustPolicy

COUNT = np.radians(0.08)  # DESIGN.md §4: swing potentiometer ≈ 0.08°/count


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
