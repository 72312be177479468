"""The launch file (launch/launch_ros are not installable here): its nodes must be
process_group.GRAPH_NODES (what `swingfree bringup` starts), each a console script of
setup.py pointing at an existing node module with main()."""
import ast
import importlib.util
from pathlib import Path

from swingfree_ros.process_group import GRAPH_NODES

ROOT = Path(__file__).resolve().parent.parent


def _console_scripts():
    tree = ast.parse((ROOT / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    entries = ast.literal_eval(value)
                    return dict(e.replace(' ', '').split('=', 1) for e in entries)
    raise AssertionError('no console_scripts in setup.py')


def _launch_tree():
    return ast.parse((ROOT / 'launch' / 'swingfree_launch.py').read_text())


def _launch_nodes():
    for node in _launch_tree().body:
        if isinstance(node, ast.Assign) and node.targets[0].id == 'NODES':
            return ast.literal_eval(node.value)
    raise AssertionError('launch file has no NODES tuple')


def test_launch_nodes_are_setup_entry_points_with_main():
    scripts = _console_scripts()
    nodes = _launch_nodes()
    assert len(nodes) == len(set(nodes)), f'duplicate node in the launch file: {nodes}'
    for name in nodes:
        assert scripts[name] == f'swingfree_ros.nodes.{name}:main'
        spec = importlib.util.find_spec(f'swingfree_ros.nodes.{name}')
        assert spec is not None, f'{name}: module missing'
        assert 'def main(' in Path(spec.origin).read_text()


def test_launch_file_starts_each_node_by_package_executable_and_params():
    calls = [n for n in ast.walk(_launch_tree())
             if isinstance(n, ast.Call) and getattr(n.func, 'id', '') == 'Node']
    assert len(calls) == 1   # one Node(...) inside the loop over NODES
    keywords = {k.arg: k.value for k in calls[0].keywords}
    assert isinstance(keywords['package'], ast.Name) and keywords['package'].id == 'PACKAGE'
    assert keywords['executable'].id == keywords['name'].id == 'name'
    assert ast.unparse(keywords['parameters']) == '[params_file]'
    source = (ROOT / 'launch' / 'swingfree_launch.py').read_text()
    assert "PACKAGE = 'swingfree_ros'" in source
    assert "'config', 'swingfree.yaml'" in source and "'fastdds_loopback.xml'" in source


def test_bringup_starts_the_same_nodes_as_the_launch_file():
    assert set(_launch_nodes()) == {spec.name for spec in GRAPH_NODES}
    for spec in GRAPH_NODES:
        assert spec.module == f'swingfree_ros.nodes.{spec.name}'
