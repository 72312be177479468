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

"""`swingfree simulate` end to end (quasi-static model to stay fast)."""
import json

from swingfree_ros.frontends.cli.main import main


def test_simulate_prints_the_move_figures(capsys):
    assert main(['simulate', '--method', 'ramp_cycloid', '--distance', '0.3',
                 '--duration', '1.8', '--period', '1.4', '--model', 'quasi_static']) == 0
    out = capsys.readouterr().out
    for label in ('move time', 'peak swing', 'residual swing', 'tracking error',
                  'peak spool command', 'saturation time', 'real-time factor'):
        assert label in out


def test_simulate_json_with_a_different_true_pendulum(capsys, tmp_path):
    plot = tmp_path / 'run.png'
    assert main(['simulate', '--method', 'cycloid', '--model', 'quasi_static',
                 '--true-period', '1.6', '--feedforward', '--plot', str(plot), '--json']) == 0
    report = json.loads(capsys.readouterr().out)
    assert report['plant_period_s'] == 1.6
    assert report['start_m'] == 0.15
    metrics = report['metrics']
    assert metrics['residual_swing_deg'] > 5.0
    assert metrics['max_tracking_error_true_m'] < 1e-3
    assert plot.stat().st_size > 10_000


def test_bad_input_is_one_line_and_exit_2(capsys):
    assert main(['simulate', '--method', 'zv', '--true-period', '1.0']) == 2
    err = capsys.readouterr().err
    assert err.startswith('swingfree simulate: error:') and 'true_period_s' in err
    assert main(['simulate', '--method', 'zv', '--start', '0.5']) == 2
    assert 'stroke' in capsys.readouterr().err
