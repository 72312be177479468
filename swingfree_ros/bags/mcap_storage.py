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

"""MCAP files of a rosbag2 bag, written and read with the ``mcap`` library.

:class:`McapSplitWriter` writes one storage file in the rosbag2 layout (profile
``ros2``, one ``ros2msg``/``ros2idl`` schema per type, a ``cdr`` channel per topic with
the ``offered_qos_profiles`` and ``topic_type_hash`` metadata of rosbag2 Jazzy, and a
``rosbag2`` metadata record) and stores a CRC-32 of every chunk's records, of the data
section and of the summary: the checks mcap readers (``validate_crcs``) and
``mcap doctor`` make.  rosbags' own MCAP writer stores zeros there (no check).

:func:`scan_mcap` walks a file record by record with ``mcap.stream_reader``, checks each
chunk on its own (CRC, decompression, record framing) and then the data-section and
summary CRCs, and stops at the first record that is cut off or cannot be framed.  The
integrity check of the bag readers (for a file the quick check of
:mod:`swingfree_ros.bags.mcap_index` does not pass) and the salvage of ``swingfree bag
repair`` both rest on it; :func:`copy_scan` writes the intact chunks a scan found into a
new file, reading them again one at a time, so neither holds more than a chunk.
"""
import struct
import zlib
from dataclasses import dataclass, field
from itertools import chain
from pathlib import Path

from mcap.exceptions import InvalidMagic, McapError
from mcap.records import Channel, Chunk, DataEnd, Footer, Header, Message, Metadata, Schema
from mcap.data_stream import ReadDataStream
from mcap.stream_reader import CRCValidationError, StreamReader, breakup_chunk, \
    get_chunk_data_stream
from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, Writer
from zstandard import ZstdError

from swingfree_ros.bags.common import jazzy_typestore, qos_text
from swingfree_ros.bags.mcap_index import FOOTER_CRC_OFFSET

LIBRARY = f'swingfree_ros; {LIBRARY_IDENTIFIER}'
COMPRESSION_TYPES = {'none': CompressionType.NONE, '': CompressionType.NONE,
                     'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4}
CHUNK_BYTES = 1 << 20            # records per chunk before it is compressed and written
MAX_CHUNK_BYTES = 1 << 30        # a larger uncompressed size is a damaged chunk header
_IDL_PREFIX = '=' * 80 + '\nIDL: '
# What damaged chunk bytes raise while being decompressed or split into records.
_CHUNK_DAMAGE = (McapError, ZstdError, RuntimeError, ValueError, OverflowError, struct.error,
                 EOFError)


def topic_schema(spec):
    """(schema encoding, definition text, RIHS01 hash) of a TopicSpec."""
    text, digest = spec.msgdef, spec.digest
    if text is None:
        text, _ = jazzy_typestore().generate_msgdef(spec.msgtype, ros_version=2)
        digest = digest or jazzy_typestore().hash_rihs01(spec.msgtype)
    return ('ros2idl' if text.startswith(_IDL_PREFIX) else 'ros2msg'), text, digest or ''


class McapSplitWriter:
    """One MCAP file of a rosbag2 bag with chunk, data-section and summary CRCs.

    ``crcs=False`` writes zeros instead (repair uses it for data that never carried a
    check, so that copying cannot make unchecked bytes look verified).
    """

    def __init__(self, path, compression='none', crcs=True):
        self.path = Path(path)
        if compression not in COMPRESSION_TYPES:
            raise ValueError(f'MCAP chunk compression must be one of '
                             f'{sorted(COMPRESSION_TYPES)}, got {compression!r}')
        self._file = self.path.open('xb')
        self._writer = Writer(self._file, chunk_size=CHUNK_BYTES,
                              compression=COMPRESSION_TYPES[compression],
                              enable_crcs=crcs, enable_data_crcs=crcs)
        self._writer.start(profile='ros2', library=LIBRARY)
        self._schemas = {}

    def add_schema(self, name, encoding, data):
        """Register a schema once per (name, encoding, text); returns its id."""
        key = (name, encoding, bytes(data))
        if key not in self._schemas:
            self._schemas[key] = self._writer.register_schema(name, encoding, key[2])
        return self._schemas[key]

    def add_channel(self, topic, schema_id, metadata):
        """Register a ``cdr`` channel; returns its id."""
        return self._writer.register_channel(topic, 'cdr', schema_id, dict(metadata))

    def add_topic(self, spec):
        """Register a TopicSpec with rosbag2's channel metadata; returns the channel id."""
        encoding, text, digest = topic_schema(spec)
        schema_id = self.add_schema(spec.msgtype, encoding, text.encode())
        return self.add_channel(spec.name, schema_id, {
            'offered_qos_profiles': qos_text(spec.qos), 'topic_type_hash': digest})

    def write(self, channel_id, log_time, data, publish_time=None, sequence=0):
        """Append one message record (publish time = log time unless given)."""
        self._writer.add_message(channel_id, log_time, bytes(data),
                                 log_time if publish_time is None else publish_time, sequence)

    def end_chunk(self):
        """Close the open chunk now (a copy keeps the chunk boundaries of its source)."""
        self._writer.flush()

    def close(self, metadata=()):
        """Write the last chunk, the metadata records (name, {key: value}) and the summary."""
        self._writer.flush()
        for name, values in metadata:
            self._writer.add_metadata(name, dict(values))
        self._writer.finish()
        self._file.close()

    def abort(self):
        """Close the file as it is (no summary)."""
        self._file.close()


@dataclass
class ChunkScan:
    """One chunk record of a scanned file and whether it is intact."""

    index: int          # 1-based position among the file's chunks
    offset: int         # byte offset of the chunk record
    length: int         # bytes of the record
    crc: int            # stored CRC-32 of the uncompressed records (0: none)
    compression: str
    error: str = None   # why the chunk is not intact
    message_count: int = 0    # counted when the chunk was split (scan_mcap(split=True))

    @property
    def label(self):
        return f'chunk {self.index} at byte {self.offset}'


@dataclass
class McapScan:
    """What :func:`scan_mcap` found in one file."""

    path: Path
    size: int
    profile: str = ''
    library: str = ''
    schemas: dict = field(default_factory=dict)     # from the data section and chunks
    channels: dict = field(default_factory=dict)
    summary_definitions: list = field(default_factory=list)  # schemas and channels repeated
    chunks: list = field(default_factory=list)
    loose_messages: int = 0       # message records outside chunks (no CRC covers them)
    loose_records: list = field(default_factory=list)
    metadata: list = field(default_factory=list)
    data_crc: str = 'absent'      # ok | none | mismatch | absent (no data end record)
    summary_crc: str = 'absent'   # ok | none | mismatch | absent (no footer)
    stop: str = None              # why the scan ended before the footer
    intact_end: int = 0           # where the last intact record of the scan ends

    @property
    def bad_chunks(self):
        return [c for c in self.chunks if c.error]

    def messages(self):
        """The message records of the intact chunks and those outside chunks, in file
        order, each chunk read again from the file when its turn comes."""
        yield from (r for r in self.loose_records if isinstance(r, Message))
        with self.path.open('rb') as handle:
            for chunk in self.chunks:
                if not chunk.error:
                    yield from (r for r in _chunk_records(handle, chunk)
                                if isinstance(r, Message))


def _chunk_records(handle, chunk):
    """The records of an intact chunk of a scanned file, read again from its offset."""
    handle.seek(chunk.offset + 1 + 8)
    return breakup_chunk(Chunk.read(ReadDataStream(handle)), validate_crc=True)


class _Cut(Exception):
    """The file ends inside a record."""


class _Source:
    """The file as the stream reader sees it: counts bytes, refuses reads past the end."""

    def __init__(self, handle, size):
        self._handle = handle
        self.size = size
        self.position = 0

    def read(self, count):
        if count < 0:
            raise ValueError(f'negative record length at byte {self.position}')
        if self.position + count > self.size:
            raise _Cut()
        data = self._handle.read(count)
        self.position += len(data)
        return data

    def crc(self, start, stop):
        """CRC-32 of bytes [start, stop) without moving the stream position."""
        here = self._handle.tell()
        self._handle.seek(start)
        value = zlib.crc32(self._handle.read(stop - start))
        self._handle.seek(here)
        return value


def scan_mcap(path, split=False):
    """Walk an MCAP file and check every chunk; never raises for damaged content.

    With ``split`` every intact chunk is also split into records, for the definitions
    it holds and its message count (a copy needs both); the records themselves are not
    kept.  A chunk with a CRC is intact when its CRC matches; one without a CRC when it
    decompresses and splits into records (no better check exists for it).
    """
    path = Path(path)
    scan = McapScan(path, path.stat().st_size)
    with path.open('rb') as handle:
        source = _Source(handle, scan.size)
        start = 8
        reader = StreamReader(source, emit_chunks=True, validate_crcs=True,
                              record_size_limit=scan.size)
        while True:
            try:
                for record in reader.records:
                    _take(scan, record, start, source, split)
                    start = scan.intact_end = source.position
                return scan
            except CRCValidationError:  # the data end record's CRC
                scan.data_crc = 'mismatch'
                start = scan.intact_end = source.position
                reader = StreamReader(source, skip_magic=True, emit_chunks=True,
                                      record_size_limit=scan.size)
                continue
            except InvalidMagic:
                scan.stop = ('not an MCAP file (no MCAP magic at its start)' if not scan.profile
                             else 'the MCAP magic at the end of the file is damaged')
            except _Cut:
                scan.stop = (f'the file is cut off at byte {scan.size} inside a record that '
                             f'starts at byte {start}' if scan.size >= 8 else
                             f'not an MCAP file ({scan.size} bytes, shorter than the magic)')
            except (McapError, ValueError, OverflowError, struct.error) as error:
                where = 'the summary' if scan.data_crc != 'absent' else 'the data section'
                scan.stop = f'{where} is damaged: no valid record at byte {start} ({error})'
            return scan


def _take(scan, record, start, source, split):
    in_data = scan.data_crc == 'absent'  # before the data end record: not the summary
    if isinstance(record, Chunk):
        chunk, records = _check_chunk(record, len(scan.chunks) + 1, start,
                                      source.position - start, split)
        scan.chunks.append(chunk)
        for inner in records:
            _take_definition(scan, inner)
    elif isinstance(record, Header):
        scan.profile, scan.library = record.profile, record.library
    elif isinstance(record, (Schema, Channel)):
        if in_data:
            _take_definition(scan, record)
        else:
            scan.summary_definitions.append(record)
    elif isinstance(record, Message):
        scan.loose_messages += 1
        scan.loose_records.append(record)
    elif isinstance(record, Metadata) and in_data:
        scan.metadata.append(record)
    elif isinstance(record, DataEnd) and in_data:
        scan.data_crc = 'ok' if record.data_section_crc else 'none'
    elif isinstance(record, Footer):
        scan.summary_crc = _summary_crc(record, start, source)


def _take_definition(scan, record):
    if isinstance(record, Schema):
        scan.schemas.setdefault(record.id, record)
    elif isinstance(record, Channel):
        scan.channels.setdefault(record.id, record)


def _check_chunk(chunk, index, offset, length, split):
    """(ChunkScan, the chunk's records when it was split, else [])."""
    result = ChunkScan(index, offset, length, chunk.uncompressed_crc, chunk.compression)
    if chunk.uncompressed_size > MAX_CHUNK_BYTES:
        result.error = f'implausible uncompressed size {chunk.uncompressed_size} bytes'
        return result, []
    try:
        if split or not chunk.uncompressed_crc:
            records = breakup_chunk(chunk, validate_crc=True)
        else:  # the CRC proves the records are the ones written
            get_chunk_data_stream(chunk, validate_crc=True)
            return result, []
    except CRCValidationError as error:
        result.error = (f'CRC mismatch (stored {error.expected:08x}, '
                        f'computed {error.actual:08x})')
        return result, []
    except _CHUNK_DAMAGE as error:
        result.error = f'does not decompress or split into records ({error})'
        return result, []
    result.message_count = sum(isinstance(r, Message) for r in records)
    return result, records


def _summary_crc(footer, footer_offset, source):
    if not footer.summary_crc:
        return 'none'
    start = footer.summary_start or footer_offset
    if not 0 < start <= footer_offset:
        return 'mismatch'
    actual = source.crc(start, footer_offset + FOOTER_CRC_OFFSET)
    return 'ok' if actual == footer.summary_crc else 'mismatch'


def copy_scan(scan, target, metadata, crcs):
    """Write the intact chunks of a ``scan_mcap(split=True)`` into a new file ``target``,
    reading them again from the scanned file one at a time.

    Every message record is copied byte for byte (channel, sequence, log and publish
    time, data) and each source chunk becomes one chunk; schemas and channels keep
    their names, encodings and metadata (ids are renumbered from 1 in source order).
    """
    compression = next((c.compression for c in scan.chunks if not c.error), '')
    known_schemas, known_channels = definitions(scan)
    writer = McapSplitWriter(target, compression, crcs=crcs)
    try:
        schemas = {sid: writer.add_schema(s.name, s.encoding, s.data)
                   for sid, s in sorted(known_schemas.items())}
        channels = {cid: writer.add_channel(c.topic, schemas.get(c.schema_id, 0), c.metadata)
                    for cid, c in sorted(known_channels.items())}
        with scan.path.open('rb') as handle:
            groups = chain([scan.loose_records], (_chunk_records(handle, c)
                                                  for c in scan.chunks if not c.error))
            for records in groups:
                for message in records:
                    if isinstance(message, Message) and message.channel_id in channels:
                        writer.write(channels[message.channel_id], message.log_time,
                                     message.data, message.publish_time, message.sequence)
                writer.end_chunk()
        writer.close(metadata)
    except BaseException:
        writer.abort()
        Path(target).unlink(missing_ok=True)
        raise


def definitions(scan):
    """({id: Schema}, {id: Channel}) of a scan: those of the data section and the intact
    chunks, completed from the summary unless its CRC fails (a dropped first chunk takes
    the definitions with it)."""
    schemas, channels = dict(scan.schemas), dict(scan.channels)
    if scan.summary_crc != 'mismatch':
        for record in scan.summary_definitions:
            (schemas if isinstance(record, Schema) else channels).setdefault(record.id, record)
    return schemas, channels
