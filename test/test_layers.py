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

"""The package's layers point one way: a module imports only from its own layer or below.

Every import of every module is checked, including the ones inside functions (a lazy
import is still a dependency).  The order, lowest first, and why each boundary is where
it is (docs/architecture.md gives the same order):

0. foundations — physics, graph, timing, scheduling, paths, params, plots, procedure,
   worker_pool: facts, names and tools every layer shares; they import nothing else of
   the package.
1. shaping — the reference inputs: profiles, shapers, the method registry, the residual
   definition they are designed against, the time-optimal profile.  A move is planned
   without analysis, rig or ROS; the LP planner is loaded only when a fastest move is.
2. analysis, optimal, identification, metrics, recommend — what is computed *about*
   moves (sweeps, comparisons, estimates, scores), from plans and time series; no rig
   model, so they hold for a real axis as for the simulated one.
3. rig, control, shaper_core, simulation — the servo loop: the simulated hydraulic axis,
   the position controller, the shaper's tick-by-tick decisions and the offline closed
   loop, which build on the planned moves, their metrics and the identification.
4. bags — storage, reading, repair and comparison of recordings: ROS-free (rosbags), so
   a bag can be read without the nodes that wrote it.
5. ROS — nodes, ros_env, process_group, live: rclpy and the running graph.
6. front-ends — cli, bench, reports: they put the layers below together for a user and
   are imported by nothing in the package (a benchmark does not import the CLI).
"""
import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / 'swingfree_ros'

#: (layer, module prefixes); a module belongs to the layer of its longest matching prefix.
LAYERS = (
    (0, ('swingfree_ros', 'swingfree_ros.physics', 'swingfree_ros.graph',
         'swingfree_ros.timing', 'swingfree_ros.paths', 'swingfree_ros.params',
         'swingfree_ros.plots', 'swingfree_ros.procedure', 'swingfree_ros.worker_pool',
         'swingfree_ros.scheduling')),
    (1, ('swingfree_ros.shaping',)),
    (2, ('swingfree_ros.analysis', 'swingfree_ros.optimal', 'swingfree_ros.identification',
         'swingfree_ros.metrics', 'swingfree_ros.recommend')),
    (3, ('swingfree_ros.rig', 'swingfree_ros.control', 'swingfree_ros.shaper_core',
         'swingfree_ros.simulation')),
    (4, ('swingfree_ros.bags',)),
    (5, ('swingfree_ros.nodes', 'swingfree_ros.ros_env', 'swingfree_ros.process_group',
         'swingfree_ros.live')),
    (6, ('swingfree_ros.cli', 'swingfree_ros.bench', 'swingfree_ros.reports')),
)
_PREFIXES = {prefix: layer for layer, prefixes in LAYERS for prefix in prefixes}


def layer_of(module):
    """Layer of a dotted module name (None if no prefix but the bare package matches)."""
    parts = module.split('.')
    for end in range(len(parts), 1, -1):
        prefix = '.'.join(parts[:end])
        if prefix in _PREFIXES:
            return _PREFIXES[prefix]
    return _PREFIXES['swingfree_ros'] if module == 'swingfree_ros' else None


def module_name(path):
    relative = path.relative_to(PACKAGE.parent).with_suffix('')
    parts = list(relative.parts)
    if parts[-1] == '__init__':
        parts.pop()
    return '.'.join(parts)


def _is_module(dotted):
    base = PACKAGE.parent.joinpath(*dotted.split('.'))
    return base.with_suffix('.py').is_file() or (base / '__init__.py').is_file()


def package_imports(path):
    """[(line, imported swingfree_ros module)] of a source file, function bodies included."""
    return imports_of(path.read_text(encoding='utf-8'), module_name(path),
                      path.name == '__init__.py')


def imports_of(source, name, is_package=False):
    """[(line, swingfree_ros module)] imported anywhere in ``source`` of module ``name``."""
    package = name if is_package else name.rpartition('.')[0]
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ''
            if node.level:
                anchor = package.split('.')[:len(package.split('.')) - node.level + 1]
                base = '.'.join(anchor + ([base] if base else []))
            for alias in node.names:
                # `from swingfree_ros.nodes import common` imports the module common
                full = f'{base}.{alias.name}'
                out.append((node.lineno, full if _is_module(full) else base))
    return sorted({(line, target) for line, target in out
                   if target == 'swingfree_ros' or target.startswith('swingfree_ros.')})


SOURCES = sorted(PACKAGE.rglob('*.py'))


def test_every_module_has_a_layer():
    missing = [module_name(p) for p in SOURCES if layer_of(module_name(p)) is None]
    assert not missing, f'modules without a layer (add them to LAYERS): {missing}'


@pytest.mark.parametrize('path', SOURCES, ids=lambda p: module_name(p))
def test_no_import_points_up(path):
    name = module_name(path)
    own = layer_of(name)
    if own is None:
        pytest.skip(f'{name} has no layer (test_every_module_has_a_layer fails)')
    upward = [f'{path.relative_to(PACKAGE.parent)}:{line}: {name} (layer {own}) imports '
              f'{target} (layer {layer_of(target)})'
              for line, target in package_imports(path)
              if layer_of(target) is not None and layer_of(target) > own]
    assert not upward, '\n'.join(upward)


def test_the_checker_sees_lazy_and_relative_imports():
    source = ('import numpy\n'
              'def f():\n    from swingfree_ros.rig import RigParams\n    return RigParams\n'
              'from .profiles import PROFILES\n'
              'from swingfree_ros import analysis\n')
    assert imports_of(source, 'swingfree_ros.shaping.probe') == [
        (3, 'swingfree_ros.rig'), (5, 'swingfree_ros.shaping.profiles'),
        (6, 'swingfree_ros.analysis')]
    assert layer_of('swingfree_ros.shaping.probe') == 1
    assert layer_of('swingfree_ros.rig.params') == 3 and layer_of('numpy') is None


def test_the_lp_planner_is_loaded_only_when_a_fastest_move_is_planned():
    code = """
import sys
from swingfree_ros.shaping import Limits, MoveRejected, MoveSpec, plan_move
heavy = ('swingfree_ros.shaping.time_optimal', 'swingfree_ros.optimal', 'swingfree_ros.rig',
         'swingfree_ros.analysis')
def loaded():
    return [m for m in heavy if m in sys.modules]
steps = [loaded()]
plan_move(MoveSpec('zv', 1.8, distance=0.3, period=1.4))
spec = MoveSpec('fastest', 0.0, distance=0.3, period=1.4)
try:
    plan_move(spec)
except MoveRejected:
    steps.append(loaded())
plan_move(spec, Limits(max_velocity=0.5, max_acceleration=2.0))
steps.append(loaded())
print(steps)
"""
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120, check=True)
    assert done.stdout.strip() == "[[], [], ['swingfree_ros.shaping.time_optimal']]"
