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

"""`swingfree methods / plan / robustness` through the real dispatcher."""
import csv
import json
import math
import subprocess
import sys

import pytest

from swingfree_ros.frontends.cli.main import main
from swingfree_ros.shaping import METHODS


def run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_methods_lists_every_stable_name(capsys):
    status, out, _ = run(capsys, 'methods', '--json')
    assert status == 0 and json.loads(out) == METHODS
    status, out, _ = run(capsys, 'methods')
    assert [line.split()[0] for line in out.splitlines()] == list(METHODS)


def test_plan_ramp_cycloid_paper_numbers(capsys):
    status, out, _ = run(capsys, 'plan', '--method', 'ramp_cycloid', '--distance', '0.3',
                         '--duration', '1.8', '--period', '1.4', '--json')
    data = json.loads(out)
    assert status == 0
    assert data['y1'] == pytest.approx(0.1185, abs=5e-5)
    assert data['y2'] == pytest.approx(0.1815, abs=5e-5)
    assert data['peak_acceleration'] is None and len(data['velocity_steps']) == 2
    assert data['residual_at_design'] < 1e-9
    status, out, _ = run(capsys, 'plan', '--method', 'ramp_cycloid')
    assert 'y1                  0.118519' in out
    assert 'unbounded (velocity steps)' in out


def test_plan_zv_impulses_and_csv(capsys, tmp_path):
    path = tmp_path / 'zv.csv'
    status, out, _ = run(capsys, 'plan', '--method', 'zv', '--duration', '1.8', '--period',
                         '1.4', '--damping', '0.05', '--csv', str(path), '--rate', '500',
                         '--json')
    data = json.loads(out)
    assert status == 0 and len(data['impulse_times']) == 2
    assert sum(data['impulse_amplitudes']) == pytest.approx(1.0)
    rows = list(csv.reader(path.open()))
    assert rows[0] == ['t_s', 'position_m', 'velocity_m_s', 'acceleration_m_s2']
    assert len(rows) - 1 == data['csv_rows'] == 901
    assert float(rows[-1][0]) == pytest.approx(1.8) and float(rows[-1][1]) == pytest.approx(0.3)


def test_robustness_json_csv_plot(capsys, tmp_path):
    status, out, _ = run(capsys, 'robustness', '--methods', 'ramp_cycloid,zv,cycloid',
                         '--distance', '0.3', '--duration', '1.8', '--period', '1.4',
                         '--ratios', '0.5:1.5:101', '--csv', str(tmp_path / 'r.csv'),
                         '--plot', str(tmp_path / 'r.png'), '--json')
    data = json.loads(out)
    assert status == 0 and len(data['ratios']) == 101
    ramp = data['methods']['ramp_cycloid']['residual']
    zv = data['methods']['zv']['residual']
    assert ramp[40] == pytest.approx(0.073, abs=0.005)  # ratio 0.9
    assert zv[40] == pytest.approx(0.112, abs=0.005)
    assert data['methods']['cycloid']['band'] == [None, None]
    assert (tmp_path / 'r.png').stat().st_size > 10_000
    assert len(list(csv.reader((tmp_path / 'r.csv').open()))) == 102


def test_robustness_all_skips_moves_that_do_not_fit(capsys):
    status, out, err = run(capsys, 'robustness', '--methods', 'all', '--ratios', '0.9:1.1:3')
    assert status == 0
    assert 'skipping zvdd' in err and 'longer than 2.1 s' in err
    assert 'ramp_cycloid' in out and 'zvdd ' not in out


@pytest.mark.parametrize('argv, message', [
    (['plan', '--method', 'bogus'], "unknown method 'bogus'"),
    (['plan', '--method', 'zv', '--distance', 'nan'], 'distance must be finite'),
    (['plan', '--method', 'zv', '--duration', '-1.8'], 'duration must be > 0'),
    (['plan', '--method', 'zv', '--duration', '0'], 'duration must be > 0'),
    (['plan', '--method', 'zv', '--period', '0'], 'period must be > 0'),
    (['plan', '--method', 'zv', '--period', '-1.4'], 'period must be > 0'),
    (['plan', '--method', 'zv', '--rope-length', '0'], 'rope length must be > 0'),
    (['plan', '--method', 'zv', '--rope-length', '0.5', '--period', '1.4'],
     'argument --period: not allowed with argument --rope-length'),
    (['fastest', '--rope-length', '-1'], 'rope length must be > 0'),
    (['plan', '--method', 'zv', '--damping', '1'], r'damping must be in [0, 1)'),
    (['plan', '--method', 'zv', '--damping', '-0.2'], r'damping must be in [0, 1)'),
    (['plan', '--method', 'zv', '--smoothing', '-1'], 'smoothing must be >= 0'),
    (['plan', '--method', 'zvdd', '--duration', '1.8'], 'longer than 2.1 s'),
    (['plan', '--method', 'zv', '--max-velocity', '0.2'], 'shortest duration that passes'),
    (['robustness', '--methods', 'zv,nope'], 'unknown method(s) nope'),
    (['robustness', '--ratios', '1.5:0.5:10'], '--ratios needs 0 < LOW < HIGH'),
    (['robustness', '--ratios', 'abc'], '--ratios must be LOW:HIGH:COUNT'),
])
def test_bad_input_one_line_exit_2(capsys, argv, message):
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == ''
    lines = err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and 'Traceback' not in err


def test_console_script_bad_input_no_traceback():
    # A separate process through the module entry point: stderr and exit status as a user sees.
    proc = subprocess.run([sys.executable, '-m', 'swingfree_ros.frontends.cli.main', 'plan',
                           '--method', 'zv', '--period', 'nan'], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2 and proc.stdout == ''
    assert proc.stderr.strip() == 'swingfree plan: error: period must be finite, got nan'


def test_plan_with_a_rope_length_is_the_plan_of_the_equivalent_period(capsys):
    status, out, _ = run(capsys, 'plan', '--method', 'zvd', '--duration', '2.5',
                         '--rope-length', '0.5', '--json')
    by_rope = json.loads(out)
    period = 2 * math.pi * math.sqrt(0.5 / 9.81)
    status_period, out, _ = run(capsys, 'plan', '--method', 'zvd', '--duration', '2.5',
                                '--period', repr(period), '--json')
    assert status == status_period == 0
    assert by_rope['period'] == pytest.approx(period, rel=1e-12)
    by_period = json.loads(out)
    assert by_rope.keys() == by_period.keys()
    for key, value in by_rope.items():
        if isinstance(value, float):
            assert value == pytest.approx(by_period[key], rel=1e-12, abs=1e-15), key
        elif isinstance(value, list):
            assert value == pytest.approx(by_period[key], rel=1e-12), key
        else:
            assert value == by_period[key], key


def test_plan_takes_the_limits_of_a_limits_only_rig_file(capsys, tmp_path):
    rig = tmp_path / 'rig.yaml'
    rig.write_text('limits:\n  min_position_m: 0.0\n  max_position_m: 0.8\n'
                   '  max_velocity_m_s: 0.3\n  max_acceleration_m_s2: 2.0\n')
    status, out, err = run(capsys, 'plan', '--method', 'zv', '--distance', '0.3',
                           '--rig', str(rig))
    assert status == 2 and 'max_velocity 0.15 m/s exceeded' in err    # half the speed
    status, out, _ = run(capsys, 'plan', '--method', 'zv', '--distance', '0.3', '--duration',
                         '4.5', '--rig', str(rig), '--json')
    assert status == 0 and json.loads(out)['peak_velocity'] <= 0.15
