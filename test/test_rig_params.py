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

"""Rig parameters: the default file matches docs/design.md §4; bad sets are refused by name."""
from dataclasses import replace
import math

import pytest
import yaml

from swingfree_ros.foundation.paths import config_path
from swingfree_ros.rig import make_axis, RigParameterError, RigParams


@pytest.fixture(scope='module')
def rig():
    return RigParams.default()


def test_default_file_is_design_rig(rig):
    assert rig.supply.supply_pressure_pa == 7.0e6
    assert rig.cylinder.piston_area_m2 == pytest.approx(math.pi / 4 * 0.032 ** 2, rel=1e-3)
    assert rig.cylinder.annulus_area_m2 == pytest.approx(
        math.pi / 4 * (0.032 ** 2 - 0.020 ** 2), rel=2e-3)
    # 24 l/min at 35 bar per edge
    q = rig.valve.flow_coefficient_m3_per_s_sqrt_pa * math.sqrt(35e5) * 60e3
    assert q == pytest.approx(24.0, rel=1e-3)
    assert rig.pendulum.omega_n == pytest.approx(4.50, abs=0.005)
    assert rig.link_pot.resolution * 1e3 == pytest.approx(0.163, abs=0.001)
    assert math.degrees(rig.swing_pot.resolution) == pytest.approx(0.08, abs=0.001)
    assert rig.substeps_per_tick == 4


def test_every_key_of_the_file_names_its_unit():
    data = yaml.safe_load(config_path('rig_default.yaml').read_text())
    unitless = {'overlap', 'leakage_opening', 'spool_damping', 'gain_error', 'bits',
                'noise_counts_rms', 'pressure_clamp_factor', 'substeps_per_tick'}
    units = ('_pa', '_m2', '_m', '_m3', '_hz', '_kg', '_n_per_m', '_n_s_per_m', '_kg_m2',
             '_m_per_s2', '_rad', '_m3_per_s_pa', '_m3_per_s_sqrt_pa')

    def keys(node):
        for key, value in node.items():
            if isinstance(value, dict):
                yield from keys(value)
            else:
                yield key
    for key in keys(data):
        assert key in unitless or key.endswith(units), key


def test_round_trip_through_dict(rig):
    assert RigParams.from_dict(rig.to_dict()) == rig


@pytest.mark.parametrize('section, key, value, named', [
    ('link', 'mass_kg', -1.0, 'link.mass_kg'),
    ('pendulum', 'mass_kg', 0.0, 'pendulum.mass_kg'),
    ('pendulum', 'inertia_cg_kg_m2', -0.01, 'pendulum.inertia_cg_kg_m2'),
    ('cylinder', 'dead_volume_a_m3', -1e-5, 'cylinder.dead_volume_a_m3'),
    ('cylinder', 'annulus_area_m2', 9e-4, 'cylinder.annulus_area_m2'),
    ('cylinder', 'start_position_m', 0.7, 'cylinder.start_position_m'),
    ('supply', 'supply_pressure_pa', 0.0, 'supply.supply_pressure_pa'),
    ('valve', 'spool_frequency_hz', float('nan'), 'valve.spool_frequency_hz'),
    ('valve', 'spool_damping', 1.2, 'valve.spool_damping'),
])
def test_bad_parameter_is_refused_by_name(rig, section, key, value, named):
    data = rig.to_dict()
    data[section][key] = value
    with pytest.raises(RigParameterError, match=named.replace('.', r'\.')):
        RigParams.from_dict(data)


def test_supply_not_above_tank_is_refused(rig):
    data = rig.to_dict()
    data['supply']['tank_pressure_pa'] = data['supply']['supply_pressure_pa']
    with pytest.raises(RigParameterError, match='supply_pressure_pa'):
        RigParams.from_dict(data)


def test_unknown_and_missing_keys_are_named(rig, tmp_path):
    data = rig.to_dict()
    data['valve']['spool_mass_kg'] = 1.0
    with pytest.raises(RigParameterError, match='spool_mass_kg'):
        RigParams.from_dict(data)
    data = rig.to_dict()
    del data['link']['mass_kg']
    path = tmp_path / 'rig.yaml'
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(RigParameterError, match='missing key.*mass_kg'):
        RigParams.from_yaml(path)


def test_true_pendulum_override_sets_period_and_refuses_the_impossible(rig):
    slower = rig.with_pendulum(period_s=1.6)
    assert slower.pendulum.period_s == pytest.approx(1.6, rel=1e-12)
    assert slower.pendulum.mass_kg == rig.pendulum.mass_kg
    # a compound pendulum is never faster than the point mass at r: 2 pi sqrt(r/g) = 1.27 s
    with pytest.raises(RigParameterError, match='true_period_s'):
        rig.with_pendulum(period_s=1.2)
    heavier = rig.with_pendulum(mass_kg=4.0)
    assert heavier.pendulum.omega_n > rig.pendulum.omega_n


def test_axis_without_equilibrium_inside_the_spool_range_is_refused(rig):
    # holding needs P2/P1 = A1/A2 = 8: the leakage bridge cannot get there within |s| < 1
    leaky = replace(rig, valve=replace(rig.valve, leakage_opening=0.5, overlap=0.5),
                    cylinder=replace(rig.cylinder, annulus_area_m2=1e-4))
    with pytest.raises(RigParameterError, match='equilibrium|leakage_opening'):
        make_axis(leaky)
