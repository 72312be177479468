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

"""`swingfree params`: every node parameter and rig-file key from the schema tables.

The output is ``docs/parameters.md`` (``swingfree params --output docs/parameters.md``
regenerates it; a test keeps the two equal).
"""
from pathlib import Path

from swingfree_ros.ros.nodes.parameters import NODE_TABLES
from swingfree_ros.foundation.params import markdown
from swingfree_ros.rig.params import (
    CYLINDER, INTEGRATION, LINK, PENDULUM, POTENTIOMETER, SUPPLY, UNIT_SUFFIXED, VALVE)

RIG_SECTIONS = (SUPPLY, CYLINDER, VALVE, LINK, PENDULUM, POTENTIOMETER, INTEGRATION)


def document():
    """The parameter reference: one table per node, then one per rig-file section."""
    parts = ['# Parameters\n',
             'Generated from the parameter schema (`swingfree_ros/ros/nodes/parameters.py`, '
             '`swingfree_ros/rig/params.py`) by `swingfree params --output docs/parameters.md`; a '
             'test keeps this file, `config/swingfree.yaml` and the schema equal. Ranges: '
             '`[a, b]` closed, `(a, b)` open; a node refuses a value outside with '
             '`<name> must be a number in <range> (<unit>), got <value>`.\n',
             '## Node parameters\n',
             'Set them in `config/swingfree.yaml`, with `--ros-args -p name:=value` or at '
             'run time with `ros2 param set` (not the read-only ones); '
             '`ros2 param describe <node> <name>` shows the same description and range.\n']
    for name, table in NODE_TABLES.items():
        parts += [f'### {name}\n', markdown(table)]
    parts += ['## Rig file\n',
              'Keys of a rig file (`config/rig_default.yaml` has these defaults), section by '
              'section; a bad value is refused when the file loads, naming '
              '`<section>.<key>`. The potentiometer sections `potentiometers.link` and '
              '`potentiometers.swing` carry the unit in the key names of '
              f'{", ".join(f"`{key}`" for key in UNIT_SUFFIXED)} (`range_min_m`, '
              '`range_min_rad`); the swing potentiometer defaults to ±2.8597 rad. A rig file of '
              'limits alone (a `limits` section and optionally `pendulum`) is described in '
              '[rig.md](rig.md#a-real-axis-a-rig-file-of-limits-alone).\n']
    for table in RIG_SECTIONS:
        parts += [f'### {table.title}\n', markdown(table)]
    return '\n'.join(parts)


def _run(args):
    if args.node is None:
        text = document()
    elif args.node in NODE_TABLES:
        text = markdown(NODE_TABLES[args.node])
    else:
        raise ValueError(f'unknown node {args.node!r}; choose one of '
                         f'{", ".join(NODE_TABLES)}')
    if args.output is None:
        print(text, end='')
    else:
        Path(args.output).write_text(text, encoding='utf-8')


def register(subparsers):
    parser = subparsers.add_parser(
        'params', help='the node parameters and rig-file keys (markdown)',
        description='Print every node parameter and rig-file key with type, default, unit, '
                    'range and description, from the same tables the nodes and the rig '
                    'loader validate with (docs/parameters.md is this output).')
    parser.add_argument('--node', metavar='NAME',
                        help=f'one node only: {", ".join(NODE_TABLES)}')
    parser.add_argument('--output', metavar='FILE', help='write to FILE instead of printing')
    parser.set_defaults(func=_run)
