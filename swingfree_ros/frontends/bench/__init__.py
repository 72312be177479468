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

"""Benchmarks behind `swingfree bench`: one module per area, each with ``run(args)``.

A module may also define ``add_arguments(parser)`` for its own options and
``DESCRIPTION`` (one line).  Benchmarks print figures; they assert nothing.  Their
options are checked by argparse before any benchmark runs (the kinds below, as argparse
``type=KIND.argument``).
"""
from swingfree_ros.foundation.params import Float, Int

RATE = Float('rate', 500.0, 'Hz', 'A servo rate to measure (that of the nodes).', low=10.0,
             high=2000.0)
SECONDS = Float('seconds', 30.0, 's', 'Measurement time per rate.', low=0.0, low_open=True,
                high=3600.0)
RT_PRIORITY = Int('rt_priority', 0, '', 'SCHED_FIFO priority of the nodes (0: normal).',
                  low=0, high=99)
REPEATS = Int('repeats', 5, '', 'Repeats of a timed figure.', low=1, high=1000)
