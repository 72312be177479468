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

"""Where the package's installed resources (config/, launch/) are, and reading YAML files.

On a colcon/ament install they are in the package's share directory; in a
source checkout (editable pip install) they are beside the package.
"""
from pathlib import Path

import yaml

PACKAGE = 'swingfree_ros'
_SOURCE_ROOT = Path(__file__).resolve().parents[2]


def share_dir() -> Path:
    """The share directory: ament index first, then the source checkout."""
    try:
        from ament_index_python.packages import get_package_share_directory, \
            PackageNotFoundError
    except ImportError:
        return _SOURCE_ROOT
    try:
        return Path(get_package_share_directory(PACKAGE))
    except (PackageNotFoundError, OSError):  # OSError: AMENT_PREFIX_PATH unset
        return _SOURCE_ROOT


def config_path(name: str) -> Path:
    """Absolute path of ``config/<name>``; raises FileNotFoundError naming the file."""
    path = share_dir() / 'config' / name
    if not path.is_file():
        raise FileNotFoundError(f'config file not found: {path}')
    return path


def load_yaml(path):
    """The content of a YAML file; a file that is not text or not YAML is a ValueError of
    one line naming the file and, for YAML, the line and column of the problem."""
    path = Path(path)
    try:
        with path.open(encoding='utf-8') as stream:
            return yaml.safe_load(stream)
    except UnicodeDecodeError as error:
        raise ValueError(f'{path}: not a text file (byte {error.start} is not UTF-8)') \
            from None
    except yaml.YAMLError as error:
        mark = getattr(error, 'problem_mark', None)
        where = '' if mark is None else f' (line {mark.line + 1}, column {mark.column + 1})'
        problem = getattr(error, 'problem', None) or 'cannot be parsed'
        raise ValueError(f'{path}: not valid YAML: {problem}{where}') from None
