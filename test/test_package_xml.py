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

"""package.xml declares every ROS package the code imports, and no other."""
import ast
from importlib.metadata import packages_distributions
from pathlib import Path
import re
import sys
from xml.etree import ElementTree

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted([*(ROOT / 'swingfree_ros').rglob('*.py'), *(ROOT / 'launch').glob('*.py')])


def imported_modules(source):
    """Name the top-level module of every absolute import in ``source``, lazy ones too."""
    names = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names.update(alias.name.partition('.')[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.add(node.module.partition('.')[0])
    return names


def python_requirements():
    """Name the distributions requirements.txt and requirements-test.txt install that are
    not ROS packages (the second has the optional ones the tests run, such as Dask)."""
    lines = [line for name in ('requirements.txt', 'requirements-test.txt')
             for line in (ROOT / name).read_text().splitlines()]
    names = (re.match(r'[A-Za-z0-9_.-]+', line.strip()) for line in lines)
    return {name.group().lower() for name in names
            if name and not name.group().startswith('ros-')}


def ros_imports(modules, distributions, python_distributions):
    """
    Keep the modules that are ROS packages.

    That is every module but the standard library, this package and what a plain Python
    requirement installs: ``launch`` is a ROS package that pip cannot install, so a module
    no distribution provides counts as ROS.
    """
    return {module for module in modules
            if module not in sys.stdlib_module_names and module != 'swingfree_ros'
            and not {name.lower() for name in distributions.get(module, ())}
            & python_distributions}


def exec_depends():
    """Name the ROS packages package.xml declares (rosdep's python3-* keys left out)."""
    root = ElementTree.parse(ROOT / 'package.xml').getroot()
    return {element.text.strip() for element in root.iter('exec_depend')
            if not element.text.strip().startswith('python3-')}


def test_every_imported_ros_package_is_an_exec_depend_and_every_one_is_imported():
    modules = set().union(*(imported_modules(path.read_text()) for path in SOURCES))
    imported = ros_imports(modules, packages_distributions(), python_requirements())
    declared = exec_depends()
    assert imported - declared == set(), 'imported, not in package.xml'
    assert declared - imported == set(), 'in package.xml, imported nowhere'


def test_lazy_imports_count_and_python_packages_do_not():
    source = """
import os
import numpy as np
from rclpy.node import Node
from . import sibling
from swingfree_ros.foundation import graph


def later():
    from rosgraph_msgs.msg import Clock
    import launch_ros.actions
"""
    modules = imported_modules(source)
    assert modules == {'os', 'numpy', 'rclpy', 'swingfree_ros', 'rosgraph_msgs', 'launch_ros'}
    distributions = {'numpy': ['numpy'], 'rclpy': ['ros-rclpy'],
                     'rosgraph_msgs': ['ros-rosgraph-msgs']}
    assert ros_imports(modules, distributions, {'numpy'}) == \
        {'rclpy', 'rosgraph_msgs', 'launch_ros'}


def test_the_requirements_name_the_python_packages_and_not_the_ros_wheels():
    python = python_requirements()
    assert {'numpy', 'scipy', 'pyyaml', 'rosbags', 'mcap'} <= python
    assert not any(name.startswith('ros-') for name in python)
