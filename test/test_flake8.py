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

"""flake8 through ament_flake8, as ``colcon test`` runs it on an ament_python package.

It runs with the package's own flake8 configuration (``setup.cfg``: pycodestyle and
pyflakes at 99 columns, the rules ``make lint`` applies) instead of ament's default file,
which adds the pep257 docstring convention and Google import order; the package's
docstrings follow their own convention (docs/ros.md, Tests).
"""
from pathlib import Path

from ament_flake8.main import main_with_errors
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(monkeypatch):
    monkeypatch.chdir(ROOT)         # ament_flake8 skips the hidden folders under the cwd
    status, errors = main_with_errors(argv=['--config', 'setup.cfg', 'swingfree_ros', 'test',
                                            'launch'])
    assert status == 0, f'{len(errors)} flake8 findings:\n' + '\n'.join(errors)
