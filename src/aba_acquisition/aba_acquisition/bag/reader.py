"""Reading bag files: the files of a run, their records chunk by chunk, recovery of cut or corrupt files.

Recovery is chunk by chunk: a chunk whose CRC does not match or that does not decompress is
skipped, its messages counted from the message index records that follow it; where damage has
destroyed the record framing, reading resumes at the next intact chunk (from the file's summary
when it has one, else found by searching for a chunk record whose CRC matches). What was skipped
is reported per file (`FileDamage`) and in a `CorruptBagWarning`; a file that ends inside a
record (killed recording, cut copy) is read up to its last complete chunk (`TruncatedBagWarning`).
An indexed ABA chunk read `deferred` is checked when its samples are first asked for
(`block_index.DeferredChunk`), and counted then if damaged.
"""
from __future__ import annotations

import bisect
import functools
import io
import mmap
import os
import re
import struct
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, ChunkIndex, Message, MessageIndex, Metadata, Schema

from .block_index import BLOCK_INDEX_NAME, BlockIndex, DeferredBlock, DeferredChunk, parse_index
from .chunks import RawMessage, chunk_records, new_raw, raw_message
from .metadata import read_metadata_yaml
from .summary import metadata_record, read_summary
from .types import (MCAP_MAGIC, BagSource, MissingBagFileWarning)


def bag_files(source: BagSource) -> list[Path]:
    """The MCAP files of one run in split order: a file, a bag directory, or a list of either.

    A directory lists the files named in metadata.yaml plus any ``*.mcap`` it does not name
    (a killed recording has no metadata.yaml, or an outdated one). A named file that is missing
    is left out with a `MissingBagFileWarning` as long as another ``.mcap`` is there.
    """
    if isinstance(source, (str, os.PathLike)):
        path = Path(source)
        if path.is_dir():
            listed: list[Path] = []
            meta = path / 'metadata.yaml'
            if meta.exists():
                listed = [path / Path(p).name for p in read_metadata_yaml(meta)['relative_file_paths']]
            extra = sorted((p for p in path.glob('*.mcap') if p not in listed), key=_split_index)
            missing = [p for p in listed if not p.exists()]
            files = [p for p in listed if p.exists()] + extra
            if not files:
                named = f' (metadata.yaml names {", ".join(p.name for p in missing)})' if missing else ''
                raise FileNotFoundError(f'no .mcap file in bag directory {path}{named}')
            if missing:
                warnings.warn(f'{meta}: names {", ".join(p.name for p in missing)}, which is not there; '
                              f'reading {", ".join(p.name for p in files)} instead', MissingBagFileWarning,
                              stacklevel=2)
            return files
        if not path.exists():
            raise FileNotFoundError(f'bag {path} does not exist')
        return [path]
    return [f for item in source for f in bag_files(item)]


def _split_index(path: Path) -> tuple[int, str]:
    match = re.search(r'_(\d+)\.mcap$', path.name)
    return (int(match.group(1)) if match else -1, path.name)


_RECORD_OPCODES = frozenset(int(op) for op in Opcode)
_CHUNK_HEADER = struct.Struct('<BQQQQI')     # opcode, length, start, end, uncompressed size, crc
_U64 = struct.Struct('<Q')
_READ_RECORDS: dict[int, Any] = {Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel, Opcode.MESSAGE: Message,
                                 Opcode.METADATA: Metadata}


@dataclass
class FileDamage:
    """What a reader skipped in one file (counts over the whole file, whatever the filters)."""
    path: Path
    chunks: int = 0                 # damaged chunks skipped (without a summary, a stretch of damaged
                                    # chunks whose framing is lost counts as one)
    bytes: int = 0                  # bytes of the file skipped
    messages: int = 0               # messages in the skipped chunks, as far as their indexes tell
    messages_known: bool = True     # False: the index of a skipped chunk was damaged too
    offsets: list[int] = field(default_factory=list)    # byte offsets of the skipped stretches
    truncated_at: int | None = None     # the file ends inside a record at this byte offset

    @property
    def corrupt(self) -> bool:
        return self.bytes > 0

    @property
    def damaged(self) -> bool:
        return self.corrupt or self.truncated_at is not None

    def describe(self) -> str:
        """One line: what was skipped, e.g. for a warning or a tool's report."""
        parts = []
        if self.corrupt:
            messages = (f'{self.messages} messages' if self.messages_known else
                        f'at least {self.messages} messages' if self.messages else 'message count unknown')
            where = ', '.join(str(o) for o in self.offsets[:5]) + (' ...' if len(self.offsets) > 5 else '')
            parts.append(f'{self.chunks} damaged chunk(s) skipped ({self.bytes} bytes, {messages}) '
                         f'at byte {where}')
        if self.truncated_at is not None:
            parts.append(f'truncated at byte {self.truncated_at} (no MCAP footer; killed recording or cut copy), '
                         f'the rest is lost')
        return f'{self.path}: ' + '; '.join(parts)


@dataclass
class ScanState:
    path: Path
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    data_complete: bool = False     # data section end reached: every intact message is there
    has_footer: bool = False        # summary and footer too: any MCAP reader opens the file
    end_offset: int = 0             # bytes of the file that were usable
    chunk_indexes: list[ChunkIndex] = field(default_factory=list)   # from the summary, if any
    chunk_starts: list[int] = field(default_factory=list)           # their offsets, sorted
    chunk_index_ends: set[int] = field(default_factory=set)         # where their message indexes start
    data_end_offset: int | None = None                              # the DataEnd record, from the footer
    summary_message_count: int | None = None                        # the summary's statistics, if any
    decoded: int = 0                                                # messages read from intact records
    damage: FileDamage | None = None
    lost_late: int = 0                      # blocks of deferred chunks found damaged when first read
    report: Callable[[], None] | None = None    # called when that happens (the damage may be new)

    def __post_init__(self) -> None:
        if self.damage is None:
            self.damage = FileDamage(self.path)


def scan_file(path: Path, state: ScanState, start_ns: int | None = None,
              end_ns: int | None = None, views: bool = False) -> Iterator[RawMessage]:
    """Messages of one MCAP file in file order, skipping damaged chunks (see the module docstring).

    A record is used only when all its bytes are in the file; a chunk only when it decompresses
    and its CRC matches. Chunks entirely outside [start_ns, end_ns] are not decompressed when
    the file's summary lists every schema and channel (they may live in a skipped chunk).
    `views`: the messages' data are read-only memoryviews into their decompressed chunk (no copy).
    """
    for _, _, messages in scan_groups(path, state, start_ns, end_ns, views):
        yield from messages


def scan_groups(path: Path, state: ScanState, start_ns: int | None = None, end_ns: int | None = None,
                views: bool = False, deferred: bool = False) -> Iterator[tuple[int, int, list[RawMessage]]]:
    """`scan_file`'s messages chunk by chunk: (first log time, last log time, messages) of each
    chunk (or message record outside a chunk). `deferred`: an indexed ABA chunk (`block_index`)
    is neither checked nor decompressed: its messages' data are `DeferredBlock`s, their times
    and headers from the index record (its own CRC checked); the chunk's CRC is checked when a
    block's samples are first asked for, a damaged one then counted in `state.damage`
    (`_lost_late`). The file stays mapped while a deferred chunk refers to it."""
    size = path.stat().st_size
    has_summary = _load_summary(path, state)
    can_skip = (start_ns is not None or end_ns is not None) and has_summary
    damage = state.damage
    assert damage is not None   # ScanState.__post_init__ sets it
    with open(path, 'rb') as f:
        if f.read(8) != MCAP_MAGIC:
            raise ValueError(f'{path} is not an MCAP file (bad magic)')
        if size <= 8 + 9:
            damage.truncated_at = 8 if size > 8 else None
            return
        buf = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
        kept = False        # a deferred chunk refers to `buf`: it stays open until they are gone
        try:
            pos = 8
            counting = False    # the message index records after a skipped chunk count its messages
            while pos + 9 <= size:
                opcode, length = struct.unpack_from('<BQ', buf, pos)
                end = pos + 9 + length
                records = None
                after = end     # where the next record is read (past its index for a deferred chunk)
                framed = opcode in _RECORD_OPCODES and end <= size and not _spans_chunk_start(state, pos, end)
                if framed and opcode == Opcode.CHUNK:
                    t0, t1 = struct.unpack_from('<QQ', buf, pos + 9)
                    outside = (end_ns is not None and t0 > end_ns) or (start_ns is not None and t1 < start_ns)
                    if can_skip and outside:
                        state.end_offset = pos = end
                        continue
                    index, index_end = _index_after(buf, pos, end, size, state) if deferred else (None, end)
                    if index is not None:
                        chunk = DeferredChunk(buf, path, pos, end - pos, index.chunk_crc32, index.headers,
                                              _deferred_walk, functools.partial(_lost_late, state))
                        kept = True
                        t0 = min(h.log_time_ns for h in index.headers)      # the index's (checked) times
                        t1 = max(h.log_time_ns for h in index.headers)
                        records = [new_raw((cid, 0, h.log_time_ns, h.log_time_ns, DeferredBlock(h, chunk, i)))
                                   for i, (h, cid) in enumerate(zip(index.headers, index.channel_ids))]
                        after = index_end
                    else:
                        with memoryview(buf)[pos + 9:end] as body:     # no copy of the compressed chunk
                            records = chunk_records(body, views)
                    # a damaged chunk's length is trusted only if a record (or the end) follows it
                    framed = records is not None or _record_starts(buf, end, size, state)
                elif framed and opcode == Opcode.METADATA and _is_block_index(buf, pos):
                    state.end_offset = pos = end      # read with its chunk (`deferred`) or not needed
                    counting = False
                    continue
                elif framed and opcode in _READ_RECORDS:
                    try:
                        stream = ReadDataStream(io.BytesIO(buf[pos + 9:end]))
                        records = [raw_message(Message.read(stream, length)) if opcode == Opcode.MESSAGE
                                   else _READ_RECORDS[opcode].read(stream)]
                    except Exception:   # garbage that happened to look like a record header
                        framed = False
                if not framed:
                    resume = _resume_offset(buf, pos, size, state)
                    if resume is None:      # nothing intact after this point: the file was cut here
                        damage.truncated_at = pos
                        break
                    _skip(damage, pos, resume - pos, _indexed_messages(buf, state, pos, resume),
                          _chunks_within(state, pos, resume))
                    counting = False
                    pos = resume
                    continue
                if opcode == Opcode.CHUNK and records is None:
                    _skip(damage, pos, end - pos, 0)
                    counting = True
                elif opcode == Opcode.MESSAGE_INDEX:
                    if counting:
                        try:
                            entries = MessageIndex.read(ReadDataStream(io.BytesIO(buf[pos + 9:end]))).records
                            damage.messages += len(entries)
                        except Exception:
                            damage.messages_known = False
                else:
                    counting = False
                group = [r for r in records or () if type(r) is RawMessage]
                if records and len(group) != len(records):
                    for record in records:
                        if type(record) is not RawMessage:
                            _keep(record, state)
                state.decoded += len(group)
                if start_ns is not None or end_ns is not None:
                    group = [m for m in group if (start_ns is None or m.log_time >= start_ns)
                             and (end_ns is None or m.log_time <= end_ns)]
                state.end_offset = pos = after
                if group and opcode == Opcode.CHUNK:
                    yield t0, t1, group
                elif group:
                    yield group[0].log_time, group[0].log_time, group
                if opcode in (Opcode.DATA_END, Opcode.FOOTER):
                    state.data_complete = True
                    state.has_footer = size >= 8 + 9 + 8 and buf[size - 8:size] == MCAP_MAGIC
                    break
            else:
                if pos < size:
                    damage.truncated_at = pos
        finally:
            if not kept:
                buf.close()
    if damage.corrupt and state.summary_message_count is not None and not can_skip:
        damage.messages = state.summary_message_count - state.decoded + state.lost_late
        damage.messages_known = True


def _lost_late(state: ScanState, chunk: DeferredChunk) -> None:
    """A deferred chunk found damaged when first read: counted like a chunk skipped while scanning."""
    assert state.damage is not None   # ScanState.__post_init__ sets it
    _skip(state.damage, chunk.offset, chunk.length, len(chunk.headers))
    state.lost_late += len(chunk.headers)
    if state.report is not None:
        state.report()


_INDEX_NAME = struct.pack('<I', len(BLOCK_INDEX_NAME)) + BLOCK_INDEX_NAME.encode()


def _is_block_index(buf: mmap.mmap, pos: int) -> bool:
    """Is the metadata record at `pos` a `block_index` record?"""
    return buf[pos + 9:pos + 9 + len(_INDEX_NAME)] == _INDEX_NAME


def _index_after(buf: mmap.mmap, pos: int, end: int, size: int, state: ScanState) -> tuple[BlockIndex | None, int]:
    """The `block_index` record of the chunk at [pos, end), after its message indexes, and where it
    ends (None: there is none, it is damaged, or names a channel not known yet: the chunk is read
    as it is)."""
    q = end
    while q + 9 <= size and buf[q] == Opcode.MESSAGE_INDEX:
        q += 9 + _U64.unpack_from(buf, q + 1)[0]
    if q + 9 > size or buf[q] != Opcode.METADATA or not _is_block_index(buf, q):
        return None, end
    stop = q + 9 + _U64.unpack_from(buf, q + 1)[0]
    if stop > size:
        return None, end
    try:
        index = parse_index(metadata_record(buf, q + 9, stop)[1])
    except ValueError:
        return None, end
    if index is None or index.chunk_offset != pos or not index.headers or \
            not set(index.channel_ids) <= state.channels.keys():
        return None, end
    return index, stop


def _deferred_walk(body: memoryview) -> list | None:
    return chunk_records(body, views=True, in_place=True)


def _spans_chunk_start(state: ScanState, pos: int, end: int) -> bool:
    """True if a record read at `pos` would swallow a chunk the summary lists (lost framing)."""
    i = bisect.bisect_right(state.chunk_starts, pos)
    return i < len(state.chunk_starts) and state.chunk_starts[i] < end


def _chunks_within(state: ScanState, start: int, stop: int) -> int:
    """Chunks the summary lists in [start, stop); 1 (one damaged stretch) without a summary."""
    if not state.chunk_starts:
        return 1
    return bisect.bisect_left(state.chunk_starts, stop) - bisect.bisect_left(state.chunk_starts, start)


def _record_starts(buf: mmap.mmap, pos: int, size: int, state: ScanState) -> bool:
    """Does a plausible record start at `pos` (or the file end there)?"""
    if state.chunk_starts:
        return pos in state.chunk_index_ends or pos in state.chunk_starts or pos == state.data_end_offset
    if pos + 9 > size:
        return pos == size
    opcode, length = struct.unpack_from('<BQ', buf, pos)
    return opcode in _RECORD_OPCODES and pos + 9 + length <= size


def _skip(damage: FileDamage, offset: int, nbytes: int, messages: int | None, chunks: int = 1) -> None:
    damage.chunks += chunks
    damage.bytes += nbytes
    damage.offsets.append(offset)
    if messages is None:
        damage.messages_known = False
    else:
        damage.messages += messages


def _resume_offset(buf: mmap.mmap, pos: int, size: int, state: ScanState) -> int | None:
    """Where reading resumes after record framing was lost at `pos`: the next chunk the summary
    lists, else the next offset holding a chunk record whose CRC matches; None if there is none
    (also when the damaged record is the DataEnd record itself: reading there again would never end)."""
    if state.chunk_indexes:
        i = bisect.bisect_right(state.chunk_starts, pos)
        resume = state.chunk_starts[i] if i < len(state.chunk_starts) else state.data_end_offset
        return resume if resume is not None and resume > pos else None
    search = pos + 1
    while True:
        found = buf.find(bytes([Opcode.CHUNK]), search, size - _CHUNK_HEADER.size)
        if found < 0:
            return None
        _, length, t0, t1, _, crc = _CHUNK_HEADER.unpack_from(buf, found)
        end = found + 9 + length
        if crc and t0 <= t1 and end <= size and chunk_records(buf[found + 9:end]) is not None:
            return found
        search = found + 1


def _indexed_messages(buf: mmap.mmap, state: ScanState, start: int, stop: int) -> int | None:
    """Messages of the chunks in [start, stop) counted from their message indexes (summary needed)."""
    if not state.chunk_indexes:
        return None
    total = 0
    for index in state.chunk_indexes:
        if not start <= index.chunk_start_offset < stop:
            continue
        offset = index.chunk_start_offset + index.chunk_length
        try:
            stream = ReadDataStream(io.BytesIO(buf[offset:offset + index.message_index_length]))
            consumed = 0
            while consumed < index.message_index_length:
                opcode, length = stream.read1(), stream.read8()
                if opcode != Opcode.MESSAGE_INDEX:
                    return None
                total += len(MessageIndex.read(stream).records)
                consumed += 9 + length
        except Exception:
            return None
    return total


def _load_summary(path: Path, state: ScanState) -> bool:
    """Fill `state` with the schemas, channels and chunk indexes of the file's summary; False
    without one (truncated file, or a damaged summary)."""
    summary = read_summary(path)
    if summary is None:     # truncated: no footer, no summary
        return False
    state.schemas.update(summary.schemas)
    state.channels.update(summary.channels)
    state.chunk_indexes = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    state.chunk_starts = [c.chunk_start_offset for c in state.chunk_indexes]
    state.chunk_index_ends = {c.chunk_start_offset + c.chunk_length for c in state.chunk_indexes}
    state.data_end_offset = _data_end_offset(path)
    if summary.statistics is not None:
        state.summary_message_count = summary.statistics.message_count
    return True


def _data_end_offset(path: Path) -> int | None:
    """Offset of the DataEnd record of a file with a footer (it ends where the summary starts)."""
    data_end_size, footer_size = 9 + 4, 9 + 8 + 8 + 4
    with open(path, 'rb') as f:
        f.seek(-(footer_size + 8), os.SEEK_END)
        footer = f.read(footer_size)
        opcode, _, summary_start = struct.unpack_from('<BQQ', footer)
        if opcode != Opcode.FOOTER:
            return None
        offset = (summary_start or f.seek(0, os.SEEK_END) - footer_size - 8) - data_end_size
        f.seek(offset)
        return offset if f.read(1) == bytes([Opcode.DATA_END]) else None


def _keep(record, state: ScanState) -> None:
    """A schema, channel or metadata record into `state`."""
    if isinstance(record, Schema):
        state.schemas[record.id] = record
    elif isinstance(record, Channel):
        state.channels[record.id] = record
    elif isinstance(record, Metadata):
        state.metadata[record.name] = dict(record.metadata)
