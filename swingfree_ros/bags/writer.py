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

"""Crash-safe rosbag2 recording: a bag written as a sequence of short, complete splits.

An MCAP writer keeps the open chunk (up to 1 MiB) in memory and rosbags' sqlite3
writer commits only on close, so a single long-open file loses everything on
SIGKILL.  :class:`SplitWriter` therefore closes the current split after
``split_period`` seconds (wall clock) or ``split_messages`` messages, whichever
comes first: each split becomes a complete storage file (``<bag>_<i>.mcap``) and
``metadata.yaml`` is rewritten atomically to list it.  After a crash at most the
open split (about one period) is missing; ``swingfree bag repair`` recovers the
rest, including whatever complete MCAP chunks the interrupted split holds.

MCAP splits are written by :class:`swingfree_ros.bags.mcap_storage.McapSplitWriter`
(CRCs of every chunk, of the data section and of the summary); sqlite3 splits by
rosbags' writer (SQLite stores no checksums).  The split being written lives in its own
directory ``<bag>/<bag>_<i>/``; on close its file moves up beside the others.
"""
import time
from pathlib import Path

from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer, \
    WriterError

from swingfree_ros.bags.common import BagError, FileInfo, FileListing, TopicSpec, \
    check_storage, jazzy_typestore, make_qos, metadata_text, write_metadata
from swingfree_ros.bags.formats import DEFAULT_SPLIT_MESSAGES, DEFAULT_SPLIT_PERIOD, SUFFIXES
from swingfree_ros.bags.mcap_storage import McapSplitWriter


class SplitWriter:
    """Write a rosbag2 recording in splits; use as a context manager or call close().

    Unlike rosbags' ``Writer`` an exception inside the ``with`` block does not
    discard the bag: what was written is kept (the point of a recorder).
    """

    def __init__(self, path, storage='mcap', compression='none',
                 split_period=DEFAULT_SPLIT_PERIOD, split_messages=DEFAULT_SPLIT_MESSAGES,
                 custom_data=None, clock=time.monotonic):
        self.path = Path(path)
        self.storage = storage
        self.compression = compression
        self._mode = check_storage(storage, compression)
        if not 0.01 <= float(split_period) <= 3600.0:
            raise BagError(f'split_period must be in [0.01, 3600] s, got {split_period}')
        if not 1 <= int(split_messages) <= 10_000_000:
            raise BagError(f'split_messages must be in [1, 1e7], got {split_messages}')
        if self.path.exists():
            raise BagError(f'{self.path} exists already; a recording never overwrites')
        self.split_period = float(split_period)
        self.split_messages = int(split_messages)
        self.custom_data = dict(custom_data or {})
        self._clock = clock
        self.topics = {}
        self.files = []
        self.written = {}
        self._writer = None
        self._connections = {}
        self._split = None
        self._opened_at = 0.0
        self._listing = FileListing()   # each closed split's metadata lines, made once
        self.path.mkdir(parents=True)
        self._write_metadata()

    def add_topic(self, name, msgtype, qos=None, msgdef=None, digest=None):
        """Register a topic (idempotent); the type must be a Jazzy type or come with msgdef."""
        if name in self.topics:
            if self.topics[name].msgtype != msgtype:
                raise BagError(f'topic {name} already recorded as {self.topics[name].msgtype}, '
                               f'not {msgtype}')
            return
        if msgdef is None and msgtype not in jazzy_typestore().fielddefs:
            raise BagError(f'unknown message type {msgtype!r} for topic {name} '
                           '(not a ROS 2 Jazzy type and no definition given)')
        spec = TopicSpec(name, msgtype, list(qos) if qos else [make_qos()], msgdef, digest)
        if spec.digest is None and msgdef is None:
            spec.digest = jazzy_typestore().hash_rihs01(msgtype)
        self.topics[name] = spec
        self.written[name] = 0
        if self._writer is not None:
            self._add_connection(spec)

    def write(self, topic, timestamp_ns, data):
        """Append one serialized (CDR) message; rotates the split when it is due."""
        if topic not in self.topics:
            raise BagError(f'topic {topic} was not added to the recording')
        if self._writer is None:
            self._open_split()
        self._writer.write(self._connections[topic], int(timestamp_ns), data)
        self.written[topic] += 1
        split = self._split
        split.counts[topic] = split.counts.get(topic, 0) + 1
        split.start_ns = min(split.start_ns, int(timestamp_ns))
        split.end_ns = max(split.end_ns, int(timestamp_ns))
        if split.message_count >= self.split_messages:
            self._close_split()
        else:
            self.rotate_if_due()

    def rotate_if_due(self):
        """Close the open split if it is older than split_period (call from a timer too)."""
        if self._writer is not None and self._clock() - self._opened_at >= self.split_period:
            self._close_split()

    def close(self):
        """Close the open split and write the final metadata."""
        self._close_split()
        self._write_metadata()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def _open_split(self):
        index = len(self.files)
        name = f'{self.path.name}_{index}'
        split_dir = self.path / name
        if self.storage == 'mcap':
            split_dir.mkdir()
            self._writer = McapSplitWriter(split_dir / f'{name}.mcap', self.compression)
        else:  # rosbags' writer makes the directory
            self._writer = _Sqlite3Split(split_dir, self._mode)
        self._connections = {}
        self._split = FileInfo(name + SUFFIXES[self.storage], 2**63 - 1, 0)
        self._opened_at = self._clock()
        for spec in self.topics.values():
            self._add_connection(spec)

    def _add_connection(self, spec):
        self._connections[spec.name] = self._writer.add_topic(spec)

    def _close_split(self):
        if self._writer is None:
            return
        writer, self._writer = self._writer, None
        topics = list(self.topics.values())
        writer.close([('rosbag2', {'serialized_metadata': metadata_text(
            self.storage, self.compression, topics, [self._split], self.custom_data)})])
        split_dir = writer.path.parent
        writer.path.replace(self.path / self._split.name)
        split_dir.rmdir()
        self.files.append(self._split)
        self._split = None
        self._write_metadata()

    def _write_metadata(self):
        write_metadata(self.path, self.storage, self.compression, list(self.topics.values()),
                       self.files, self.custom_data, self._listing)


class _Sqlite3Split:
    """One db3 split through rosbags' writer, with the interface of McapSplitWriter."""

    def __init__(self, split_dir, mode):
        self._writer = Writer(split_dir, version=9, storage_plugin=StoragePlugin.SQLITE3)
        if mode != CompressionMode.NONE:
            self._writer.set_compression(mode, CompressionFormat.ZSTD)
        self._writer.open()
        self.path = split_dir / f'{split_dir.name}.db3'

    def add_topic(self, spec):
        kwargs = {'offered_qos_profiles': spec.qos}
        if spec.msgdef is None:
            kwargs['typestore'] = jazzy_typestore()
        else:
            kwargs.update(msgdef=spec.msgdef, rihs01=spec.digest)
        try:
            return self._writer.add_connection(spec.name, spec.msgtype, **kwargs)
        except WriterError as error:
            raise BagError(f'cannot record {spec.name}: {error}') from None

    def write(self, connection, timestamp_ns, data):
        self._writer.write(connection, timestamp_ns, data)

    def close(self, _metadata):
        """Commit; the split's own metadata.yaml is dropped (the bag has one)."""
        self._writer.close()
        (self.path.parent / 'metadata.yaml').unlink()
