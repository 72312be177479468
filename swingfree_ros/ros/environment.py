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

"""The environment of every ROS process this project starts (no rclpy import).

All DDS traffic must stay on loopback (docs/design.md §7): discovery range
LOCALHOST, Fast DDS with the loopback/shared-memory profile, and a private
ROS_DOMAIN_ID so that parallel test runs and bring-ups never see each other.
Nodes spread over the computers of a rig use the LAN settings instead
(:func:`lan_environment`, docs/ros.md).
"""
import fcntl
import os
import socket
import tempfile
from pathlib import Path
from xml.etree import ElementTree

from swingfree_ros.foundation.paths import config_path

PROFILE_FILE = 'fastdds_loopback.xml'
# Domain ids 1..101 keep the RTPS ports (7400 + 250 * id + offsets) below the Linux
# ephemeral range; 0 is the ROS default and is left to other software.
DOMAIN_MIN, DOMAIN_MAX = 1, 101
_LOCK_DIR = Path(tempfile.gettempdir()) / 'swingfree_ros_domains'
_held_locks = {}


def _port_in_use(port: int) -> bool:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.bind(('127.0.0.1', port))
    except OSError:
        return True
    finally:
        sock.close()
    return False


def _domain_busy(domain_id: int) -> bool:
    """True if a DDS participant (id 0 or 1) already listens on this domain's unicast port."""
    base = 7400 + 250 * domain_id
    return any(_port_in_use(base + 10 + 2 * participant) for participant in (0, 1))


def allocate_domain_id(seed: int = None) -> int:
    """A free private domain id, reserved for this process until it exits.

    Starts from the PID (or ``seed``) and walks the range, skipping ids another
    swingfree process has reserved (flock on a file in the temp dir) or on which a
    DDS participant already runs.  Raises RuntimeError if all are taken.
    """
    span = DOMAIN_MAX - DOMAIN_MIN + 1
    start = (os.getpid() if seed is None else seed) % span
    _LOCK_DIR.mkdir(exist_ok=True)
    for offset in range(span):
        domain_id = DOMAIN_MIN + (start + offset) % span
        if domain_id in _held_locks:
            continue
        handle = open(_LOCK_DIR / f'{domain_id}.lock', 'w')
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        if _domain_busy(domain_id):
            handle.close()
            continue
        _held_locks[domain_id] = handle
        return domain_id
    raise RuntimeError(f'no free ROS_DOMAIN_ID in {DOMAIN_MIN}..{DOMAIN_MAX}')


def release_domain_id(domain_id: int) -> None:
    """Give a reserved domain id back (also happens implicitly at process exit)."""
    handle = _held_locks.pop(domain_id, None)
    if handle is not None:
        handle.close()


def validate_domain_id(domain_id: int) -> int:
    """Check a user-given domain id; raises ValueError naming the allowed range."""
    if not isinstance(domain_id, int) or not 0 <= domain_id <= 232:
        raise ValueError(f'domain id must be an integer in 0..232, got {domain_id!r}')
    return domain_id


#: Set for every node process, on loopback or a LAN.
_PROCESS_VARIABLES = {
    'RMW_IMPLEMENTATION': 'rmw_fastrtps_cpp',
    # Logs flushed line by line so a crash or SIGKILL keeps the last lines.
    'RCUTILS_LOGGING_BUFFERED_STREAM': '0',
    'PYTHONUNBUFFERED': '1',
}


def ros_variables(domain_id: int) -> dict:
    """The ROS/DDS variables alone (for printing or a launch file)."""
    return {
        'ROS_DOMAIN_ID': str(validate_domain_id(domain_id)),
        'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
        # Fast DDS 2.x (Jazzy) reads the first name, 3.x the second.
        'FASTRTPS_DEFAULT_PROFILES_FILE': str(config_path(PROFILE_FILE)),
        'FASTDDS_DEFAULT_PROFILES_FILE': str(config_path(PROFILE_FILE)),
        **_PROCESS_VARIABLES,
    }


#: Variables that change how far discovery reaches; both environments set their own.
_DISCOVERY_VARIABLES = ('ROS_STATIC_PEERS', 'ROS_DISCOVERY_SERVER', 'ROS_LOCALHOST_ONLY',
                        'ROS_SUPER_CLIENT', 'FASTDDS_BUILTIN_TRANSPORTS',
                        'FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')


def _without_discovery_variables(base):
    env = dict(os.environ if base is None else base)
    for name in _DISCOVERY_VARIABLES:
        env.pop(name, None)
    return env


def ros_environment(domain_id: int, base: dict = None) -> dict:
    """``base`` (default os.environ) plus the loopback ROS variables for ``domain_id``.

    Variables that could widen discovery (static peers, discovery server,
    ROS_LOCALHOST_ONLY from older distributions) are removed.
    """
    env = _without_discovery_variables(base)
    env.update(ros_variables(domain_id))
    return env


def without_shared_memory(env: dict) -> dict:
    """``env`` with the loopback profile minus its shared-memory transport (UDP on
    127.0.0.1 only), for a node started again where one was killed (SIGKILL).

    A killed Fast DDS participant leaves its shared-memory port files behind; a
    participant started on the same port may fail to take it over
    (``RTPS_TRANSPORT_SHM Error ... open_and_lock_file failed``) and then receive
    nothing at all.  Over UDP it cannot.  The rest of the graph keeps shared memory,
    which carries the servo-rate streams at a fraction of UDP's cost.
    """
    path = Path(tempfile.gettempdir()) / f'swingfree_ros_{os.getuid()}_udp_only.xml'
    namespace = 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'
    ElementTree.register_namespace('', namespace)
    tree = ElementTree.parse(config_path(PROFILE_FILE))
    tag = f'{{{namespace}}}'
    shared = set()
    for parent in tree.getroot().iter(f'{tag}transport_descriptors'):
        for descriptor in list(parent):
            if descriptor.findtext(f'{tag}type') == 'SHM':
                shared.add(descriptor.findtext(f'{tag}transport_id'))
                parent.remove(descriptor)
    for parent in tree.getroot().iter(f'{tag}userTransports'):
        for used in list(parent):
            if used.text in shared:
                parent.remove(used)
    written = path.with_name(f'{path.name}.{os.getpid()}')
    tree.write(written, xml_declaration=True, encoding='UTF-8')
    os.replace(written, path)       # whole, whoever else writes it at the same moment
    return {**env, 'FASTRTPS_DEFAULT_PROFILES_FILE': str(path),
            'FASTDDS_DEFAULT_PROFILES_FILE': str(path)}


def lan_variables(domain_id: int) -> dict:
    """The ROS/DDS variables of a rig whose nodes run on several computers of one LAN:
    the same private domain id on each, standard discovery on the subnet (the ROS
    default), Fast DDS with its builtin transports (no loopback profile)."""
    return {
        'ROS_DOMAIN_ID': str(validate_domain_id(domain_id)),
        'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET',
        **_PROCESS_VARIABLES,
    }


def lan_environment(domain_id: int, base: dict = None) -> dict:
    """``base`` (default os.environ) with the LAN variables for ``domain_id`` instead of any
    discovery setting it had (a loopback profile among them)."""
    env = _without_discovery_variables(base)
    env.update(lan_variables(domain_id))
    return env
