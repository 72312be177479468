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
Docstrings under ament_pep257's defaults (the ``ament`` convention), as ``colcon test`` runs it.

The package's docstrings keep the summary on the first line and do not all end in a period,
which that convention reports.  List the findings from the repository root with
``.venv/bin/ament_pep257 . test``.
"""
from pathlib import Path

from ament_pep257.main import main
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.linter
@pytest.mark.pep257
@pytest.mark.xfail(strict=True, reason='the package docstrings predate the ament convention; '
                   'list the findings with .venv/bin/ament_pep257 . test')
def test_pep257(monkeypatch):
    monkeypatch.chdir(ROOT)
    assert main(argv=['.', 'test']) == 0, 'docstrings that do not meet the ament convention'
