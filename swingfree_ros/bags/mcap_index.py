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

"""One MCAP file read through its summary: what it holds, whether it is intact, and its
chunks one at a time.

The summary at the end of a file the ``mcap`` library wrote (the recorder's writer and
rosbags' alike) lists every schema and channel, the message count of each channel and a
chunk index: where each chunk lies, the time range of its messages and where the message
index of each of its channels is.  :func:`read_index` reads that and nothing else, so what
a file holds is known without reading a message.

:func:`quick_verdict` decides from the stored CRCs, at the speed of zlib, that a file is
intact: the data-section CRC covers every byte up to the summary (the compressed chunks as
they lie on disk, their message indexes, the metadata) and the summary CRC the summary.  A
file with both, whose every chunk carries its own CRC and whose layout the chunk index
accounts for, is verified without decompressing anything.  Anything else (a CRC missing or
not matching, a record the index does not list) is left to the record-by-record scan of
:mod:`swingfree_ros.bags.mcap_storage`, which names the damaged chunk.

:func:`read_chunk` decompresses one chunk, checks its CRC and finds the messages of the
wanted channels through the chunk's message indexes, as arrays of offsets and log times
that are checked against the records they point at; a chunk whose indexes are missing or
disagree with its records is walked record by record instead.
"""
import io
import struct
import zlib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import lz4.frame
import numpy as np
import zstandard
from mcap.records import Channel, Schema
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import Stores, TypesysError, get_types_from_msg, get_typestore

from swingfree_ros.bags.common import BagError, BagIntegrityError, TopicSpec

MAGIC = b'\x89MCAP0\r\n'
OP_MESSAGE, OP_CHUNK, OP_MESSAGE_INDEX, OP_DATA_END = 0x05, 0x06, 0x07, 0x0F
_RECORD = struct.Struct('<BQ')                  # opcode, content length
_FOOTER = struct.Struct('<BQQQI')               # + summary start, summary offsets, CRC
_DATA_END = struct.Struct('<BQI')               # + data-section CRC
_CHUNK_HEAD = struct.Struct('<QQQII')           # times, uncompressed size, CRC, name length
#: a message record: opcode, length, channel, sequence, log time, publish time, then data.
MESSAGE_HEAD = 1 + 8 + 2 + 4 + 8 + 8
#: the summary CRC covers the footer up to its own field.
FOOTER_CRC_OFFSET = 1 + 8 + 8 + 8
BLOCK_BYTES = 8 << 20            # read size of the CRC pass of a large file
WHOLE_FILE_BYTES = 16 << 20      # a file up to this size is read at once (one system call)
_INDEX_ENTRY = np.dtype([('log_time', '<u8'), ('offset', '<u8')])


@dataclass(frozen=True)
class ChunkRef:
    """One chunk as the chunk index lists it."""

    number: int          # 1-based in file order
    offset: int          # byte offset of the chunk record
    length: int          # bytes of the chunk record
    index_length: int    # bytes of the message index records after it
    index_offsets: dict  # channel id -> file offset of that channel's message index
    start_ns: int
    end_ns: int
    compression: str
    uncompressed_size: int

    @property
    def label(self):
        return f'chunk {self.number} at byte {self.offset}'


@dataclass
class McapIndex:
    """What the summary of one MCAP file says it holds."""

    path: Path
    size: int
    schemas: dict         # id -> mcap Schema
    channels: dict        # id -> mcap Channel
    counts: dict          # channel id -> message count
    start_ns: int
    end_ns: int
    chunks: list          # ChunkRef in file order
    footer_offset: int
    summary_start: int
    summary_crc: int      # stored (0: none)
    data_end: int         # offset of the data end record (0: none found)
    data_crc: int         # stored data-section CRC (0: none)
    verified: bool = None  # the quick verdict, when asked for (read_index(verify=True))

    @property
    def message_count(self):
        return sum(self.counts.values())

    def msgtype(self, channel_id):
        """The ROS type of a channel (its schema's name; '' without a schema)."""
        schema = self.schemas.get(self.channels[channel_id].schema_id)
        return schema.name if schema else ''

    def topic_spec(self, channel_id):
        """The channel as a TopicSpec: QoS and type hash from rosbag2's channel metadata."""
        return topic_spec(self.channels[channel_id],
                          self.schemas.get(self.channels[channel_id].schema_id))


def topic_spec(channel, schema):
    """The TopicSpec of an MCAP channel and its schema (rosbag2's channel metadata)."""
    name = schema.name if schema else ''
    text = schema.data.decode() if schema and schema.encoding == 'ros2msg' else None
    digest = channel.metadata.get('topic_type_hash') or (
        _digest(name, text) if text else None)
    return TopicSpec(channel.topic, name,
                     parse_qos(channel.metadata.get('offered_qos_profiles', '')), text, digest)


def _digest(msgtype, msgdef):
    store = get_typestore(Stores.EMPTY)
    try:
        store.register(get_types_from_msg(msgdef, msgtype))
        return store.hash_rihs01(msgtype)
    except (TypesysError, ValueError, KeyError):
        return None


class _Bytes:
    """The bytes of one file: held whole when it is small (one read), else read in place."""

    def __init__(self, handle):
        self.handle = handle
        self.size = handle.seek(0, io.SEEK_END)
        handle.seek(0)
        self.whole = handle.read() if self.size <= WHOLE_FILE_BYTES else None

    def read(self, offset, count):
        if self.whole is not None:
            return self.whole[offset:offset + count]
        self.handle.seek(offset)
        return self.handle.read(count)

    def crc(self, start, stop):
        """CRC-32 of bytes [start, stop), in blocks when the file is not held whole."""
        if self.whole is not None:
            return zlib.crc32(memoryview(self.whole)[start:stop])
        self.handle.seek(start)
        block = bytearray(min(BLOCK_BYTES, max(0, stop - start)))
        view = memoryview(block)
        crc, left = 0, stop - start
        while left > 0:
            got = self.handle.readinto(view[:min(left, len(block))])
            if not got:
                break
            crc = zlib.crc32(view[:got], crc)
            left -= got
        return crc


def read_index(path, verify=False):
    """The summary of MCAP file ``path``; None when it has no usable one (no footer, no
    summary, no statistics or chunk index: then it is read record by record).  With
    ``verify``, ``index.verified`` is the quick verdict (:func:`quick_verdict`)."""
    with open(path, 'rb') as handle:
        data = _Bytes(handle)
        index = _index(Path(path), data)
        if index is not None and verify:
            index.verified = quick_verdict(index, data)
    return index


def _index(path, data):
    footer_offset = data.size - len(MAGIC) - _FOOTER.size
    if footer_offset < len(MAGIC):
        return None
    tail = data.read(footer_offset, _FOOTER.size + len(MAGIC))
    if tail[-len(MAGIC):] != MAGIC:
        return None
    opcode, length, summary_start, _, summary_crc = _FOOTER.unpack_from(tail)
    if opcode != 0x02 or length != 20 or not len(MAGIC) < summary_start <= footer_offset:
        return None
    try:
        records = _summary_records(data.read(summary_start, footer_offset - summary_start))
    except (struct.error, UnicodeDecodeError, IndexError, ValueError):
        return None
    statistics = records['statistics']
    indexes = sorted(records['chunks'], key=lambda c: c[2])
    if statistics is None or (statistics[0] and not indexes):
        return None
    data_end, data_crc = _data_end(data, summary_start)
    return McapIndex(
        path, data.size, records['schemas'], records['channels'], statistics[3],
        statistics[1], statistics[2],
        [ChunkRef(i + 1, offset, length, index_length, offsets, start, end, compression,
                  size)
         for i, (start, end, offset, length, offsets, index_length, compression, size)
         in enumerate(indexes)],
        footer_offset, summary_start, summary_crc, data_end, data_crc)


def _summary_records(summary):
    """The schemas, channels, statistics and chunk indexes of a summary section, parsed
    with struct (the mcap library's record objects cost a millisecond per file, and an
    hour of one-second splits has 3600 files)."""
    found = {'schemas': {}, 'channels': {}, 'statistics': None, 'chunks': []}
    position = 0
    while position < len(summary):
        opcode, length = _RECORD.unpack_from(summary, position)
        record = summary[position:position + _RECORD.size + length]
        body = _Fields(summary, position + _RECORD.size)
        position += _RECORD.size + length
        if position > len(summary):
            raise ValueError('a summary record runs past the footer')
        if opcode == 0x03:
            schema = _definition(bytes(record))
            found['schemas'][schema.id] = schema
        elif opcode == 0x04:
            channel = _definition(bytes(record))
            found['channels'][channel.id] = channel
        elif opcode == 0x0B:
            count = body.u64()
            body.skip(2 + 4 * 4)        # schema, channel, attachment, metadata, chunk counts
            start, end = body.u64(), body.u64()
            found['statistics'] = (count, start, end, body.u16_u64_map())
        elif opcode == 0x08:
            start, end, offset, chunk_length = body.u64(), body.u64(), body.u64(), body.u64()
            offsets = body.u16_u64_map()
            index_length, compression = body.u64(), body.text()
            body.skip(8)
            found['chunks'].append((start, end, offset, chunk_length, offsets, index_length,
                                    compression, body.u64()))
    return found


@lru_cache(maxsize=1024)
def _definition(record):
    """The Schema or Channel of a summary record: the same in every split of a bag, so
    each is parsed once."""
    body = _Fields(record, _RECORD.size)
    if record[0] == 0x03:
        schema_id, name, encoding = body.u16(), body.text(), body.text()
        return Schema(id=schema_id, name=name, encoding=encoding, data=body.blob())
    channel_id, schema_id = body.u16(), body.u16()
    topic, encoding = body.text(), body.text()
    return Channel(id=channel_id, topic=topic, message_encoding=encoding,
                   metadata=body.text_map(), schema_id=schema_id)


_U16, _U32, _U64 = struct.Struct('<H'), struct.Struct('<I'), struct.Struct('<Q')
_ID_VALUE = np.dtype([('id', '<u2'), ('value', '<u8')])


class _Fields:
    """Little-endian MCAP fields read one after the other from ``data`` at ``at``."""

    def __init__(self, data, at):
        self.data, self.at = data, at

    def _take(self, form):
        (value,) = form.unpack_from(self.data, self.at)
        self.at += form.size
        return value

    def u16(self):
        return self._take(_U16)

    def u64(self):
        return self._take(_U64)

    def skip(self, count):
        self.at += count

    def blob(self):
        length = self._take(_U32)
        value = bytes(self.data[self.at:self.at + length])
        if len(value) != length:
            raise ValueError('a field runs past its record')
        self.at += length
        return value

    def text(self):
        return self.blob().decode()

    def text_map(self):
        end = self.at + 4 + self._take(_U32)
        found = {}
        while self.at < end:
            key = self.text()
            found[key] = self.text()
        return found

    def u16_u64_map(self):
        length = self._take(_U32)
        pairs = np.frombuffer(self.data, dtype=_ID_VALUE, count=length // _ID_VALUE.itemsize,
                              offset=self.at)
        self.at += length
        return dict(zip(pairs['id'].tolist(), pairs['value'].tolist()))


def _data_end(data, summary_start):
    """(offset, stored CRC) of the data end record just before the summary, or (0, 0)."""
    offset = summary_start - _DATA_END.size
    if offset < len(MAGIC):
        return 0, 0
    opcode, length, crc = _DATA_END.unpack(data.read(offset, _DATA_END.size))
    return (offset, crc) if opcode == OP_DATA_END and length == 4 else (0, 0)


def quick_verdict(index, data):
    """True when the stored CRCs show the file intact as written, without decompressing.

    None when that cannot be decided this way: a CRC is missing or does not match, or a
    record lies where the chunk index does not account for it; the record-by-record scan
    then gives the verdict and names the damage.
    """
    if not (index.summary_crc and index.data_crc and index.data_end):
        return None
    summary_crc = data.crc(index.summary_start, index.footer_offset + FOOTER_CRC_OFFSET)
    if summary_crc != index.summary_crc or not _chunks_carry_crcs(index, data):
        return None
    if not _layout_accounted_for(index, data):
        return None
    if data.crc(0, index.data_end) != index.data_crc:
        return None
    return True


def _chunks_carry_crcs(index, data):
    for chunk in index.chunks:
        head = data.read(chunk.offset, _RECORD.size + _CHUNK_HEAD.size)
        if len(head) < _RECORD.size + _CHUNK_HEAD.size:
            return False
        opcode, length = _RECORD.unpack_from(head)
        crc = _CHUNK_HEAD.unpack_from(head, _RECORD.size)[3]
        if opcode != OP_CHUNK or _RECORD.size + length != chunk.length or not crc:
            return False
    return True


def _layout_accounted_for(index, data):
    """Every record outside the indexed chunks is walked: no message may lie there (the
    reader only looks inside chunks), and every chunk must be one the index lists."""
    position = len(MAGIC)
    for chunk in index.chunks:
        if not _no_loose_records(data, position, chunk.offset):
            return False
        position = chunk.offset + chunk.length
    return _no_loose_records(data, position, index.data_end)


def _no_loose_records(data, start, stop):
    position = start
    while position < stop:
        head = data.read(position, _RECORD.size)
        if len(head) < _RECORD.size:
            return False
        opcode, length = _RECORD.unpack(head)
        if opcode in (OP_MESSAGE, OP_CHUNK):
            return False
        position += _RECORD.size + length
    return position == stop


@dataclass
class ChunkMessages:
    """The messages of some channels in one decompressed chunk."""

    records: np.ndarray   # the chunk's records (uint8)
    channels: dict        # channel id -> (offsets, log times) int64 arrays in record order
    lengths: dict         # channel id -> record lengths (int64)

    def data(self, channel_id):
        """(start, length) arrays of the message payloads (CDR bytes) of a channel."""
        offsets, _ = self.channels[channel_id]
        return offsets + MESSAGE_HEAD, self.lengths[channel_id] - (MESSAGE_HEAD - _RECORD.size)


def rows_at(buffer, starts, width):
    """The ``width`` bytes at each of ``starts`` of ``buffer``, as an (N, width) array:
    one row copied per start (a window view indexed by row, no N × width index)."""
    if buffer.size < width:
        return np.zeros((0, width), dtype=np.uint8)
    windows = np.ndarray((buffer.size - width + 1, width), dtype=np.uint8, buffer=buffer,
                         strides=(1, 1))
    return windows[starts]


def read_chunk(index, handle, chunk, channel_ids, check_crc=True):
    """Decompress ``chunk`` and locate the messages of ``channel_ids`` in it.

    Raises BagIntegrityError when the chunk's CRC does not match (``check_crc``: not
    needed for a file whose data-section CRC was verified, which covers the chunk's stored
    bytes), BagError when the chunk cannot be framed or decompressed.
    """
    handle.seek(chunk.offset)
    raw = handle.read(chunk.length)
    where = f'{index.path}: {chunk.label}'
    if len(raw) != chunk.length:
        raise BagError(f'{where}: the file ends inside the chunk')
    opcode, length = _RECORD.unpack_from(raw)
    if opcode != OP_CHUNK or _RECORD.size + length != chunk.length:
        raise BagError(f'{where}: the chunk index does not match the file')
    _, _, size, crc, name_length = _CHUNK_HEAD.unpack_from(raw, _RECORD.size)
    at = _RECORD.size + _CHUNK_HEAD.size
    compression = bytes(raw[at:at + name_length]).decode(errors='replace')
    at += name_length
    (data_length,) = struct.unpack_from('<Q', raw, at)
    records = _decompress(where, compression, memoryview(raw)[at + 8:at + 8 + data_length],
                          size)
    if check_crc and crc and zlib.crc32(records) != crc:
        raise BagIntegrityError(f'{where} is corrupted: CRC mismatch (stored {crc:08x}, '
                                f'computed {zlib.crc32(records):08x})')
    buffer = np.frombuffer(records, dtype=np.uint8)
    wanted = [c for c in channel_ids if c in chunk.index_offsets]
    located = _from_indexes(handle, chunk, buffer, wanted) if chunk.index_offsets else None
    if located is None:
        located = _walk(buffer, set(channel_ids))
    return ChunkMessages(buffer, {c: found[:2] for c, found in located.items()},
                         {c: found[2] for c, found in located.items()})


def _decompress(where, compression, data, size):
    try:
        if compression == 'zstd':
            out = zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
        elif compression == 'lz4':
            out = lz4.frame.decompress(data)
        elif compression == '':
            out = bytes(data)
        else:
            raise BagError(f'{where}: unknown chunk compression {compression!r}')
    except (zstandard.ZstdError, RuntimeError, ValueError) as error:
        raise BagIntegrityError(f'{where} is corrupted: it does not decompress ({error})') \
            from None
    if len(out) != size:
        raise BagIntegrityError(f'{where} is corrupted: it decompresses to {len(out)} bytes, '
                                f'its header says {size}')
    return out


def _from_indexes(handle, chunk, buffer, channel_ids):
    """{channel: (offsets, log times, record lengths)} from the message indexes, or None if
    they do not point at that channel's message records with those log times."""
    start = chunk.offset + chunk.length
    handle.seek(start)
    region = handle.read(chunk.index_length)
    found = {}
    for channel_id in channel_ids:
        at = chunk.index_offsets[channel_id] - start
        if not 0 <= at <= len(region) - 15:
            return None
        opcode, _, channel, entries = struct.unpack_from('<BQHI', region, at)
        if opcode != OP_MESSAGE_INDEX or channel != channel_id or entries % 16 or \
                at + 15 + entries > len(region):
            return None
        pairs = np.frombuffer(region, dtype=_INDEX_ENTRY, count=entries // 16, offset=at + 15)
        order = np.argsort(pairs['offset'], kind='stable')
        offsets = pairs['offset'][order].astype(np.int64)
        log_times = pairs['log_time'][order].astype(np.int64)
        lengths = _message_lengths(buffer, offsets, channel_id, log_times)
        if lengths is None:
            return None
        found[channel_id] = (offsets, log_times, lengths)
    return found


def _message_lengths(buffer, offsets, channel_id, log_times):
    """The record lengths at ``offsets`` if they are message records of ``channel_id`` with
    these log times, that end inside the chunk; else None."""
    if not offsets.size:
        return np.zeros(0, dtype=np.int64)
    if offsets[0] < 0 or offsets[-1] + MESSAGE_HEAD > buffer.size:
        return None
    heads = rows_at(buffer, offsets, MESSAGE_HEAD)
    lengths = heads[:, 1:9].copy().view('<u8')[:, 0].astype(np.int64)
    good = (np.all(heads[:, 0] == OP_MESSAGE)
            and np.all(lengths >= MESSAGE_HEAD - _RECORD.size)
            and np.all(offsets + _RECORD.size + lengths <= buffer.size)
            and np.all(heads[:, 9:11].copy().view('<u2')[:, 0] == channel_id)
            and np.all(heads[:, 15:23].copy().view('<u8')[:, 0].astype(np.int64) == log_times))
    return lengths if good else None


def _walk(buffer, channel_ids):
    """{channel: (offsets, log times, record lengths)} by walking the chunk's records one
    by one."""
    data = buffer.tobytes()
    found = {c: ([], [], []) for c in channel_ids}
    position, end = 0, len(data)
    while position + _RECORD.size <= end:
        opcode, length = _RECORD.unpack_from(data, position)
        if position + _RECORD.size + length > end:
            raise BagError(f'a record at byte {position} of a chunk runs past its end')
        if opcode == OP_MESSAGE and length >= MESSAGE_HEAD - _RECORD.size:
            channel, _, log_time = struct.unpack_from('<HIQ', data, position + 9)
            if channel in found:
                for column, value in zip(found[channel], (position, log_time, length)):
                    column.append(value)
        position += _RECORD.size + length
    return {c: tuple(np.asarray(column, np.int64) for column in columns)
            for c, columns in found.items()}
