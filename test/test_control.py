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

"""Position controller (paper Fig. 12): control law, limits, bandwidth and margins."""
import math

import numpy as np
import pytest

from swingfree_ros.servo.control import (compensate_overlap, ControllerGains, loop_margins,
                                         PositionController)
from swingfree_ros.rig import make_axis, RigParams


@pytest.fixture(scope='module')
def rig():
    return RigParams.default()


def test_proportional_law_and_saturation():
    controller = PositionController()
    assert controller.update(0.101, 0.0, 0.100, 1e-3) == pytest.approx(0.04)
    assert controller.update(0.2, 0.0, 0.1, 1e-3) == 1.0
    assert controller.update(0.0, 0.0, 0.1, 1e-3) == -1.0


def test_feedforward_depends_on_direction():
    gains = ControllerGains(kff_extend_s_per_m=1.7, kff_retract_s_per_m=2.2)
    controller = PositionController(gains)
    assert controller.update(0.1, 0.2, 0.1, 1e-3) == pytest.approx(0.34)
    assert controller.update(0.1, -0.2, 0.1, 1e-3) == pytest.approx(-0.44)


def test_for_rig_inverts_the_full_spool_speeds(rig):
    gains = ControllerGains.for_rig(rig)
    assert 1.0 / gains.kff_extend_s_per_m == pytest.approx(0.60, abs=0.01)
    assert 1.0 / gains.kff_retract_s_per_m == pytest.approx(0.46, abs=0.01)
    assert gains.overlap_compensation == rig.valve.overlap
    assert gains.kp_per_m == 40.0


def test_integral_removes_offset_and_does_not_wind_up():
    gains = ControllerGains(kp_per_m=0.0, ki_per_m_s=10.0, integral_limit=0.5)
    controller = PositionController(gains)
    for _ in range(100):
        u = controller.update(0.01, 0.0, 0.0, 1e-3)
    assert u == pytest.approx(10.0 * 0.01 * 0.1)
    # a large error saturates the output: the integral stops growing
    gains = ControllerGains(kp_per_m=40.0, ki_per_m_s=10.0, integral_limit=0.5)
    controller = PositionController(gains)
    for _ in range(1000):
        controller.update(1.0, 0.0, 0.0, 1e-3)
    wound = controller.integral
    assert wound < 0.02
    controller.reset()
    assert controller.integral == 0.0


def test_overlap_compensation_is_continuous_and_adds_the_dead_zone():
    assert compensate_overlap(0.1, 0.02, 0.005) == pytest.approx(0.12)
    assert compensate_overlap(-0.1, 0.02, 0.005) == pytest.approx(-0.12)
    assert compensate_overlap(0.005, 0.02, 0.005) == pytest.approx(0.025)
    assert compensate_overlap(0.0025, 0.02, 0.005) == pytest.approx(0.0125)
    assert compensate_overlap(0.3, 0.0, 0.005) == 0.3


def test_enable_and_disable_ramp_the_output():
    controller = PositionController(ControllerGains(enable_ramp_s=0.1), enabled=False)
    assert controller.update(0.01, 0.0, 0.0, 1e-3) == 0.0
    controller.enable()
    outputs = [controller.update(0.01, 0.0, 0.0, 1e-3) for _ in range(100)]
    assert outputs[0] == pytest.approx(0.4 * 0.01)
    assert outputs[49] == pytest.approx(0.4 * 0.5)
    assert outputs[-1] == pytest.approx(0.4)
    assert all(b >= a for a, b in zip(outputs, outputs[1:]))
    controller.disable()
    outputs = [controller.update(0.01, 0.0, 0.0, 1e-3) for _ in range(100)]
    assert outputs[0] == pytest.approx(0.4 * 0.99)
    assert outputs[-1] == 0.0


def test_bad_gains_are_refused_by_name():
    with pytest.raises(ValueError, match='kp_per_m'):
        ControllerGains(kp_per_m=-1.0)
    with pytest.raises(ValueError, match='overlap_compensation'):
        ControllerGains(overlap_compensation=0.9)


def test_default_gain_gives_design_bandwidth_and_margins(rig):
    """docs/design.md §5: ≈ 3.7 Hz, 14.7 dB, 86° (this linearisation: 3.9 Hz, 17 dB, 85°)."""
    margins = loop_margins(rig, rate_hz=1000.0)
    assert 3.4 < margins['bandwidth_hz'] < 4.3
    assert 13.0 < margins['gain_margin_db'] < 20.0
    assert 80.0 < margins['phase_margin_deg'] < 90.0
    # doubling the gain doubles the crossover and costs 6 dB of gain margin
    double = loop_margins(rig, ControllerGains(kp_per_m=80.0), rate_hz=1000.0)
    assert double['crossover_hz'] == pytest.approx(2.0 * margins['crossover_hz'], rel=0.1)
    assert double['gain_margin_db'] == pytest.approx(margins['gain_margin_db'] - 6.0, abs=1.0)


def _measured_gain_db(rig, gains, frequency):
    """Closed-loop gain of a 5 mm sine on the nonlinear model (quasi-static, fast)."""
    axis = make_axis(rig, 'quasi_static')
    controller = PositionController(gains)
    x0, dt = axis.x, 1e-3
    t = np.arange(3000) * dt
    xs = np.empty_like(t)
    for k, tk in enumerate(t):
        ref = x0 + 0.005 * math.sin(2 * math.pi * frequency * tk)
        axis.step(controller.update(ref, 0.0, axis.x, dt), dt)
        xs[k] = axis.x
    keep = t > 1.0
    w = 2 * math.pi * frequency * t[keep]
    basis = np.column_stack((np.sin(w), np.cos(w), np.ones_like(w)))
    coef = np.linalg.lstsq(basis, xs[keep], rcond=None)[0]
    return 20 * math.log10(math.hypot(coef[0], coef[1]) / 0.005)


def test_measured_closed_loop_bandwidth_is_near_3_7_hz(rig):
    gains = ControllerGains()
    # measured here: -2.8 dB at 3.3 Hz, -3.8 dB at 4.2 Hz (-3 dB at about 3.5 Hz)
    assert _measured_gain_db(rig, gains, 3.0) > -3.0
    assert _measured_gain_db(rig, gains, 4.2) < -3.0


def test_a_position_glitch_is_refused_and_a_real_jump_confirmed():
    from swingfree_ros.servo.control import JumpFilter
    readings = JumpFilter(max_speed=0.5, confirmations=5)
    assert readings.accept(0.15, 0.0) == (True, False)
    assert readings.accept(0.1508, 0.002) == (True, False)     # 0.4 m/s: the axis can
    assert readings.accept(0.25, 0.004) == (False, False)      # 10 cm in 2 ms: a glitch
    assert readings.accept(0.1512, 0.006) == (True, False)
    # a sensor (or simulation) restarted elsewhere: believed once five readings agree
    taken = [readings.accept(0.40, 0.008 + 0.002 * i) for i in range(5)]
    assert taken == [(False, False)] * 4 + [(True, True)]
    assert readings.accept(0.4001, 0.02) == (True, False)
    # readings that jump but disagree among themselves never confirm each other
    jittery = [readings.accept(v, 0.03 + 0.002 * i) for i, v in enumerate((0.1, 0.5) * 4)]
    assert all(taken is False for taken, _ in jittery)
    readings.reset()
    assert readings.accept(0.05, 1.0) == (True, False)          # after a reset: any reading


def test_readings_that_arrive_bunched_are_judged_by_their_stamps_within_a_credit():
    """A receiver short of CPU takes several readings at once: what they moved in between
    is what their stamps say, but a stamp buys at most STAMP_CREDIT_S of motion."""
    from swingfree_ros.servo.control import JumpFilter, motion_time, STAMP_CREDIT_S
    assert motion_time(0.002, 0.0) == 0.002                    # no stamps: receipt times
    assert motion_time(0.0, 0.004) == 0.004                    # bunched: the stamps
    assert motion_time(0.0, 10.0) == STAMP_CREDIT_S            # a stamp buys no more
    assert motion_time(0.002, -1.0) == 0.002                   # nor takes any away
    readings = JumpFilter(max_speed=0.45)
    assert readings.accept(0.30, 1.0, stamp=50.000) == (True, False)
    # 1.2 mm in 4 ms of stamps (0.3 m/s), received in the same instant: a move
    assert readings.accept(0.3012, 1.0, stamp=50.004) == (True, False)
    # 10 cm claimed over 10 s of stamps, received at once: the credit allows 46 mm only
    assert readings.accept(0.4012, 1.0, stamp=60.004) == (False, False)
