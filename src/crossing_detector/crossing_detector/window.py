"""ABA ring buffer and the cut of one channel's window by sample range (thesis 5.2.1: the window
around the crossing whose origin is later aligned with the wheel-crossing impact).

The ring keeps whole blocks, bounded by a sample count, so memory stays flat over hours. A cut
never interpolates: samples the ring does not hold (a gap in the source's ``first_sample_index``,
or already evicted) are zeros in the cut and reported, with clipping, to the caller.

A stand-still does not use up the ring (issue 16): the caller drops the blocks recorded while the
odometer did not move (`drop_between`), keeping a stretch at either end, so the window of a wheel
standing on a crossing for minutes still holds the braking and the departure. Dropped samples are
no measurement gap: `held` leaves them out and `cuts_in` reports where the signal was cut.
"""
from __future__ import annotations

import bisect
import itertools
import math
from collections import deque
from dataclasses import dataclass
from typing import Callable

import numpy as np
from numba import njit, types

from aba_acquisition.channels import Block, ChannelInfo, SamplesUnavailable


@dataclass
class Cut:
    data: np.ndarray          # float32 samples of the channel, zeros where missing
    missing: int              # samples the ring did not hold
    clipped: bool             # a block overlapping the cut was clipped on this channel


class AbaRing:
    """The latest `capacity_s` seconds of ABA blocks."""

    def __init__(self, capacity_s: float) -> None:
        self.capacity_s = capacity_s
        self._blocks: deque[Block] = deque()
        self._samples = 0
        self.gaps = 0                       # gaps seen in the incoming stream
        self.restarts = 0                   # source restarts (sample index went back)
        self._dropped: deque[tuple[int, int]] = deque()   # [start, end) sample ranges dropped at stand-still
        self.dropped_samples = 0            # samples dropped at stand-still, in total
        self._index: tuple[list[int], np.ndarray, np.ndarray] | None = None   # `_block_index`, until a change
        self._rows: tuple[tuple[ChannelInfo, ...], dict[str, int]] | None = None   # `_channel_row`'s names

    def __len__(self) -> int:
        return len(self._blocks)

    @property
    def channels(self) -> tuple[ChannelInfo, ...]:
        return self._blocks[-1].channels if self._blocks else ()

    @property
    def sample_rate_hz(self) -> float:
        return self._blocks[-1].sample_rate_hz if self._blocks else 0.0

    @property
    def end_ns(self) -> int | None:
        """Time just after the newest buffered sample."""
        if not self._blocks:
            return None
        b = self._blocks[-1]
        return b.stamp_ns + int(round(b.n_samples * 1e9 / b.sample_rate_hz))

    @property
    def start_index(self) -> int:
        return self._blocks[0].first_sample_index if self._blocks else 0

    @property
    def end_index(self) -> int:
        return self._blocks[-1].end_sample_index if self._blocks else 0

    def push(self, block: Block) -> None:
        self._index = None
        blocks = self._blocks
        if blocks:
            last = blocks[-1]
            first, last_end = block.first_sample_index, last.end_sample_index
            if first < last_end or block.sample_rate_hz != last.sample_rate_hz:
                self.restarts += 1
                blocks.clear()
                self._dropped.clear()
                self._samples = 0
            elif first > last_end:
                self.gaps += 1
        blocks.append(block)
        self._samples += block.n_samples
        capacity = int(self.capacity_s * block.sample_rate_hz)
        while len(blocks) > 1 and self._samples - blocks[0].n_samples >= capacity:
            self._samples -= blocks.popleft().n_samples
        dropped = self._dropped
        while dropped and dropped[0][1] <= blocks[0].first_sample_index:
            dropped.popleft()

    def drop_between(self, after_ns: int, before_ns: int) -> int:
        """Drop the buffered blocks lying entirely in the open interval (`after_ns`, `before_ns`)
        (a stand-still, less the stretches kept at its ends), never the newest; returns the samples
        dropped. Walks back from the newest block only as far as the interval reaches."""
        blocks = self._blocks
        if len(blocks) < 2 or before_ns <= after_ns:
            return 0
        fs = self.sample_rate_hz
        i, hit = len(blocks) - 2, []
        while i >= 0 and blocks[i].stamp_ns > after_ns:
            b = blocks[i]
            if b.stamp_ns + int(round(b.n_samples * 1e9 / fs)) < before_ns:
                hit.append(i)
            i -= 1
        dropped = 0
        self._index = None
        for i in hit:                                   # newest first: indices stay valid
            b = blocks[i]
            del blocks[i]
            dropped += b.n_samples
            self._add_cut(b.first_sample_index, b.end_sample_index)
        self._samples -= dropped
        self.dropped_samples += dropped
        return dropped

    def _add_cut(self, lo: int, hi: int) -> None:
        cuts = self._dropped
        k = len(cuts)
        while k and cuts[k - 1][0] > lo:              # keep the ranges sorted
            k -= 1
        if k and cuts[k - 1][1] == lo:                 # extends the cut before it
            lo = cuts[k - 1][0]
            del cuts[k - 1]
            k -= 1
        if k < len(cuts) and cuts[k][0] == hi:         # ... or the one after it
            hi = cuts[k][1]
            del cuts[k]
        cuts.insert(k, (lo, hi))

    def held(self, index: np.ndarray) -> np.ndarray:
        """Mask of the sample indices not dropped at a stand-still (gaps and evicted samples count
        as held: they are missing, not cut)."""
        q = np.asarray(index, dtype=np.int64)
        mask = np.ones(q.shape, dtype=bool)
        for lo, hi in self._dropped:
            mask &= (q < lo) | (q >= hi)
        return mask

    def cuts_in(self, start_index: int, stop_index: int) -> int:
        """Samples dropped at stand-stills inside ``[start_index, stop_index)``."""
        return sum(max(0, min(hi, stop_index) - max(lo, start_index)) for lo, hi in self._dropped)

    def _block_index(self) -> tuple[list[int], np.ndarray, np.ndarray]:
        """Every buffered block's first sample index (as a list and an array) and stamp, built
        once per change of the ring (a passage's window cuts and looks up stamps many times)."""
        if self._index is None:
            first = [b.first_sample_index for b in self._blocks]
            self._index = (first, np.array(first, dtype=np.int64),
                           np.array([b.stamp_ns for b in self._blocks], dtype=np.int64))
        return self._index

    def stamps(self) -> tuple[np.ndarray, np.ndarray]:
        """(sample indices, stamps_ns) of the first sample of every buffered block (read-only)."""
        _, idx, t = self._block_index()
        idx.flags.writeable = t.flags.writeable = False
        return idx, t

    def stamp_of(self, sample_index: np.ndarray) -> np.ndarray:
        """Time of samples by index, from the stamp of the block they are in (or the nearest)."""
        idx, t = self.stamps()
        q = np.asarray(sample_index, dtype=np.int64)
        k = np.clip(np.searchsorted(idx, q, side='right') - 1, 0, idx.size - 1)
        fs = self.sample_rate_hz
        return t[k] + np.round((q - idx[k]) * 1e9 / fs).astype(np.int64)

    def cut(self, channel_name: str, start_index: int, stop_index: int) -> Cut:
        """Samples ``[start_index, stop_index)`` of one channel, less those dropped at a stand-still
        (the signal is joined across the cut)."""
        if self.cuts_in(start_index, stop_index):
            whole = self._cut(channel_name, start_index, stop_index)
            keep = self.held(np.arange(start_index, stop_index, dtype=np.int64))
            return Cut(data=whole.data[keep], missing=whole.missing - int((~keep).sum()), clipped=whole.clipped)
        return self._cut(channel_name, start_index, stop_index)

    def _cut(self, channel_name: str, start_index: int, stop_index: int) -> Cut:
        n = max(0, stop_index - start_index)
        data = np.zeros(n, dtype=np.float32)
        have = 0                            # samples copied (the blocks do not overlap)
        clipped = False
        # the blocks are in sample order without overlap (`push` clears the ring on a restart):
        # start at the last one beginning at or before the cut, stop at the first one after it
        first = bisect.bisect_right(self._block_index()[0], start_index) - 1
        for b in itertools.islice(self._blocks, max(first, 0), None):
            b0 = b.first_sample_index
            if b0 >= stop_index:
                break
            lo, hi = max(start_index, b0), min(stop_index, b.end_sample_index)
            if lo >= hi:
                continue
            ch = self._channel_row(b.channels, channel_name)
            if ch < 0:
                continue
            try:
                samples = b.data
            except SamplesUnavailable:      # header known, samples lost: counted missing (flagged)
                continue
            data[lo - start_index:hi - start_index] = samples[ch, lo - b0:hi - b0]
            have += hi - lo
            clipped = clipped or bool(b.clipped[ch])
        return Cut(data=data, missing=n - have, clipped=clipped)

    def _channel_row(self, channels: tuple[ChannelInfo, ...], name: str) -> int:
        """Row of channel `name` in a block with these `channels`, -1 if it has none such (the
        blocks of one stream share their channel tuple: its names are listed once)."""
        rows = self._rows
        if rows is None or rows[0] is not channels:
            self._rows = rows = (channels, {c.name: k for k, c in reversed(list(enumerate(channels)))})
        return rows[1].get(name, -1)

    def span_where(self, x_of_stamp: Callable[[np.ndarray], np.ndarray], lo: float, hi: float,
                   knots_ns: np.ndarray, margin: float = 1e-6) -> tuple[int, int]:
        """Sample index range ``[i0, i1)`` that holds every buffered sample whose ``x_of_stamp(stamp)``
        lies in ``[lo, hi]``, for an `x` that is affine in time between `knots_ns` (the odometer
        history: `x` is its linear interpolation): `x` is evaluated on a grid of block edges and the
        samples around each knot only, and between two grid points it is monotone, so the range
        is exact (to `margin`). An empty range is ``(start_index, start_index)``."""
        if not self._blocks:
            return 0, 0
        first, t = self.stamps()
        grid = _span_grid(first, t, self.end_index, np.array(knots_ns, dtype=np.int64), float(self.sample_rate_hz))
        if grid.size == 0:                                         # stamps went back: no shortcut
            return self.start_index, self.end_index
        xg = np.ascontiguousarray(x_of_stamp(self.stamp_of(grid)), dtype=np.float64)
        i0, i1 = _span_hit(grid, xg, float(lo), float(hi), float(margin))
        return (i0, i1) if i1 > i0 else (self.start_index, self.start_index)


_HELD = types.Array(types.int64, 1, 'C', readonly=True)           # `AbaRing.stamps`' arrays


@njit([(types.int64[::1], types.float64[::1], types.float64, types.float64, types.float64)], cache=True)
def _span_hit(grid: np.ndarray, xg: np.ndarray, lo: float, hi: float, margin: float) -> tuple[int, int]:
    """From the first to past the last grid step whose `xg` reaches ``[lo, hi]`` (within
    `margin`; a one-point grid: that point), ``(0, 0)`` if none does."""
    if grid.size == 1:
        return (grid[0], grid[0] + 1) if xg[0] >= lo - margin and xg[0] <= hi + margin else (0, 0)
    i0 = i1 = -1
    for i in range(grid.size - 1):
        if min(xg[i], xg[i + 1]) - margin <= hi and max(xg[i], xg[i + 1]) + margin >= lo:
            i1 = i
            if i0 < 0:
                i0 = i
    return (grid[i0], grid[i1 + 1] + 1) if i0 >= 0 else (0, 0)


@njit([(_HELD, _HELD, types.int64, types.int64[::1], types.float64)], cache=True)
def _span_grid(first: np.ndarray, t: np.ndarray, end_index: int, knots: np.ndarray, fs: float) -> np.ndarray:
    """`span_where`'s grid, ascending and unique: the first and last sample of every block
    (`first`, stamps `t`, the last ending before `end_index`) and the samples -1..+2 around each
    knot inside the ring, in the block it falls into and in the one before (stamp jitter).
    Built block by block (a block's points lie within it), so only a block's few are sorted.
    Empty if the stamps go back somewhere (the grid does not bound `x` then)."""
    nb = first.size
    for b in range(1, nb):
        if t[b] < t[b - 1]:
            return np.empty(0, np.int64)
    last = np.empty(nb, np.int64)
    last[:-1] = first[1:] - 1
    last[-1] = end_index - 1
    t_end = t[-1] + (last[-1] - first[-1] + 1) * 1e9 / fs
    inside = np.sort(knots[(knots >= t[0]) & (knots <= t_end)])
    seg = np.searchsorted(t, inside, side='right') - 1            # ascending with the knots
    out = np.empty(2 * nb + 8 * inside.size, np.int64)
    buf = np.empty(2 + 8 * inside.size, np.int64)
    n_out = j0 = 0
    for b in range(nb):
        buf[0] = first[b]
        m = 1
        while j0 < inside.size and seg[j0] < b:
            j0 += 1
        j = j0
        while j < inside.size and seg[j] <= b + 1:                # knots in this block or the next
            near = first[b] + np.int64(math.floor((inside[j] - t[b]) * fs / 1e9))
            for d in range(-1, 3):
                buf[m] = min(max(near + d, first[b]), last[b])
                m += 1
            j += 1
        buf[m] = last[b]
        m += 1
        for i in range(1, m):                                    # insertion sort: nearly ascending
            v, k = buf[i], i
            while k > 0 and buf[k - 1] > v:
                buf[k] = buf[k - 1]
                k -= 1
            buf[k] = v
        for i in range(m):
            if n_out == 0 or buf[i] != out[n_out - 1]:
                out[n_out] = buf[i]
                n_out += 1
    return out[:n_out]
