"""`swingfree recommend`, `swingfree fastest`, `swingfree identify` on the command line."""
import json

import pytest

from swingfree_ros.cli import cmd_fastest
from swingfree_ros.cli.main import main


def run(capsys, *argv):
    status = main(list(argv))
    out = capsys.readouterr()
    return status, out.out, out.err


def test_recommend_table_and_choice(capsys):
    status, out, _ = run(capsys, 'recommend', '--distance', '0.3', '--duration', '1.8',
                         '--period', '1.4', '--uncertainty', '10%',
                         '--methods', 'zv,zvd,ei,cycloid')
    assert status == 0
    assert 'recommended: zvd' in out
    lines = [line for line in out.splitlines() if line.strip().startswith('1 ')]
    assert lines and 'zvd' in lines[0]


def test_recommend_json_with_rig_limits(capsys):
    status, out, _ = run(capsys, 'recommend', '--distance', '0.3', '--duration', '1.8',
                         '--period', '1.4', '--start', '0.15', '--uncertainty', '0.2',
                         '--methods', 'zv,ei,zvd', '--rig', '--json')
    assert status == 0
    data = json.loads(out)
    assert data['choice'] == 'ei'
    assert data['limits']['max_velocity'] == pytest.approx(0.2979, abs=1e-3)
    for row in data['ranked']:
        assert row['peak_velocity'] <= data['limits']['max_velocity'] + 1e-12


@pytest.mark.parametrize('argv, message', [
    (['recommend', '--uncertainty', 'lots'], '--uncertainty'),
    (['recommend', '--uncertainty', '80%'], 'uncertainty'),
    (['recommend', '--methods', 'zv,nope'], 'unknown method'),
    (['fastest', '--robustness', 'maybe'], 'robustness'),
    (['fastest', '--vmax', '-1'], 'max_velocity'),
    (['fastest', '--period', '0'], '--period'),
])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, message):
    status, out, err = run(capsys, *argv)
    assert status == 2
    assert message in err and len(err.strip().splitlines()) == 1


def test_fastest_prints_each_candidate_beside_tr_and_lp(capsys):
    status, out, _ = run(capsys, 'fastest', '--distance', '0.3', '--period', '1.4',
                         '--vmax', '0.5', '--amax', '2')
    assert status == 0
    assert 'rigid bound Tr = 0.850 s' in out
    assert 'ZV-shaped rigid Tr + tn/2 = 1.550 s' in out
    assert 'fastest (LP)' in out and 'ramp_cycloid smoothed' in out


def test_fastest_json_bounds(capsys):
    status, out, _ = run(capsys, 'fastest', '--distance', '0.3', '--period', '1.4',
                         '--vmax', '0.5', '--amax', '2', '--robustness', 'zvd', '--json')
    assert status == 0
    data = json.loads(out)
    assert data['rigid_bound_s'] <= data['time_optimal_s']
    lp = next(c for c in data['candidates'] if c['method'].startswith('fastest'))
    assert lp['residuals']['1'] < 1e-8 and lp['within_limits']
    assert lp['duration_s'] == pytest.approx(data['time_optimal_s'])


def test_fastest_table_sweeps_the_distances(capsys, monkeypatch):
    monkeypatch.setattr(cmd_fastest, 'SWEEP', (0.1, 0.3))
    status, out, _ = run(capsys, 'fastest', '--table', '--json')
    assert status == 0
    data = json.loads(out)
    assert [d['distance'] for d in data] == [0.1, 0.3]
    for move in data:
        assert move['rigid_bound_s'] <= move['time_optimal_s'] <= move['zv_shaped_rigid_s']
