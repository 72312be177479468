"""Make an interrupted recording readable again (``swingfree bag repair DIR``).

After SIGKILL or power loss a recording from :mod:`swingfree_ros.bags.writer` holds
complete splits, possibly one split still in its own sub-directory (an MCAP file
without summary, or a db3 with uncommitted rows) and a ``metadata.yaml`` that may
lag behind or be missing.  Repair keeps every split that opens, salvages the
complete chunks of a truncated MCAP stream into a new complete file, rolls back
a db3's hot journal, and rebuilds ``metadata.yaml`` from what is actually there.
It also repairs bags written by other tools in the same layout.
"""
import re
import sqlite3
import struct
import zlib
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path

import yaml
from lz4.frame import decompress as lz4_decompress
from rosbags.interfaces import MessageDefinitionFormat
from rosbags.rosbag2 import ReaderError, Writer
from rosbags.rosbag2.metadata import parse_qos
from rosbags.rosbag2.storage_mcap import McapReader
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from swingfree_ros.bags.common import STORAGES, SUFFIXES, BagError, FileInfo, TopicSpec, \
    write_metadata

try:
    from compression import zstd
except ImportError:
    from backports import zstd

MCAP_MAGIC = b'\x89MCAP0\r\n'
ZSTD_MAGIC = b'\x28\xb5\x2f\xfd'
_SPLIT_INDEX = re.compile(r'_(\d+)$')


@dataclass
class RepairReport:
    """What repair found: files kept as they were, salvaged, and lost."""

    path: str
    storage: str
    kept: list = field(default_factory=list)
    salvaged: list = field(default_factory=list)
    lost: list = field(default_factory=list)
    counts: dict = field(default_factory=dict)
    duration_s: float = 0.0

    @property
    def message_count(self):
        return sum(self.counts.values())

    def as_dict(self):
        return {'path': self.path, 'storage': self.storage, 'kept': self.kept,
                'salvaged': self.salvaged, 'lost': self.lost, 'counts': self.counts,
                'message_count': self.message_count, 'duration_s': self.duration_s}


def repair(path):
    """Repair the recording in directory ``path`` in place; returns a RepairReport."""
    bag = Path(path)
    if not bag.is_dir():
        raise BagError(f'{bag} is not a directory (repair works on a bag directory)')
    old = _old_metadata(bag)
    storage = _detect_storage(bag, old)
    suffix = SUFFIXES[storage]
    report = RepairReport(str(bag), storage)
    topics = {}
    files = []
    compression = 'none'
    for candidate in _candidates(bag, suffix):
        target = bag / candidate.name
        try:
            info, specs, zstd_messages = _inspect(candidate, storage)
            status = 'kept'
        except (ReaderError, OSError, ValueError, struct.error, sqlite3.Error) as error:
            if storage != 'mcap':
                report.lost.append({'file': candidate.name, 'reason': str(error)})
                continue
            info, specs, lost_bytes = _salvage_mcap(candidate, target)
            zstd_messages = False
            if info is None:
                report.lost.append({'file': candidate.name,
                                    'reason': f'no complete chunk ({lost_bytes} bytes)'})
                if candidate != target:  # an interrupted split with nothing to keep
                    _remove_split_dir(candidate.parent)
                continue
            status = 'salvaged'
            report.salvaged.append({'file': candidate.name, 'messages': info.message_count,
                                    'bytes_discarded': lost_bytes, 'reason': str(error)})
        if status == 'kept' and candidate != target and not info.message_count:
            report.lost.append({'file': candidate.name, 'reason': 'no committed messages'})
            _remove_split_dir(candidate.parent)  # an interrupted split with nothing to keep
            continue
        if candidate != target:
            if status == 'kept':
                candidate.replace(target)
            _remove_split_dir(candidate.parent)
        if status == 'kept':
            report.kept.append(candidate.name)
        compression = 'zstd' if zstd_messages else compression
        files.append(info)
        for spec in specs:
            topics.setdefault(spec.name, spec)
    if old and old.get('storage_identifier') == storage and \
            old.get('compression_mode') == 'message':
        compression = 'zstd'
    write_metadata(bag, storage, compression, list(topics.values()), files,
                   (old or {}).get('custom_data'))
    for info in files:
        for name, count in info.counts.items():
            report.counts[name] = report.counts.get(name, 0) + count
    nonempty = [f for f in files if f.message_count]
    if nonempty:
        report.duration_s = (max(f.end_ns for f in nonempty)
                             - min(f.start_ns for f in nonempty)) * 1e-9
    return report


def _old_metadata(bag):
    try:
        data = yaml.safe_load((bag / 'metadata.yaml').read_text())
        return data['rosbag2_bagfile_information']
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        return None


def _detect_storage(bag, old):
    if old and old.get('storage_identifier') in STORAGES:
        return old['storage_identifier']
    found = {storage for storage, suffix in SUFFIXES.items()
             if any(bag.glob(f'*{suffix}')) or any(bag.glob(f'*/*{suffix}'))}
    if not found:
        raise BagError(f'{bag} is not a rosbag2 recording: no metadata.yaml and no '
                       '.mcap or .db3 files')
    if len(found) > 1:
        raise BagError(f'{bag} holds both .mcap and .db3 files; cannot tell which is the bag')
    return found.pop()


def _candidates(bag, suffix):
    """Storage files in split order: top level, then interrupted splits in sub-directories."""
    files = [p for p in bag.glob(f'*{suffix}') if p.is_file()]
    files += [d / f'{d.name}{suffix}' for d in bag.iterdir()
              if d.is_dir() and (d / f'{d.name}{suffix}').is_file()
              and not (bag / f'{d.name}{suffix}').exists()]

    def order(p):
        match = _SPLIT_INDEX.search(p.name[:-len(suffix)])
        return (int(match.group(1)) if match else -1, p.name)
    return sorted(files, key=order)


def _inspect(path, storage):
    """Open a storage file with rosbags; returns (FileInfo, [TopicSpec], zstd per message)."""
    if storage == 'sqlite3':
        with sqlite3.connect(path) as conn:  # a normal open rolls back a hot journal
            conn.execute('SELECT count(*) FROM sqlite_master').fetchone()
        reader = Sqlite3Reader(path)
    else:
        reader = McapReader(path)
    reader.open()
    try:
        counts = {c.topic: c.msgcount for c in reader.connections}
        specs = [TopicSpec(c.topic, c.msgtype, list(c.ext.offered_qos_profiles),
                           c.msgdef.data if c.msgdef.format == MessageDefinitionFormat.MSG
                           else None, c.digest or None)
                 for c in reader.connections]
        meta = reader.metadata
        zstd_messages = False
        if storage == 'sqlite3' and sum(counts.values()):
            _, _, first = next(iter(reader.messages(reader.connections)))
            zstd_messages = bytes(first[:4]) == ZSTD_MAGIC
        if sum(counts.values()):
            info = FileInfo(path.name, meta.start_time, meta.end_time - 1, counts)
        else:
            info = FileInfo(path.name, 0, 0, counts)
    finally:
        reader.close()
    return info, specs, zstd_messages


def _remove_split_dir(split_dir):
    for leftover in split_dir.iterdir():
        leftover.unlink()
    split_dir.rmdir()


def _salvage_mcap(source, target):
    """Copy the complete records of a truncated MCAP into a new file at ``target``.

    Returns (FileInfo or None, [TopicSpec], bytes discarded).
    """
    data = source.read_bytes()
    schemas, channels, messages, end = _scan_mcap(data)
    lost = len(data) - end
    messages = [m for m in messages if m[0] in channels]
    if not messages:
        return None, [], lost
    specs = {}
    for cid, (schema_id, topic, metadata) in channels.items():
        name, encoding, msgdef = schemas[schema_id]
        if encoding != 'ros2msg':
            return None, [], len(data)
        specs[cid] = TopicSpec(topic, name, parse_qos(metadata.get('offered_qos_profiles', '')),
                               msgdef, _digest(name, msgdef))
    tmp_dir = source.parent / f'{target.stem}.salvage'
    writer = Writer(tmp_dir, version=9, storage_plugin=STORAGES['mcap'])
    writer.open()
    try:
        connections = {cid: writer.add_connection(s.name, s.msgtype, msgdef=s.msgdef,
                                                  rihs01=s.digest,
                                                  offered_qos_profiles=s.qos)
                       for cid, s in specs.items()}
        counts = {s.name: 0 for s in specs.values()}
        for cid, log_time, payload in sorted(messages, key=lambda m: m[1]):
            writer.write(connections[cid], log_time, payload)
            counts[specs[cid].name] += 1
    except BaseException:
        writer.abort()
        raise
    writer.close()
    (tmp_dir / f'{tmp_dir.name}.mcap').replace(target)
    _remove_split_dir(tmp_dir)
    if source != target and source.exists():
        source.unlink()
    times = [m[1] for m in messages]
    return FileInfo(target.name, min(times), max(times), counts), list(specs.values()), lost


def _digest(msgtype, msgdef):
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(msgdef, msgtype))
    return store.hash_rihs01(msgtype)


def _scan_mcap(data):
    """Parse MCAP records up to the first incomplete one.

    Returns schemas {id: (name, encoding, text)}, channels {id: (schema, topic, metadata)},
    messages [(channel, log_time, bytes)] and the offset where intact data ends.
    """
    schemas, channels, messages = {}, {}, []
    if data[:8] != MCAP_MAGIC:
        return schemas, channels, messages, 0
    offset = end = 8
    while offset + 9 <= len(data):
        op = data[offset]
        (length,) = struct.unpack_from('<Q', data, offset + 1)
        body_start = offset + 9
        if body_start + length > len(data) or op == 0x02:
            break
        body = data[body_start:body_start + length]
        try:
            if op == 0x06:
                _scan_records(_chunk_records(body), schemas, channels, messages)
            else:
                _scan_records(data[offset:body_start + length], schemas, channels, messages)
        except (struct.error, ValueError, zstd.ZstdError, RuntimeError):
            break
        offset = end = body_start + length
    return schemas, channels, messages, end


def _chunk_records(body):
    """Decompress a chunk record body and check its CRC."""
    _start, _end, size, crc = struct.unpack_from('<QQQI', body, 0)
    pos = 28
    (clen,) = struct.unpack_from('<I', body, pos)
    compression = body[pos + 4:pos + 4 + clen].decode()
    pos += 4 + clen
    (rlen,) = struct.unpack_from('<Q', body, pos)
    raw = body[pos + 8:pos + 8 + rlen]
    if compression == 'zstd':
        raw = zstd.decompress(raw)
    elif compression == 'lz4':
        raw = lz4_decompress(raw)
    elif compression:
        raise ValueError(f'unknown chunk compression {compression!r}')
    if len(raw) != size or (crc and zlib.crc32(raw) != crc):
        raise ValueError('chunk size or CRC mismatch')
    return raw


def _scan_records(raw, schemas, channels, messages):
    """Collect schema, channel and message records of an uncompressed record stream."""
    stream = BytesIO(raw)
    while True:
        head = stream.read(9)
        if len(head) < 9:
            return
        op, length = head[0], struct.unpack_from('<Q', head, 1)[0]
        body = stream.read(length)
        if len(body) != length:
            raise ValueError('truncated record')
        if op == 0x03:
            (sid,) = struct.unpack_from('<H', body, 0)
            name, pos = _string(body, 2)
            encoding, pos = _string(body, pos)
            text, _ = _string(body, pos)
            schemas[sid] = (name, encoding, text)
        elif op == 0x04:
            cid, sid = struct.unpack_from('<HH', body, 0)
            topic, pos = _string(body, 4)
            _encoding, pos = _string(body, pos)
            channels[cid] = (sid, topic, _string_map(body, pos))
        elif op == 0x05:
            cid, _seq, log_time, _pub = struct.unpack_from('<HIQQ', body, 0)
            messages.append((cid, log_time, bytes(body[22:])))


def _string(buf, pos):
    (n,) = struct.unpack_from('<I', buf, pos)
    if pos + 4 + n > len(buf):
        raise ValueError('truncated string')
    return bytes(buf[pos + 4:pos + 4 + n]).decode(), pos + 4 + n


def _string_map(buf, pos):
    (n,) = struct.unpack_from('<I', buf, pos)
    stop, pos, result = pos + 4 + n, pos + 4, {}
    while pos < stop:
        key, pos = _string(buf, pos)
        value, pos = _string(buf, pos)
        result[key] = value
    return result
