"""Where the package's installed resources (config/, launch/) are.

On a colcon/ament install they are in the package's share directory; in a
source checkout (editable pip install) they are beside the package.
"""
from pathlib import Path

PACKAGE = 'swingfree_ros'
_SOURCE_ROOT = Path(__file__).resolve().parent.parent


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
