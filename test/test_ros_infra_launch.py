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

"""The launch file (launch/launch_ros are not installable here): its nodes must be
graph.GRAPH_NODES (what `swingfree bringup` starts), each a console script of
setup.py pointing at an existing node module with main(); run against stand-ins of the
launch classes, its description puts every node under the ``namespace`` argument."""
import ast
import importlib.util
import sys
import types
from pathlib import Path

import pytest

from swingfree_ros.foundation.graph import COMPOSED_NODES, GRAPH_NODES, SERVO_CONTAINER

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


def _launch_constant(name):
    for node in _launch_tree().body:
        if isinstance(node, ast.Assign) and node.targets[0].id == name:
            return ast.literal_eval(node.value)
    raise AssertionError(f'launch file has no {name}')


def _launch_nodes():
    return _launch_constant('NODES')


def test_launch_nodes_are_setup_entry_points_with_main():
    scripts = _console_scripts()
    nodes = _launch_nodes()
    assert len(nodes) == len(set(nodes)), f'duplicate node in the launch file: {nodes}'
    for name in nodes:
        assert scripts[name] == f'swingfree_ros.ros.nodes.{name}:main'
        spec = importlib.util.find_spec(f'swingfree_ros.ros.nodes.{name}')
        assert spec is not None, f'{name}: module missing'
        assert 'def main(' in Path(spec.origin).read_text()


def test_launch_file_starts_each_node_by_package_executable_and_params():
    calls = [n for n in ast.walk(_launch_tree())
             if isinstance(n, ast.Call) and getattr(n.func, 'id', '') == 'Node']
    assert len(calls) == 2   # one Node(...) inside the loop over NODES, the container
    named = [c for c in calls if any(k.arg == 'name' for k in c.keywords)]
    assert len(named) == 1
    keywords = {k.arg: k.value for k in named[0].keywords}
    assert isinstance(keywords['package'], ast.Name) and keywords['package'].id == 'PACKAGE'
    assert keywords['executable'].id == keywords['name'].id == 'name'
    assert ast.unparse(keywords['parameters']) == '[params_file]'
    (unnamed,) = [c for c in calls if c is not named[0]]
    container = {k.arg: k.value for k in unnamed.keywords}
    assert container['executable'].id == 'CONTAINER' and 'name' not in container
    assert ast.unparse(container['parameters']) == '[params_file]'
    source = (ROOT / 'launch' / 'swingfree_launch.py').read_text()
    assert "PACKAGE = 'swingfree_ros'" in source
    assert "'config', 'swingfree.yaml'" in source and "'fastdds_loopback.xml'" in source


def test_bringup_starts_the_same_nodes_as_the_launch_file():
    assert set(_launch_nodes()) == {spec.name for spec in GRAPH_NODES}
    for spec in GRAPH_NODES:
        assert spec.module == f'swingfree_ros.ros.nodes.{spec.name}'


def test_the_container_composes_the_same_nodes_everywhere():
    from swingfree_ros.ros.nodes import servo_container
    assert _launch_constant('COMPOSED') == COMPOSED_NODES
    assert _launch_constant('CONTAINER') == SERVO_CONTAINER.name
    assert _console_scripts()[SERVO_CONTAINER.name] == f'{SERVO_CONTAINER.module}:main'
    node_modules = [cls.__module__ for cls in servo_container.NODE_CLASSES]
    assert node_modules == [f'swingfree_ros.ros.nodes.{name}' for name in COMPOSED_NODES]


class _Recorded:
    """A stand-in for a launch/launch_ros class: it keeps what it was built with."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs

    def __eq__(self, other):
        return type(self) is type(other) and (self.args, self.kwargs) == \
            (other.args, other.kwargs)

    def __repr__(self):
        return f'{type(self).__name__}{self.args}{self.kwargs}'


class _StandInModule(types.ModuleType):
    """A module whose every attribute is a _Recorded subclass of that name (one per name)."""

    def __getattr__(self, name):
        if name.startswith('__'):
            raise AttributeError(name)
        cls = type(name, (_Recorded,), {})
        setattr(self, name, cls)
        return cls


@pytest.fixture
def launch_description(monkeypatch):
    """generate_launch_description() of the real file, run against stand-in launch modules."""
    modules = {name: _StandInModule(name) for name in (
        'launch', 'launch.actions', 'launch.conditions', 'launch.substitutions', 'launch_ros',
        'launch_ros.actions', 'ament_index_python', 'ament_index_python.packages')}
    modules['ament_index_python.packages'].get_package_share_directory = \
        lambda package: f'/share/{package}'
    for name, module in modules.items():
        monkeypatch.setitem(sys.modules, name, module)
    spec = importlib.util.spec_from_file_location(
        'swingfree_launch_under_test', ROOT / 'launch' / 'swingfree_launch.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.generate_launch_description(), modules


def _kind(action):
    return type(action).__name__


def test_the_launch_description_runs_every_node_in_the_namespace_argument(launch_description):
    description, modules = launch_description
    (actions,) = description.args
    configuration = modules['launch.substitutions'].LaunchConfiguration
    declared = {a.args[0]: a.kwargs['default_value'] for a in actions
                if _kind(a) == 'DeclareLaunchArgument'}
    assert declared['namespace'] == ''      # the root namespace unless given
    assert declared['params_file'] == '/share/swingfree_ros/config/swingfree.yaml'
    assert not [a for a in actions if _kind(a) == 'Node'], 'a node outside the rig group'
    groups = [a for a in actions if _kind(a) == 'GroupAction']
    assert len(groups) == 1
    (rig,) = groups[0].args
    # PushRosNamespace first: it applies to the actions after it, up to the group's end.
    assert _kind(rig[0]) == 'PushRosNamespace'
    assert rig[0].args == (configuration('namespace'),)
    *nodes, container = rig[1:]
    assert all(_kind(n) == 'Node' for n in rig[1:])
    assert [n.kwargs['name'] for n in nodes] == [spec.name for spec in GRAPH_NODES]
    conditions = modules['launch.conditions']
    composed = configuration('composed')
    assert declared['composed'] == 'false'
    for node in nodes:
        assert node.kwargs['package'] == 'swingfree_ros'
        assert node.kwargs['executable'] == node.kwargs['name']
        assert node.kwargs['parameters'] == [configuration('params_file')]
        assert 'namespace' not in node.kwargs    # an absolute one would escape the push
        assert node.kwargs['condition'] == (conditions.UnlessCondition(composed)
                                            if node.kwargs['name'] in COMPOSED_NODES else None)
    assert container.kwargs['executable'] == SERVO_CONTAINER.name
    assert container.kwargs['condition'] == conditions.IfCondition(composed)
    assert container.kwargs['parameters'] == [configuration('params_file')]
    assert 'name' not in container.kwargs and 'namespace' not in container.kwargs
