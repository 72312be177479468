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

"""Where a process's CPU time goes: Linux perf samples split by library and by thread.

A CPU percentage says how much a node costs, not what the cost is made of: its own
Python code, the ROS client libraries, the DDS middleware, the C runtime or the kernel
(system calls, wake-ups, scheduling).  ``perf record`` samples each process on the
software CPU clock (about 1 kHz, no call graphs: cheap beside a servo loop; one event
per thread that exists when it attaches, which here means every thread of a node that
has started) while a benchmark phase runs; ``perf report`` then gives the share of the
samples per shared object and per thread, and :data:`GROUPS` sorts the objects into
those layers.
"""
import os
import shutil
import signal
import subprocess
from dataclasses import dataclass, field

SAMPLE_HZ = 997        # not a multiple of the servo rates, so the samples do not alias
#: (layer, substrings of the shared objects that belong to it), first match wins: the
#: layers below the interpreter first, since every extension module's name holds 'cpython'
GROUPS = (
    ('rclpy bindings', ('_rclpy',)),
    ('ROS client libraries', ('librcl', 'librcutils', 'librmw', 'rosidl', 'libtracetools',
                              'librcpputils', 'libyaml')),
    ('Fast DDS', ('libfastrtps', 'libfastcdr', 'libfastdds', 'libfoonathan')),
    ('NumPy and SciPy', ('numpy', 'scipy', 'openblas', '_multiarray', '_umath')),
    ('C and C++ runtime', ('libc.so', 'libc-', 'libstdc++', 'libm.so', 'ld-linux',
                           'libpthread', 'libgcc')),
    ('kernel', ('[kernel', '[vdso]', '[unknown]')),
    ('Python interpreter', ('python', 'libpython')),
)
OTHER = 'other'
REPORT_TIMEOUT_S = 120.0


class ProfileError(RuntimeError):
    """perf is missing or failed."""


@dataclass
class Profile:
    """One process's samples: shares (0..1) of its CPU time by layer and by thread."""
    samples: int
    layers: dict = field(default_factory=dict)
    threads: dict = field(default_factory=dict)


def layer_of(shared_object: str) -> str:
    """The layer of :data:`GROUPS` a shared object belongs to (``other`` if none)."""
    for layer, markers in GROUPS:
        if any(marker in shared_object for marker in markers):
            return layer
    return OTHER


def parse_report(text: str) -> tuple:
    """``perf report --stdio -n`` lines (``  12.34%  1234  key``) -> ({key: share}, samples)."""
    shares, samples = {}, 0
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith('#'):
            continue
        percent, _, rest = line.partition('%')
        count, _, key = rest.strip().partition(' ')
        try:
            value, count = float(percent) / 100.0, int(count)
        except ValueError:
            continue
        key = key.strip()
        shares[key] = shares.get(key, 0.0) + value
        samples += count
    return shares, samples


class Sampler:
    """``perf record`` attached to some processes until :meth:`stop`.

    ``pids``: {name: pid}; the recordings go to ``directory/perf_<name>.data``.
    """

    def __init__(self, pids: dict, directory: str):
        self.perf = shutil.which('perf')
        if self.perf is None:
            raise ProfileError('profiling needs Linux perf on the PATH (Debian: linux-perf)')
        self.directory = directory
        self._recorders = {}
        for name, pid in pids.items():
            path = os.path.join(directory, f'perf_{name}.data')
            self._recorders[name] = (path, subprocess.Popen(
                [self.perf, 'record', '-q', '-e', 'cpu-clock', '-F', str(SAMPLE_HZ),
                 '--per-thread', '-p', str(pid), '-o', path],
                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True))

    def stop(self) -> dict:
        """Stop every recorder and read its profile: {name: Profile}."""
        for _, recorder in self._recorders.values():
            if recorder.poll() is None:
                recorder.send_signal(signal.SIGINT)
        profiles = {}
        for name, (path, recorder) in self._recorders.items():
            try:
                _, errors = recorder.communicate(timeout=REPORT_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                recorder.kill()
                recorder.communicate()
                raise ProfileError(f'perf record for {name} did not stop') from None
            if not os.path.exists(path):
                raise ProfileError(f'perf record for {name} wrote nothing: {errors.strip()}')
            profiles[name] = self._read(path)
        return profiles

    def _read(self, path) -> Profile:
        by = {}
        for key in ('dso', 'comm'):
            done = subprocess.run(
                [self.perf, 'report', '-i', path, '--stdio', '--no-children', '-n',
                 '--sort', key], capture_output=True, text=True, timeout=REPORT_TIMEOUT_S)
            if done.returncode != 0:
                raise ProfileError(f'perf report {path}: {done.stderr.strip()}')
            by[key] = done.stdout
        layers = {}
        objects, samples = parse_report(by['dso'])
        for shared_object, share in objects.items():
            layer = layer_of(shared_object)
            layers[layer] = layers.get(layer, 0.0) + share
        return Profile(samples=samples, layers=layers, threads=parse_report(by['comm'])[0])
