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

"""The names and defaults a recording is configured with, without the bag libraries.

The recorder node's parameter table lists these choices, and a node that only declares
parameters must not need rosbags, mcap or a compressor to start; the bag code checks and
uses the same names.
"""

#: storage plugin -> the suffix of its split files.
SUFFIXES = {'mcap': '.mcap', 'sqlite3': '.db3'}
STORAGES = tuple(SUFFIXES)
COMPRESSIONS = ('none', 'zstd')
#: a split closes after this long (s) or this many messages, whichever comes first.
DEFAULT_SPLIT_PERIOD = 1.0
DEFAULT_SPLIT_MESSAGES = 20000
