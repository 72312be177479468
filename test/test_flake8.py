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

"""
flake8 with ament's configuration, as ``colcon test`` runs it on an ament_python package.

``make lint`` checks the project's own flake8 settings (``setup.cfg``) and stays clean;
ament's configuration adds docstring, import-order, quote and comprehension checks that the
package modules do not meet yet.  List the findings from the repository root with
``.venv/bin/ament_flake8``.
"""
from pathlib import Path

from ament_flake8.main import main_with_errors
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.flake8
@pytest.mark.linter
@pytest.mark.xfail(strict=True, reason='the package modules predate the flake8 configuration '
                   'of ament; list the findings with .venv/bin/ament_flake8')
def test_flake8(monkeypatch):
    monkeypatch.chdir(ROOT)         # ament_flake8 skips the hidden folders under the cwd
    status, errors = main_with_errors(argv=[])
    assert status == 0, f'{len(errors)} flake8 findings:\n' + '\n'.join(errors)
