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

"""Residual swing (docs/design.md §2) against direct integration of the analogous system."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from swingfree_ros.estimation import analysis
from swingfree_ros.estimation.analysis import complex_frequency
from swingfree_ros.shaping import MoveSpec, plan_move, shaper


def integrated_residual(plan, omega, zeta):
    """Integrate xe'' + 2 z w xe' + w^2 xe = w^2 y + 2 z w y' (e = xe - y obeys
    e'' + 2 z w e' + w^2 e = -y'') on the sampled reference, then take the envelope of the
    free oscillation after T relative to an unshaped step's, Y / sqrt(1 - z^2)."""
    def rhs(t, state):
        pos, vel, _ = plan.sample(np.array(t))
        y = pos - plan.start
        return [state[1], omega ** 2 * (y - state[0])
                + 2 * zeta * omega * (vel - state[1])]

    # y is continuous (ramps step the velocity, not the position), so xe' has no kick.
    sol = solve_ivp(rhs, (0.0, plan.duration), [0.0, 0.0], method='DOP853', rtol=1e-11,
                    atol=1e-13, max_step=0.01)
    xe, xe_dot = sol.y[:, -1]
    e = xe - plan.distance  # and e' = xe' since y' = 0 after T
    wd = omega * math.sqrt(1 - zeta ** 2)
    amplitude = math.hypot(e, (xe_dot + zeta * omega * e) / wd)
    return amplitude * math.sqrt(1 - zeta ** 2) / abs(plan.distance)


@pytest.mark.parametrize('method, duration, zeta', [
    ('cycloid', 1.8, 0.0), ('poly345', 1.3, 0.0), ('ramp_cycloid', 1.8, 0.0),
    ('ramp_poly345', 1.2, 0.0), ('zv', 1.8, 0.0), ('ei', 2.0, 0.0), ('zvd', 2.2, 0.1),
    ('cycloid', 1.8, 0.1), ('ramp_cycloid', 1.8, 0.1),
])
@pytest.mark.parametrize('ratio', [0.8, 1.17])
def test_closed_form_residual_matches_numerical_integration(method, duration, zeta, ratio):
    plan = plan_move(MoveSpec(method, duration, distance=0.3, period=1.4, damping=zeta))
    omega = ratio * plan.omega_n
    expected = integrated_residual(plan, omega, zeta)
    assert float(analysis.residual(plan, omega, zeta)) == pytest.approx(expected, abs=1e-7)


def test_smoothed_ramp_residual_matches_integration():
    plan = plan_move(MoveSpec('ramp_cycloid', 1.8, distance=-0.3, start=0.4, period=1.4,
                              smoothing=0.15))
    omega = 0.9 * plan.omega_n
    assert float(analysis.residual(plan, omega)) == pytest.approx(
        integrated_residual(plan, omega, 0.0), abs=1e-7)


def test_unshaped_step_is_one_and_impulse_residual_is_singhose_v():
    # A single impulse is the unshaped step: residual 1 at any frequency and damping.
    assert analysis.impulse_residual([1.0], [0.0], np.array([1.0, 4.5]), 0.3) == \
        pytest.approx([1.0, 1.0])
    # Singhose's V(w, z) = exp(-z w tN) |sum A exp(z w t) exp(i wd t)| written out.
    amps, times = shaper('zvd', 4.5, 0.05)
    w, z = 5.1, 0.05
    wd = w * math.sqrt(1 - z * z)
    direct = math.exp(-z * w * times[-1]) * abs(sum(
        a * math.exp(z * w * t) * np.exp(1j * wd * t) for a, t in zip(amps, times)))
    assert float(analysis.impulse_residual(amps, times, w, z)) == pytest.approx(direct)


def test_residual_vs_ratio_is_the_vectorised_residual():
    plan = plan_move(MoveSpec('zv', 1.8, distance=0.3, period=1.4, damping=0.02))
    ratios = np.linspace(0.5, 1.5, 1000)
    sweep = analysis.residual_vs_ratio(plan, ratios)
    assert sweep.shape == (1000,)
    for i in (0, 333, 999):
        assert sweep[i] == pytest.approx(float(analysis.residual(plan, ratios[i] * plan.omega_n,
                                                                 0.02)))
    assert analysis.residual_vs_ratio(plan, [1.0], zeta=0.0)[0] > 1e-4


def test_band_width_of_zv_closed_form():
    # Undamped ZV: residual |cos(pi r / 2)|, so the 5 % band edges are 2 acos(+-0.05)/pi.
    amps, times = shaper('zv', 4.5)
    low, high = analysis.band_width(lambda r: analysis.impulse_residual(amps, times, 4.5 * r))
    # (band_width counts residuals within 1e-7 relative of the tolerance as inside)
    assert low == pytest.approx(2 * math.acos(0.05) / math.pi, abs=1e-7)
    assert high == pytest.approx(2 * math.acos(-0.05) / math.pi, abs=1e-7)
    unshaped = plan_move(MoveSpec('cycloid', 1.8, distance=0.3, period=1.4))
    assert all(math.isnan(v) for v in analysis.plan_band_width(unshaped))


def test_swing_amplitude_degrees():
    # 10 % residual of 0.3 m at 4.5 rad/s: 0.1 * 0.3 * 4.5^2 / 9.81 rad.
    assert analysis.swing_amplitude_deg(0.1, 0.3, 4.5) == pytest.approx(
        math.degrees(0.1 * 0.3 * 4.5 ** 2 / 9.81))


def test_bad_damping_refused():
    plan = plan_move(MoveSpec('zv', 1.8, distance=0.3, period=1.4))
    with pytest.raises(ValueError, match=r'damping ratio must be in \[0, 1\)'):
        analysis.residual(plan, 4.5, 1.0)


def test_impulse_transform_long_even_sequence_matches_direct_sum():
    rng = np.random.default_rng(1)
    amps = rng.random(300)
    times = 0.2 + 0.01 * np.arange(300)
    p = complex_frequency(np.linspace(1.0, 10.0, 50), 0.05)
    direct = np.array([sum(a * np.exp(-q * t) for a, t in zip(amps, times)) for q in p])
    assert np.allclose(analysis.impulse_transform(amps, times, p), direct, rtol=1e-12,
                       atol=1e-10)
