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

"""Move metrics: the residual-swing fit on measured signals and the per-move figures."""
import math

import numpy as np
import pytest

from swingfree_ros.estimation.metrics import align_recording, move_metrics, recorded_motion, \
    recording_metrics, residual_from_amplitude, swing_amplitude

OMEGA = 4.5


def _swing(amplitude, omega=OMEGA, offset=0.0, step=0.0, noise=0.0, seed=1, duration=6.0):
    t = np.arange(0.0, duration, 1e-3)
    theta = offset + amplitude * np.sin(omega * t + 0.7)
    if noise:
        theta = theta + np.random.default_rng(seed).normal(0.0, noise, t.size)
    if step:
        theta = np.round(theta / step) * step
    return t, theta


def test_amplitude_of_a_clean_sinusoid():
    t, theta = _swing(0.05)
    assert swing_amplitude(t, theta, 1.0, OMEGA) == pytest.approx(0.05, rel=1e-6)


def test_amplitude_is_robust_to_quantisation_noise_offset_and_frequency_error():
    step = math.radians(0.08)
    t, theta = _swing(math.radians(0.5), omega=OMEGA * 1.08, offset=math.radians(0.3),
                      step=step, noise=0.5 * step)
    amp = swing_amplitude(t, theta, 2.0, OMEGA)
    assert math.degrees(amp) == pytest.approx(0.5, abs=0.01)


def test_a_still_signal_has_a_residual_below_the_resolution():
    step = math.radians(0.08)
    t, theta = _swing(0.0, step=step, noise=0.5 * step)
    assert math.degrees(swing_amplitude(t, theta, 2.0, OMEGA)) < 0.01


def test_damped_swing_with_known_damping():
    t = np.arange(0.0, 8.0, 1e-3)
    zeta = 0.02
    s = t - 2.0
    wd = OMEGA * math.sqrt(1 - zeta ** 2)
    theta = 0.1 * np.exp(-zeta * OMEGA * s) * np.cos(wd * s)
    assert swing_amplitude(t, theta, 2.0, OMEGA, zeta=zeta) == pytest.approx(0.1, rel=1e-3)


def test_residual_from_amplitude_inverts_the_analogous_system():
    # theta = (wn^2/g)(xe - y): a 0.3 m unshaped step swings 0.3 * wn^2 / g rad
    amp = 0.3 * OMEGA ** 2 / 9.81
    assert residual_from_amplitude(amp, 0.3, OMEGA) == pytest.approx(1.0)
    assert residual_from_amplitude(amp, -0.3, OMEGA) == pytest.approx(1.0)
    with pytest.raises(ValueError, match='distance'):
        residual_from_amplitude(amp, 0.0, OMEGA)


def test_too_short_a_window_is_refused():
    t, theta = _swing(0.05, duration=2.0)
    with pytest.raises(ValueError, match='period'):
        swing_amplitude(t, theta, 1.5, OMEGA)


def test_move_metrics_of_synthetic_series():
    t = np.arange(0.0, 6.0, 1e-3)
    start, duration = 0.2, 1.8
    s = np.clip((t - start) / duration, 0.0, 1.0)
    setpoint = 0.1 + 0.3 * s
    position = setpoint - 0.002 * np.sin(np.pi * s)
    swing = np.where(t > start + duration, 0.01 * np.sin(OMEGA * t), 0.0)
    command = np.clip(5.0 * np.sin(np.pi * s), -1.0, 1.0)
    m = move_metrics(t, setpoint, position, swing, move_start=start, duration=duration,
                     distance=0.3, target=0.4, omega_n=OMEGA, command=command,
                     swing_true=swing, position_true=position)
    assert m['move_time_s'] == duration
    assert m['residual_swing_deg'] == pytest.approx(math.degrees(0.01), rel=1e-4)
    assert m['residual_swing_true_deg'] == pytest.approx(m['residual_swing_deg'])
    assert m['residual_relative'] == pytest.approx(residual_from_amplitude(0.01, 0.3, OMEGA),
                                                   rel=1e-4)
    assert m['peak_swing_deg'] == pytest.approx(math.degrees(0.01), rel=1e-3)
    assert m['max_tracking_error_m'] == pytest.approx(0.002, rel=1e-3)
    assert m['final_position_error_m'] == pytest.approx(0.0, abs=1e-12)
    assert m['peak_command'] == 1.0
    # |5 sin(pi s)| >= 1 for s in [0.064, 0.936]: 0.872 of the 1.8 s move
    assert m['saturation_time_s'] == pytest.approx(0.872 * 1.8, abs=0.01)


def _recording(zeta=0.0):
    """A move as the topics carry it: potentiometers at 1 kHz, the setpoint at 500 Hz,
    truth at 1 kHz 0.2 ms later, commands at 200 Hz (receipt times)."""
    start, duration = 0.2, 1.8

    def setpoint(t):
        return 0.1 + 0.3 * np.clip((t - start) / duration, 0.0, 1.0)

    def swing(t):
        s = t - (start + duration)
        return np.where(s > 0.0, 0.01 * np.exp(-zeta * OMEGA * s)
                        * np.sin(OMEGA * math.sqrt(1 - zeta ** 2) * s), 0.0)

    t_js = np.arange(0.0, 6.0, 1e-3)
    t_sp = np.arange(0.0, 6.001, 2e-3)
    t_cmd = np.arange(0.0, 6.001, 5e-3)
    recording = {
        'joint_states': {'t': t_js, 'link': setpoint(t_js) - 0.001, 'swing': swing(t_js)},
        'setpoint': {'t': t_sp, 'position': setpoint(t_sp)},
        'true_state': {'t': t_js + 2e-4, 'link': setpoint(t_js + 2e-4),
                       'swing': swing(t_js + 2e-4)},
        'valve_command': {'t': t_cmd, 'u': 0.5 * np.sin(t_cmd)},
    }
    move = {'start_time': start, 'duration': duration, 'distance': 0.3, 'target': 0.4,
            'omega_n': OMEGA, 'damping': zeta, 'method': 'cycloid'}
    return move, recording, setpoint


def test_recording_is_put_on_the_potentiometer_time_base():
    _, recording, setpoint = _recording()
    series = align_recording(recording)
    t = recording['joint_states']['t']
    assert np.array_equal(series['t'], t)
    assert np.array_equal(series['swing'], recording['joint_states']['swing'])
    # piecewise linear with its corners on setpoint samples: interpolation is exact
    assert np.max(np.abs(series['setpoint'] - setpoint(t))) < 1e-12
    # truth starts 0.2 ms later (its first value held), corners between its samples
    assert series['link_true'][0] == setpoint(2e-4)
    assert np.max(np.abs(series['link_true'] - setpoint(t))) < 3e-5
    assert np.max(np.abs(series['swing_true'][1:] - recording['joint_states']['swing'][1:])) \
        < 1e-5
    assert np.max(np.abs(series['command'] - 0.5 * np.sin(t))) < 1e-5
    # topics not recorded (or recorded empty) add no series
    partial = {k: recording[k] for k in ('joint_states', 'setpoint')}
    partial['valve_command'] = {'t': np.empty(0), 'u': np.empty(0)}
    assert set(align_recording(partial)) == {'t', 'link', 'swing', 'setpoint'}
    with pytest.raises(ValueError, match='setpoint'):
        align_recording({**partial, 'setpoint': {'t': np.empty(0), 'position': np.empty(0)}})


def test_recording_metrics_are_the_move_metrics_of_the_aligned_series():
    move, recording, setpoint = _recording()
    figures = recording_metrics(move, recording)
    js = recording['joint_states']
    t = js['t']
    expected = move_metrics(t, setpoint(t), js['link'], js['swing'], move_start=0.2,
                            duration=1.8, distance=0.3, target=0.4, omega_n=OMEGA,
                            swing_true=js['swing'], position_true=setpoint(t),
                            command=0.5 * np.sin(t))
    assert set(figures) == set(expected)
    for key, value in expected.items():
        # truth 0.2 ms off the potentiometer samples: interpolated, not exact at corners
        assert figures[key] == pytest.approx(value, rel=1e-3, abs=5e-5), key
    assert figures['residual_swing_deg'] == pytest.approx(math.degrees(0.01), rel=1e-3)
    assert figures['max_tracking_error_m'] == pytest.approx(0.001, rel=1e-6)
    assert figures['peak_command'] == pytest.approx(0.5, abs=1e-5)
    partial = {k: recording[k] for k in ('joint_states', 'setpoint')}
    assert set(recording_metrics(move, partial)) == {
        'move_time_s', 'peak_swing_deg', 'residual_swing_deg', 'residual_relative',
        'max_tracking_error_m', 'rms_tracking_error_m', 'final_position_error_m'}


def test_recording_metrics_fit_with_the_moves_model_damping():
    move, recording, _ = _recording(zeta=0.05)
    damped = recording_metrics(move, recording)
    # the fit starts settle_s = 0.3 s after the move, where the swing has decayed
    at_fit_start = 0.01 * math.exp(-0.05 * OMEGA * 0.3)
    assert damped['residual_swing_deg'] == pytest.approx(math.degrees(at_fit_start),
                                                         rel=1e-3)
    undamped = recording_metrics({**move, 'damping': 0.0}, recording)
    assert abs(undamped['residual_swing_deg'] / damped['residual_swing_deg'] - 1.0) > 0.05


def test_excited_swing_of_a_measured_motion_is_the_residual_definition():
    from swingfree_ros.estimation.metrics import excited_swing
    from swingfree_ros.foundation.physics import swing_per_deflection
    from swingfree_ros.shaping import MoveSpec, plan_move
    from swingfree_ros.shaping.residual import residual
    t = np.arange(-0.5, 2.5, 2e-3)
    for method in ('cycloid', 'zv'):
        plan = plan_move(MoveSpec(method, 1.8, start=0.15, distance=0.3, omega_n=OMEGA))
        expected = residual(plan, OMEGA) * 0.3 * swing_per_deflection(OMEGA)
        assert excited_swing(t, plan.sample(t)[0], OMEGA) == pytest.approx(expected, abs=1e-5)
    # a held link that does not move excites nothing; a 5 mm step excites what a step does
    assert excited_swing(t, np.full(t.size, 0.3), OMEGA) == 0.0
    step = np.where(t < 1.0, 0.3, 0.305)
    assert excited_swing(t, step, OMEGA) == pytest.approx(
        0.005 * swing_per_deflection(OMEGA), rel=1e-3)
    with pytest.raises(ValueError, match='omega'):
        excited_swing(t, step, 0.0)


def test_state_amplitude_of_a_free_swing_is_its_amplitude_at_every_sample():
    from swingfree_ros.estimation.metrics import state_amplitude
    t = np.arange(0.0, 3.0, 1e-3)
    theta = 0.1 * np.sin(OMEGA * t + 0.3)
    rate = 0.1 * OMEGA * np.cos(OMEGA * t + 0.3)
    assert state_amplitude(theta, rate, OMEGA) == pytest.approx(np.full(t.size, 0.1))
    with pytest.raises(ValueError, match='shape'):
        state_amplitude(theta, rate[1:], OMEGA)


def test_a_trajectory_residual_is_relative_to_its_largest_excursion():
    move, recording, _ = _recording()
    point_to_point = recording_metrics(move, recording)
    trajectory = recording_metrics({**move, 'reference_distance': 0.6}, recording)
    assert trajectory['residual_swing_deg'] == point_to_point['residual_swing_deg']
    assert trajectory['residual_relative'] == pytest.approx(
        0.5 * point_to_point['residual_relative'])


def test_the_recorded_motion_of_a_setpoint_stream():
    """Up at 0.1 m/s from 1 s, back at -0.1 m/s from 2 s, still from 2.5 s."""
    t = np.arange(0.0, 4.0, 2e-3)
    velocity = np.where(t < 1.0, 0.0, np.where(t < 2.0, 0.1, np.where(t < 2.5, -0.1, 0.0)))
    position = 0.2 + np.concatenate(([0.0], np.cumsum(velocity[:-1]) * 2e-3))
    recording = {'setpoint': {'t': t, 'position': position, 'velocity': velocity},
                 'joint_states': {'t': t, 'link': position, 'swing': 0.01 * np.sin(OMEGA * t)}}
    motion = recorded_motion(recording, OMEGA)
    assert motion['start_time'] == pytest.approx(1.0) and motion['start'] == 0.2
    assert motion['duration'] == pytest.approx(1.5)
    assert motion['target'] == pytest.approx(0.25)
    assert motion['distance'] == pytest.approx(0.05)
    assert motion['reference_distance'] == pytest.approx(0.1)
    assert recording_metrics(motion, recording)['residual_swing_deg'] == pytest.approx(
        math.degrees(0.01), rel=1e-3)
    still = {'setpoint': {**recording['setpoint'], 'velocity': np.zeros(t.size)}}
    with pytest.raises(ValueError, match='the recorded setpoint never moves'):
        recorded_motion(still, OMEGA)
