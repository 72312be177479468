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

"""The hydraulic axis: equilibrium, energy, model agreement, valve characteristic."""
from dataclasses import replace
import math

import numpy as np
import pytest

from swingfree_ros.rig import make_axis, MODELS, RigParams
from swingfree_ros.rig.hydraulics import full_spool_speeds


@pytest.fixture(scope='module')
def rig():
    return RigParams.default()


def test_static_equilibrium_is_computed_and_holds_still(rig):
    axis = make_axis(rig, 'full')
    p1, p2 = axis.equilibrium_pressures
    assert p1 / 1e5 == pytest.approx(26.5, abs=0.1)
    assert p2 / 1e5 == pytest.approx(43.5, abs=0.1)
    assert p1 * rig.cylinder.piston_area_m2 == pytest.approx(p2 * rig.cylinder.annulus_area_m2)
    for _ in range(2000):
        axis.step(axis.equilibrium_command, 1e-3)
    state = axis.state
    assert state.t == pytest.approx(2.0)
    assert abs(state.x - rig.cylinder.start_position_m) < 1e-9
    assert abs(state.v) < 1e-9 and abs(state.theta) < 1e-9
    assert abs(state.p1 - p1) < 1.0 and abs(state.p2 - p2) < 1.0


@pytest.mark.parametrize('model', sorted(MODELS))
def test_every_model_holds_its_equilibrium_and_moves_both_ways(rig, model):
    axis = make_axis(rig, model)
    for _ in range(300):
        axis.step(axis.equilibrium_command, 1e-3)
    assert abs(axis.x - rig.cylinder.start_position_m) < 1e-8
    axis.step(0.5, 0.1)
    extended = axis.x
    assert extended > rig.cylinder.start_position_m + 0.01
    axis.step(-0.5, 0.2)
    assert axis.x < extended - 0.01


def _hydraulic_potential(p0, volume0, volume, beta):
    """-∫P dV for a sealed chamber with dP = -beta dV / V (P(V0) = p0)."""
    return -(p0 * (volume - volume0)
             - beta * (volume * math.log(volume / volume0) - volume + volume0))


def test_energy_is_conserved_with_the_valve_closed_and_no_friction(rig):
    """Sealed chambers are conservative springs: kinetic + swing + hydraulic energy holds."""
    sealed = replace(rig, valve=replace(rig.valve, leakage_opening=0.0),
                     cylinder=replace(rig.cylinder, internal_leakage_m3_per_s_pa=0.0),
                     link=replace(rig.link, viscous_friction_n_s_per_m=0.0))
    axis = make_axis(sealed, 'full')
    axis.reset(theta=0.3)
    axis.s = 0.0
    cyl = sealed.cylinder
    p10, p20 = axis.equilibrium_pressures
    v10 = cyl.dead_volume_a_m3 + cyl.piston_area_m2 * axis.x
    v20 = cyl.dead_volume_b_m3 + cyl.annulus_area_m2 * (cyl.stroke_m - axis.x)

    def energy():
        kinetic, swing = axis.kinetic_potential_energy()
        v1 = cyl.dead_volume_a_m3 + cyl.piston_area_m2 * axis.x
        v2 = cyl.dead_volume_b_m3 + cyl.annulus_area_m2 * (cyl.stroke_m - axis.x)
        beta = cyl.bulk_modulus_pa
        return (kinetic + swing + _hydraulic_potential(p10, v10, v1, beta)
                + _hydraulic_potential(p20, v20, v2, beta))
    start = energy()
    assert start == pytest.approx(2.0 * 9.81 * 0.40 * (1.0 - math.cos(0.3)))
    drift = 0.0
    for _ in range(5000):
        axis.step(0.0, 1e-3)
        drift = max(drift, abs(energy() - start))
    # stated tolerance: 1e-6 of the swing energy over 5 s (RK4, 4 substeps per ms)
    assert drift < 1e-6 * start
    assert abs(axis.th) > 0.0 and max(abs(axis.x - cyl.start_position_m), 0.0) < 1e-3


def _closed_loop_small_move(rig, model):
    """A short P-controlled move, noise-free pots: (link positions, swing angles)."""
    axis = make_axis(rig, model)
    kp, dt = 40.0, 1e-3
    t = np.arange(1500) * dt
    ref = rig.cylinder.start_position_m + 0.02 * (t - np.sin(2 * np.pi * t) / (2 * np.pi))
    ref = np.where(t < 1.0, ref, ref[1000])
    xs, ths = [], []
    for r in ref:
        axis.step(kp * (r - axis.x), dt)
        xs.append(axis.x)
        ths.append(axis.th)
    return np.array(xs), np.array(ths)


def test_linear_and_nonlinear_mechanics_agree_at_small_angles(rig):
    x_full, th_full = _closed_loop_small_move(rig, 'full')
    x_lin, th_lin = _closed_loop_small_move(rig, 'linear')
    peak = np.max(np.abs(th_full))
    assert 0.005 < peak < 0.05          # small angles: about 1 degree
    assert np.max(np.abs(th_full - th_lin)) < 0.01 * peak
    assert np.max(np.abs(x_full - x_lin)) < 1e-5


def test_quasi_static_model_tracks_the_compressible_one(rig):
    x_full, th_full = _closed_loop_small_move(rig, 'full')
    x_qs, th_qs = _closed_loop_small_move(rig, 'quasi_static')
    # docs/design.md §4: ~0.1 mm while moving; at rest both creep towards the holding spool
    # position at a leakage-set pace, and there the sharp-root quasi-static model drifts
    # faster (0.2 mm apart after 0.5 s)
    assert np.max(np.abs(x_full - x_qs)[:1000]) < 1e-4
    assert np.max(np.abs(x_full - x_qs)) < 3e-4
    assert np.max(np.abs(th_full - th_qs)) < 0.03 * np.max(np.abs(th_full))


def test_full_spool_speeds_are_asymmetric_as_the_cylinder(rig):
    extend, retract = full_spool_speeds(rig)
    assert extend == pytest.approx(0.60, abs=0.01)
    assert retract == pytest.approx(0.46, abs=0.01)
    axis = make_axis(rig, 'full')
    axis.step(1.0, 0.15)
    assert axis.v == pytest.approx(extend, rel=0.02)


def test_end_stop_holds_the_link_inside_the_stroke(rig):
    axis = make_axis(rig, 'full')
    for _ in range(1200):
        axis.step(1.0, 1e-3)
    assert rig.cylinder.stroke_m < axis.x < rig.cylinder.stroke_m + 2e-3
    assert abs(axis.v) < 1e-3
    low = rig.supply.tank_pressure_pa - rig.supply.pressure_clamp_below_tank_pa
    assert low <= axis.p2 and axis.p1 <= rig.supply.pressure_clamp_factor * 7e6


def test_bad_inputs_are_refused(rig):
    with pytest.raises(ValueError, match='model'):
        make_axis(rig, 'stiff')
    axis = make_axis(rig)
    with pytest.raises(ValueError, match='dt'):
        axis.step(0.0, 0.0)
    with pytest.raises(ValueError, match='NaN'):
        axis.step(float('nan'), 1e-3)
