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

"""config/swingfree.yaml against the nodes: no duplicate keys, and every key is a
parameter the node declares, with the declared type (rclpy ignores an undeclared key
in a parameter file, so a typo or a stale key would otherwise go unnoticed).

The declared parameters come from constructing each node of graph.GRAPH_NODES
from its own entry point (``main`` with runtime.run_node intercepted to hand back the
node factory), without a parameter file and without spinning, in one child process on
a private loopback domain (swingfree_ros.ros.environment): the node classes take no context
argument, so they are built in rclpy's default context, which there is the child's own.
"""
import json
import subprocess
import sys

import pytest
import yaml

from swingfree_ros.foundation.graph import parameter_section
from swingfree_ros.foundation.paths import config_path
from swingfree_ros.foundation.graph import GRAPH_NODES

CONFIG = config_path('swingfree.yaml')
#: section key -> node name: every node section is keyed to apply under any namespace.
SECTIONS = {parameter_section(spec.name): spec.name for spec in GRAPH_NODES}
# rclpy Parameter.Type names by the Python type a YAML scalar/list loads as (bool before
# int: bool is an int subclass).
YAML_TYPES = ((bool, 'BOOL'), (int, 'INTEGER'), (float, 'DOUBLE'), (str, 'STRING'))

DECLARED_SCRIPT = '''
import importlib, json, sys
import rclpy
from swingfree_ros.ros.nodes import runtime
from swingfree_ros.foundation.graph import GRAPH_NODES

runtime.run_node = lambda factory, args=None: factory    # main() hands back its factory
rclpy.init(args=['--ros-args', '-p', f'bag_dir:={sys.argv[1]}'],    # the recorder opens one
           signal_handler_options=rclpy.SignalHandlerOptions.NO)
out = {}
for spec in GRAPH_NODES:
    node = importlib.import_module(spec.module).main()()
    out[spec.name] = {name: p.type_.name
                      for name, p in node.get_parameters_by_prefix('').items()}
    node.destroy_node()
rclpy.shutdown()
json.dump(out, sys.stdout)
'''


class UniqueKeyLoader(yaml.SafeLoader):
    """A SafeLoader that refuses a mapping with the same key twice (PyYAML keeps the last)."""


def _unique_mapping(loader, node, deep=False):
    keys = [loader.construct_object(key, deep=deep) for key, _ in node.value]
    for i, key in enumerate(keys):
        if key in keys[:i]:
            raise yaml.constructor.ConstructorError(
                None, None, f'duplicate key {key!r}', node.value[i][0].start_mark)
    return loader.construct_mapping(node, deep)


UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _unique_mapping)


def yaml_type(value):
    """The ROS parameter type a YAML value becomes (lists: the element type's array)."""
    if isinstance(value, list):
        if not value:
            raise ValueError('an empty list has no parameter type')
        kinds = {yaml_type(v) for v in value}
        if len(kinds) != 1:
            raise ValueError(f'mixed list {value!r}')
        return kinds.pop() + '_ARRAY'
    for kind, name in YAML_TYPES:
        if isinstance(value, kind):
            return name
    raise ValueError(f'no parameter type for {value!r}')


@pytest.fixture(scope='module')
def config():
    return yaml.load(CONFIG.read_text(), Loader=UniqueKeyLoader)


@pytest.fixture(scope='module')
def declared(ros_environment, tmp_path_factory):
    """node name -> {parameter: Parameter.Type name}, as each node declares them."""
    bag_dir = tmp_path_factory.mktemp('config_yaml') / 'bag'
    done = subprocess.run([sys.executable, '-c', DECLARED_SCRIPT, str(bag_dir)],
                          env=ros_environment, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_the_loader_refuses_duplicate_keys():
    text = 'shaper_node:\n  ros__parameters:\n    damping: 0.0\n    damping: 0.1\n'
    with pytest.raises(yaml.constructor.ConstructorError, match="duplicate key 'damping'"):
        yaml.load(text, Loader=UniqueKeyLoader)
    assert yaml.load('a: {b: 1}\nc: {b: 2}\n', Loader=UniqueKeyLoader) == \
        {'a': {'b': 1}, 'c': {'b': 2}}


def test_config_has_only_graph_nodes_and_ros_parameters(config):
    unknown = set(config) - {'/**'} - set(SECTIONS)
    assert not unknown, (f'sections no graph node reads under every namespace: '
                         f'{sorted(unknown)}; key them {sorted(SECTIONS)}')
    for section, body in config.items():
        assert list(body) == ['ros__parameters'], f'{section}: {list(body)}'


@pytest.mark.dds
def test_the_declared_parameters_are_found(declared):
    assert set(declared) == {spec.name for spec in GRAPH_NODES}
    assert declared['shaper_node']['method'] == 'STRING'
    assert declared['shaper_node']['max_position_m'] == 'DOUBLE'
    assert declared['axis_sim_node']['seed'] == 'INTEGER'
    assert declared['recorder_node']['topics'] == 'STRING_ARRAY'


@pytest.mark.dds
@pytest.mark.parametrize('node', [spec.name for spec in GRAPH_NODES])
def test_every_key_of_a_node_is_declared_by_it_with_that_type(config, declared, node):
    keys = config.get(parameter_section(node), {}).get('ros__parameters', {})
    undeclared = sorted(set(keys) - set(declared[node]))
    assert not undeclared, f'{node}: not declared by the node: {undeclared}'
    wrong = {k: (yaml_type(v), declared[node][k]) for k, v in keys.items()
             if yaml_type(v) != declared[node][k]}
    assert not wrong, f'{node}: (YAML type, declared type) differ: {wrong}'


@pytest.mark.dds
def test_every_shared_key_is_declared_by_some_node_with_that_type(config, declared):
    for key, value in config.get('/**', {}).get('ros__parameters', {}).items():
        types = {node: params[key] for node, params in declared.items() if key in params}
        assert types, f'/**: {key} is declared by no node'
        assert set(types.values()) == {yaml_type(value)}, f'/**: {key}: {types}'
