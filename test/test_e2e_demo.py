"""`swingfree demo` on the ROS graph: one short run, and the offline path and bad input."""
import json

import pytest

from swingfree_ros.cli.cmd_demo import DEMO_RT_PRIORITY, ros_demo, rt_priority_if_permitted
from swingfree_ros.cli.main import main


def test_ros_demo_measures_a_swing_free_zv_move_on_the_graph(tmp_path):
    lines = []
    result = ros_demo(['zv'], settle=2.0, log_dir=tmp_path, progress=lines.append,
                      record=False, rt_priority=rt_priority_if_permitted(DEMO_RT_PRIORITY))
    (row,) = result['rows']
    assert row['method'] == 'zv' and 'error' not in row
    assert abs(abs(row['target'] - row['start']) - 0.3) < 1e-9
    assert row['residual_relative'] < 0.03, (
        f"sim dropped {row['sim_dropped_s']} s, {row['watchdog_trips']} watchdog trips (load?)")
    assert abs(row['final_position_error_m']) < 1.5e-3
    assert any('ROS_DOMAIN_ID' in line for line in lines)
    assert (tmp_path / 'graph1' / 'shaper_node.log').is_file()


def test_demo_offline_path_is_kept(capsys, tmp_path):
    assert main(['demo', '--offline', '--json', '--out', str(tmp_path)]) == 0
    rows = {r['method']: r for r in json.loads(capsys.readouterr().out)['rows']}
    assert rows['ramp_cycloid']['residual'] < 1e-9


@pytest.mark.parametrize('argv,message', [
    (['--methods', 'zv,bogus'], 'unknown method(s) bogus'),
    (['--rate', '5'], '--rate must be in 10..2000 Hz'),
    (['--settle', '0.5'], '--settle must be >= 1.8 s'),
])
def test_demo_refuses_bad_input_before_starting_anything(capsys, argv, message):
    assert main(['demo', *argv]) == 2
    assert message in capsys.readouterr().err
