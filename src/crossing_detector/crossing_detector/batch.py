"""The localizer as a batch step over a recorded bag: the same `Localizer` core as
`localizer_node`, fed the same values in the bag's log-time order, so a replayed bag gives the
passages the live run gave.

    from crossing_detector.batch import localize_bag
    passages = localize_bag('run.mcap', load_register('crossings.csv'), LocalizerConfig())

The input path decodes no more than the passages need: tacho, GPS fix and GPS velocity messages
of a chunk are read at once as numpy records (`cdr_layout`: one structured dtype per message
layout, checked against the message length; a message of another layout goes through the
rosbags decoder) and turned into the core's input records (`core_inputs`), and an ABA
block's samples are decoded only when the localizer cuts a window out of it (`LazyBlock`):
in a bag whose ABA blocks have chunks of their own (`aba_acquisition.bag.block_index`) a block
is made from its index record and its chunk is decompressed only then, so chunks outside every
crossing window are never decompressed; in an older bag the block keeps its serialized bytes.
The records handed to the core are the ones `localizer_input.to_record` makes of the decoded
messages (test_localizer_batch compares both paths on a simulated run).
"""
from __future__ import annotations

import gc
import struct
from dataclasses import dataclass
from operator import itemgetter
from pathlib import Path
from typing import Iterable, Iterator, Mapping

import numpy as np

from aba_acquisition.bag import decode, normalize_topic, read_messages
from aba_acquisition.bag.block_index import FIXED, STAMP, DeferredBlock, fixed_at
from aba_acquisition.channels import Block, ChannelInfo
from aba_acquisition.msg_conv import block_from_msg

from .localizer import Localizer
from .localizer_config import DEFAULT_LOCALIZER_CONFIG, LocalizerConfig
from .localizer_input import TOPICS, to_record
from .localizer_records import LocalizerInput, fix_record, tacho_record, velocity_record
from .passage import Passage
from .register import Register

CDR_HEADER = 4            # encapsulation header before the CDR body (alignment counts from its end)
BATCH_MESSAGES = 2000     # messages decoded together

# fields after std_msgs/Header, in CDR order: (name, numpy type, count)
_FIELDS: dict[str, list[tuple[str, str, int]]] = {
    'tacho': [('pulses', '<u8', 1), ('distance_m', '<f8', 1), ('speed_mps', '<f8', 1), ('direction', 'i1', 1),
              ('pulses_per_revolution', '<u4', 1), ('wheel_diameter_m', '<f8', 1)],
    'fix': [('status', 'i1', 1), ('service', '<u2', 1), ('latitude', '<f8', 1), ('longitude', '<f8', 1),
            ('altitude', '<f8', 1), ('position_covariance', '<f8', 9), ('position_covariance_type', 'u1', 1)],
    'vel': [('linear', '<f8', 3), ('angular', '<f8', 3)],
}


def cdr_layout(kind: str, frame_id_bytes: int) -> np.dtype:
    """Structured dtype of one whole CDR message of input `kind` whose header's frame_id takes
    `frame_id_bytes` (with its NUL): XCDR1 little endian, primitives aligned to their size."""
    names, offsets = ['sec', 'nanosec'], [CDR_HEADER, CDR_HEADER + 4]
    formats: list[str | tuple[str, tuple[int]]] = ['<i4', '<u4']
    pos = 12 + frame_id_bytes                     # body offset after sec, nanosec, string length, string
    for name, fmt, count in _FIELDS[kind]:
        size = np.dtype(fmt).itemsize
        pos += -pos % size
        names.append(name)
        formats.append(fmt if count == 1 else (fmt, (count,)))
        offsets.append(CDR_HEADER + pos)
        pos += size * count
    return np.dtype({'names': names, 'formats': formats, 'offsets': offsets, 'itemsize': CDR_HEADER + pos})


def _layout_groups(kind: str, messages: list[bytes | memoryview]
                   ) -> tuple[bytes, list[tuple[np.dtype | None, np.ndarray]]]:
    """The messages joined, and their indices grouped by CDR layout (None: not a plain
    little-endian layout), the header's frame id length of every message read at once."""
    joined = b''.join(messages)
    n = len(messages)
    lengths = np.fromiter(map(len, messages), np.int64, n)
    starts = np.cumsum(lengths) - lengths
    u8 = np.frombuffer(joined, np.uint8)
    frame = np.full(n, -1, np.int64)
    ok = np.flatnonzero(lengths >= 16)
    ok = ok[u8[starts[ok] + 1] == 1]                          # encapsulation: CDR little endian
    at = starts[ok, None] + CDR_HEADER + 8 + np.arange(4)
    frame[ok] = u8[at].astype(np.int64) @ np.array([1, 1 << 8, 1 << 16, 1 << 24], np.int64)
    out: list[tuple[np.dtype | None, np.ndarray]] = []
    odd = np.zeros(n, bool)
    for f in np.unique(frame[frame >= 0]).tolist():
        dt = cdr_layout(kind, f)
        of_frame = frame == f
        fits = of_frame & (lengths == dt.itemsize)
        odd |= of_frame & ~fits
        if fits.any():
            out.append((dt, np.flatnonzero(fits)))
    odd |= frame < 0
    if odd.any():
        out.append((None, np.flatnonzero(odd)))
    return joined, out


def core_inputs(kind: str, messages: list[bytes | memoryview]) -> list[LocalizerInput | None]:
    """Per message its input record (`localizer_input.to_record`: tacho, fix or velocity; None for
    a velocity the core skips), the fields of all messages of a layout read at once; a message of
    another layout goes through the rosbags decoder."""
    out: list[LocalizerInput | None] = [None] * len(messages)
    joined, groups = _layout_groups(kind, messages)
    for dt, idx in groups:
        if dt is None:
            for i in idx.tolist():
                out[i] = to_record(kind, decode(TOPICS[kind][1], bytes(messages[i])))
            continue
        if len(groups) == 1:        # every message of one layout: read where they are
            r = np.frombuffer(joined, dtype=dt)
        else:
            r = np.frombuffer(b''.join(messages[i] for i in idx.tolist()), dtype=dt)
        stamps = (r['sec'].astype(np.int64) * 1_000_000_000 + r['nanosec'].astype(np.int64)).tolist()
        rows: Iterable[LocalizerInput | None]
        if kind == 'tacho':
            rows = map(tacho_record, stamps, r['distance_m'].tolist(), r['direction'].tolist(),
                       r['speed_mps'].tolist())
        elif kind == 'fix':
            rows = map(fix_record, stamps, r['latitude'].tolist(), r['longitude'].tolist(),
                       r['position_covariance'], r['position_covariance_type'].tolist(), r['status'].tolist())
        else:
            rows = map(velocity_record, stamps, r['linear'][:, 0].tolist(), r['linear'][:, 1].tolist())
        if len(groups) == 1:
            out = list(rows)
        else:
            for i, row in zip(idx.tolist(), rows):
                out[i] = row
    return out


class LazyBlock(Block):
    """An `AbaBlock` whose samples are decoded on first access of `data`: from its CDR bytes, or
    (`deferred`) from its chunk, decompressed then (`block_index.DeferredBlock`)."""

    def __init__(self, channels: tuple[ChannelInfo, ...], n_samples: int, header: tuple, clipped: np.ndarray,
                 cdr: bytes | memoryview | None = None, data_offset: int = 0,
                 deferred: DeferredBlock | None = None) -> None:
        self.sequence, self.first_sample_index, self.sample_rate_hz, self.stamp_ns = header
        self.channels = channels
        self._shape = (len(channels), n_samples)
        self._n = n_samples
        self.clipped = clipped
        self._cdr: bytes | memoryview | None = cdr
        self._offset, self._deferred = data_offset, deferred
        self._data: np.ndarray | None = None

    @property
    def data(self) -> np.ndarray:  # type: ignore[override]  # Block.data, decoded on first use
        if self._data is None:
            if self._deferred is not None:
                self._cdr = self._deferred.cdr()
                self._offset = _samples_at(self._cdr, *self._shape)
                self._deferred = None
            assert self._cdr is not None
            if self._offset < 0:        # not the plain layout: the decoder's reading
                self._data = block_from_msg(decode(TOPICS['aba'][1], bytes(self._cdr))).data
            else:
                self._data = np.frombuffer(self._cdr, dtype='<f4', count=self._shape[0] * self._shape[1],
                                           offset=self._offset).reshape(self._shape)
        return self._data

    @property
    def n_samples(self) -> int:
        return self._n


@dataclass
class _AbaTemplate:
    """Byte layout of an AbaBlock as the first block of a channel set gave it."""
    block: Block
    length: int
    fixed_at: int          # offset of sequence, first_sample_index, sample_rate_hz, samples_per_channel
    same: tuple[tuple[int, int], ...]  # byte ranges equal to the template's (frame_id; channel set, count)
    data_at: int
    cdr: bytes

    def __post_init__(self) -> None:
        # one C call cuts every range out of a message: those bytes joined equal `key`
        slices = [slice(a, b) for a, b in self.same] + [slice(0, 0)]    # >= 2: itemgetter gives a tuple
        self.cut = itemgetter(*slices)
        self.key = b''.join(self.cut(self.cdr))


class AbaDecoder:
    """AbaBlock CDR -> `LazyBlock` when the message has the layout of the previous full decode
    (same length, frame id and channel descriptions), else a full rosbags decode."""

    def __init__(self) -> None:
        self._t: _AbaTemplate | None = None

    def __call__(self, cdr: bytes) -> Block:
        t = self._t
        if t is not None and len(cdr) == t.length and b''.join(t.cut(cdr)) == t.key:
            seq, first, fs, n = FIXED.unpack_from(cdr, t.fixed_at)
            if n == t.block.n_samples:
                sec, nsec = STAMP.unpack_from(cdr, CDR_HEADER)
                n_ch = len(t.block.channels)
                clipped = np.frombuffer(cdr, dtype=bool, count=n_ch, offset=len(cdr) - n_ch).copy()
                return LazyBlock(t.block.channels, n, (seq, first, fs, sec * 1_000_000_000 + nsec), clipped,
                                 cdr, t.data_at)
        block = block_from_msg(decode(TOPICS['aba'][1], bytes(cdr)))
        self._t = self._template(block, cdr)
        return block

    @staticmethod
    def _template(block: Block, cdr: bytes) -> _AbaTemplate | None:
        """The layout of `cdr` (None if it is not the plain layout of `block`): where the fixed
        fields and the samples are, and which bytes carry the frame id and the channel
        descriptions (CDR padding bytes are not compared: serializers leave them undefined)."""
        n_ch, n = block.data.shape
        data_at = _samples_at(cdr, n_ch, n)
        if data_at < 0:
            return None
        frame_len = struct.unpack_from('<I', cdr, CDR_HEADER + 8)[0]
        at = fixed_at(cdr)
        try:
            ranges = [(CDR_HEADER + 8, CDR_HEADER + 12 + frame_len)] + _channel_ranges(
                cdr, at + FIXED.size - CDR_HEADER, n_ch)
        except struct.error:
            return None
        if data_at <= at or ranges[-1][1] > data_at or FIXED.unpack_from(cdr, at)[3] != n or \
                not np.array_equal(np.frombuffer(cdr, '<f4', n_ch * n, data_at).reshape(n_ch, n), block.data):
            return None
        return _AbaTemplate(block, len(cdr), at, _merged(ranges), data_at, cdr)


def _samples_at(cdr: bytes | memoryview, n_ch: int, n: int) -> int:
    """Offset of the float32 samples of a little-endian AbaBlock of `n_ch` x `n` (-1: another layout)."""
    at = len(cdr) - n_ch - 4 - 4 * n_ch * n
    ok = len(cdr) > CDR_HEADER and cdr[1] == 1 and at > CDR_HEADER + 4 and \
        struct.unpack_from('<I', cdr, at - 4)[0] == n_ch * n
    return at if ok else -1


class DeferredBlocks:
    """`block_index.DeferredBlock` -> `LazyBlock` (the channel descriptions shared per layout, the
    clipped flags per value: read-only arrays)."""

    def __init__(self) -> None:
        self._channels: dict[tuple, tuple[ChannelInfo, ...]] = {}
        self._clipped: dict[tuple[bool, ...], np.ndarray] = {}

    def __call__(self, d: DeferredBlock) -> LazyBlock:
        h = d.header
        channels = self._channels.get(h.layout)
        if channels is None:
            channels = self._channels[h.layout] = tuple(ChannelInfo(*c) for c in h.layout[1])
        clipped = self._clipped.get(h.clipped)
        if clipped is None:
            clipped = self._clipped[h.clipped] = np.array(h.clipped, dtype=bool)
            clipped.flags.writeable = False
        return LazyBlock(channels, h.samples_per_channel, (h.sequence, h.first_sample_index, h.sample_rate_hz,
                                                           h.stamp_ns), clipped, deferred=d)


def _merged(ranges: list[tuple[int, int]]) -> tuple[tuple[int, int], ...]:
    """Byte ranges with adjacent ones joined (fewer comparisons per message, the same bytes)."""
    out: list[tuple[int, int]] = []
    for a, b in sorted(ranges):
        if out and a <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    return tuple(out)


def _channel_ranges(cdr: bytes, pos: int, n_ch: int) -> list[tuple[int, int]]:
    """Byte ranges (absolute) of the `channels` sequence of an AbaBlock body from `pos` (its
    count; body offsets): count, then per AbaChannel the strings name, unit, uint8 axle, strings
    side, axis, float64 offset_from_gps_m, range_mps2 (aba_msgs/msg/AbaChannel.msg)."""
    out = []

    def take(size: int, align: int) -> None:
        nonlocal pos
        pos += -pos % align
        out.append((CDR_HEADER + pos, CDR_HEADER + pos + size))
        pos += size

    def string() -> None:
        take(4, 4)
        take(struct.unpack_from('<I', cdr, out[-1][0])[0], 1)

    take(4, 4)
    if struct.unpack_from('<I', cdr, out[-1][0])[0] != n_ch:
        raise struct.error('channel count')
    for _ in range(n_ch):
        string()
        string()
        take(1, 1)
        string()
        string()
        take(16, 8)
    take(4, 4)                                   # the data count
    return out


def iter_bag_inputs(bag_path: str | Path, topics: Mapping[str, str] | None = None,
                    damage: list | None = None) -> Iterator[tuple[str, LocalizerInput | None]]:
    """(kind, record) of every localizer input in the bag's order: a `LazyBlock`/`Block` for 'aba',
    the `core_inputs` record for 'tacho', 'fix', 'vel' (None: skipped); what the reader skipped in a damaged bag is
    appended to `damage` (`aba_acquisition.bag.FileDamage`)."""
    for batch in _input_batches(bag_path, topics, damage):
        yield from batch


def _input_batches(bag_path: str | Path, topics: Mapping[str, str] | None,
                   damage: list | None) -> Iterator[list[tuple[str, LocalizerInput | None]]]:
    """`iter_bag_inputs`, `BATCH_MESSAGES` at a time (the small messages decoded together)."""
    names = {kind: normalize_topic((topics or {}).get(kind, default)) for kind, (default, _) in TOPICS.items()}
    kind_of = {topic: kind for kind, topic in names.items()}
    aba = AbaDecoder()
    deferred = DeferredBlocks()
    batch: list[tuple[str, bytes]] = []

    def decode() -> list[tuple[str, LocalizerInput | None]]:
        out: list = [None] * len(batch)
        small: dict[str, list[int]] = {}
        for i, (kind, cdr) in enumerate(batch):
            if kind == 'aba':
                out[i] = kind, deferred(cdr) if type(cdr) is DeferredBlock else aba(cdr)
            else:
                small.setdefault(kind, []).append(i)
        for kind, idx in small.items():
            for i, rec in zip(idx, core_inputs(kind, [batch[i][1] for i in idx])):
                out[i] = kind, rec
        batch.clear()
        return out

    for m in read_messages(bag_path, topics=list(kind_of), damage=damage, views=True, deferred=True):
        batch.append((kind_of[m.topic], m.cdr))
        if len(batch) >= BATCH_MESSAGES:
            yield decode()
    yield decode()


_FROZEN = False      # `freeze_long_lived` ran in this process


def freeze_long_lived() -> None:
    """Move the objects alive now (modules, the numba/SciPy/NumPy internals, the register) out of
    the cyclic garbage collector's reach, once per process: a full collection walks every one of
    them (~170,000 after the imports; 0.1-0.3 s each, once or twice per 7-minute run) though none
    is garbage. The run's own objects are collected as before (`gc.freeze`)."""
    global _FROZEN
    if not _FROZEN:
        gc.freeze()
        _FROZEN = True


def iter_bag_passages(bag_path: str | Path, register: Register,
                      config: LocalizerConfig = DEFAULT_LOCALIZER_CONFIG,
                      topics: Mapping[str, str] | None = None, damage: list | None = None) -> Iterator[Passage]:
    """Passages as they are found; `topics` maps input kinds ('aba', 'tacho', 'fix', 'vel') to
    bag topics when they were recorded under other names; what the reader skipped in a damaged
    bag is appended to `damage` (`aba_acquisition.bag.FileDamage`)."""
    freeze_long_lived()
    core = Localizer(register, config)
    for batch in _input_batches(bag_path, topics, damage):
        yield from core.feed_all([r for _, r in batch])   # passages in order, a batch of records at a time
    yield from core.flush()


def localize_bag(bag_path: str | Path, register: Register, config: LocalizerConfig = DEFAULT_LOCALIZER_CONFIG,
                 topics: Mapping[str, str] | None = None) -> list[Passage]:
    """Every passage of a bag (see `iter_bag_passages`)."""
    return list(iter_bag_passages(bag_path, register, config, topics))
