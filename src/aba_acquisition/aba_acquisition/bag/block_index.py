"""ABA blocks in chunks of their own, with an index record: their headers without decompressing them.

The writer (`BagWriter`) puts the ``aba_msgs/msg/AbaBlock`` messages of a span into a chunk of
their own, written right after the chunk of the other messages of the same span, and follows it
(after its message index records) with an MCAP metadata record named `BLOCK_INDEX_NAME`:

    chunk_offset   byte offset of the chunk record it describes
    chunk_crc32    CRC-32 of that whole chunk record as written (compressed bytes)
    blocks         JSON: per message, in chunk order, [log_time_ns, stamp_ns, sequence,
                   first_sample_index, sample_rate_hz, samples_per_channel, clipped bit mask,
                   layout, channel count, MCAP channel id]
    layouts        JSON: per channel layout, {"frame_id", "channels": [AbaChannel fields]}
    crc32          CRC-32 of the four values above joined (a damaged index is not used: the
                   chunk is then read like any other)

A metadata record, not a message: independent readers (mcap, rosbags, ros2 bag) list it among the
file's metadata and read the same topics and messages as before. A reader of this package
(`read_messages(deferred=True)`) takes every block's header from the record and reads the chunk
only when a block's samples are asked for (`DeferredBlock.cdr`): then the CRC of the chunk record
is checked, and a damaged chunk raises `ChunkDecodeError` (its blocks count as missing samples:
the localizer flags the windows cutting into them) and is counted in the file's `FileDamage`. A
damaged chunk no one asks for costs nothing and changes no result; `bag info --verify` checks
every chunk.
"""
from __future__ import annotations

import functools
import json
import mmap
import struct
import warnings
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, NamedTuple, Sequence

from isal.isal_zlib import crc32

from ..channels import SamplesUnavailable
from .types import CorruptBagWarning, decode

BLOCK_INDEX_NAME = 'aba_block_index'
BLOCK_TYPE = 'aba_msgs/msg/AbaBlock'
_U32 = struct.Struct('<I')
CHANNEL_FIELDS = ('name', 'unit', 'axle', 'side', 'axis', 'offset_from_gps_m', 'range_mps2')


class BlockHeader(NamedTuple):
    """Everything of an AbaBlock but its samples."""
    log_time_ns: int
    stamp_ns: int
    sequence: int
    first_sample_index: int
    sample_rate_hz: float
    samples_per_channel: int
    clipped: tuple[bool, ...]
    layout: tuple               # (frame_id, ((AbaChannel fields in `CHANNEL_FIELDS` order), ...))


def block_header(cdr: bytes | memoryview, log_time_ns: int) -> BlockHeader:
    """The header of one serialized AbaBlock (rosbags decoder: any valid CDR)."""
    msg = decode(BLOCK_TYPE, bytes(cdr))
    layout = (str(msg.header.frame_id), tuple((str(c.name), str(c.unit), int(c.axle), str(c.side), str(c.axis),
                                               float(c.offset_from_gps_m), float(c.range_mps2)) for c in msg.channels))
    return BlockHeader(int(log_time_ns), int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec),
                       int(msg.sequence), int(msg.first_sample_index), float(msg.sample_rate_hz),
                       int(msg.samples_per_channel), tuple(bool(c) for c in msg.clipped), layout)


def index_record(chunk_offset: int, chunk_crc32: int, headers: Sequence[BlockHeader],
                 channel_ids: Sequence[int]) -> dict[str, str]:
    """The metadata map of the index record of one ABA chunk (`channel_ids`: per header)."""
    layouts: list[str] = []
    rows = []
    for h, cid in zip(headers, channel_ids):
        key = json.dumps({'frame_id': h.layout[0], 'channels': [dict(zip(CHANNEL_FIELDS, c)) for c in h.layout[1]]},
                         sort_keys=True)
        if key not in layouts:
            layouts.append(key)
        mask = sum(1 << i for i, c in enumerate(h.clipped) if c)
        rows.append([h.log_time_ns, h.stamp_ns, h.sequence, h.first_sample_index, h.sample_rate_hz,
                     h.samples_per_channel, mask, layouts.index(key), len(h.clipped), int(cid)])
    out = {'chunk_offset': str(chunk_offset), 'chunk_crc32': str(chunk_crc32),
           'blocks': json.dumps(rows, separators=(',', ':')), 'layouts': '[' + ','.join(layouts) + ']'}
    return {**out, 'crc32': str(_index_crc(out))}


def _index_crc(data: dict[str, str]) -> int:
    return zlib.crc32('\n'.join(data[k] for k in ('chunk_offset', 'chunk_crc32', 'blocks', 'layouts')).encode())


@dataclass
class BlockIndex:
    """An index record as read back."""
    chunk_offset: int
    chunk_crc32: int
    headers: list[BlockHeader]
    channel_ids: list[int]


def parse_index(data: dict[str, str]) -> BlockIndex | None:
    """The index of an `index_record` map; None if it is not one (or damaged)."""
    try:
        if int(data['crc32']) != _index_crc(data):
            return None
        layouts = _layouts(data['layouts'])
        rows = json.loads(data['blocks'])      # the writer's numbers as it wrote them (the CRC says so)
        headers = [_header((t, s, q, f, fs, n, _clipped(mask, n_ch), layouts[k]))
                   for t, s, q, f, fs, n, mask, k, n_ch, _ in rows]
        return BlockIndex(int(data['chunk_offset']), int(data['chunk_crc32']), headers, [r[9] for r in rows])
    except (KeyError, ValueError, TypeError, IndexError):
        return None


_header = functools.partial(tuple.__new__, BlockHeader)     # without NamedTuple's Python-level __new__


@functools.lru_cache(maxsize=64)
def _layouts(text: str) -> list[tuple]:
    """The layouts of an index record (the same text in every record of a run: parsed once)."""
    return [(str(d['frame_id']), tuple(tuple(c[f] for f in CHANNEL_FIELDS) for c in d['channels']))
            for d in json.loads(text)]


@functools.lru_cache(maxsize=1024)
def _clipped(mask: int, n_ch: int) -> tuple[bool, ...]:
    return tuple(bool(mask >> i & 1) for i in range(n_ch))


class ChunkDecodeError(SamplesUnavailable):
    """A deferred chunk does not match the CRC its index record gives, does not decompress, or its
    messages are not the ones its index lists (their count, log times, stamps, sequences, first
    samples, rates or sample counts differ); warned once (`CorruptBagWarning`), raised on every access."""


class DeferredChunk:
    """One indexed chunk of a mapped file: its CRC checked and its records decompressed on the first
    `messages()` call (and kept). `lost` is told of a chunk that fails then (the reader counts it
    in its `FileDamage`).

    `decompressions` counts the decompressions of every deferred chunk of the process (tests and
    benchmarks check what a run decompressed)."""

    decompressions = 0

    def __init__(self, buf: mmap.mmap | bytes, path: Path, offset: int, length: int, chunk_crc32: int,
                 headers: Sequence[BlockHeader], walk: Callable[[memoryview], list | None],
                 lost: Callable[[DeferredChunk], None] | None = None) -> None:
        self.buf, self.path, self.offset, self.length, self.chunk_crc32 = buf, path, offset, length, chunk_crc32
        self.headers = headers
        self._walk, self._lost = walk, lost
        self._data: list | None = None
        self._error: ChunkDecodeError | None = None

    def messages(self) -> list:
        """The message data of the chunk, in index order (ChunkDecodeError: damaged, or not the
        indexed blocks; the first failure warns, every later call raises it again)."""
        if self._error is not None:
            raise self._error
        if self._data is None:
            try:
                self._data = self._read()
            except ChunkDecodeError as exc:
                self._error = exc
                if self._lost is not None:
                    self._lost(self)
                warnings.warn(f'{exc}: its {len(self.headers)} blocks count as missing samples',
                              CorruptBagWarning, stacklevel=2)
                raise
        return self._data

    def _read(self) -> list:
        record = memoryview(self.buf)[self.offset:self.offset + self.length]
        if crc32(record) != self.chunk_crc32:
            raise ChunkDecodeError(f'{self.path}: the ABA chunk at byte {self.offset} is damaged (its CRC does '
                                   f'not match its index record)')
        DeferredChunk.decompressions += 1
        records = self._walk(record[9:])
        found = [r for r in records or () if hasattr(r, 'log_time')]
        if records is None or len(found) != len(self.headers) or \
                not all(_agrees(h, r.log_time, r.data) for h, r in zip(self.headers, found)):
            raise ChunkDecodeError(f'{self.path}: the ABA chunk at byte {self.offset} passed its CRC but does '
                                   f'not hold the blocks its index record lists')
        return [r.data for r in found]


STAMP = struct.Struct('<iI')         # header.stamp sec, nanosec, right after the 4-byte CDR header
FIXED = struct.Struct('<QQdI')       # sequence, first_sample_index, sample_rate_hz, samples_per_channel


def fixed_at(cdr: bytes | memoryview) -> int:
    """Offset of the `FIXED` fields in a little-endian AbaBlock CDR message: after the encapsulation
    header (4 bytes), the stamp (8) and the frame id string (4 + its length), aligned to 8 in the body."""
    pos = 12 + _U32.unpack_from(cdr, 12)[0]
    return 4 + pos + -pos % 8


def _agrees(h: BlockHeader, log_time_ns: int, cdr: memoryview) -> bool:
    """Does a block's CDR carry the stamp, sequence, first sample, rate and sample count its index
    header lists (the header is what a deferred reader places the samples by)? Read with `struct`
    from a little-endian message, else through the decoder."""
    try:
        if cdr[1] != 1:
            return block_header(cdr, log_time_ns)[:6] == h[:6]
        sec, nsec = STAMP.unpack_from(cdr, 4)
        fixed = FIXED.unpack_from(cdr, fixed_at(cdr))
    except (struct.error, IndexError, ValueError):
        return False
    return log_time_ns == h.log_time_ns and sec * 1_000_000_000 + nsec == h.stamp_ns and \
        fixed == (h.sequence, h.first_sample_index, h.sample_rate_hz, h.samples_per_channel)


class DeferredBlock:
    """An AbaBlock message of an indexed chunk: `header` now, `cdr()` decompresses its chunk."""

    __slots__ = ('header', 'chunk', 'i')

    def __init__(self, header: BlockHeader, chunk: DeferredChunk, i: int) -> None:
        self.header, self.chunk, self.i = header, chunk, i

    def cdr(self) -> memoryview:
        return self.chunk.messages()[self.i]
