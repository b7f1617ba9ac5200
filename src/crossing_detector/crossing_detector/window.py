"""ABA ring buffer and the cut of one channel's window by sample range (thesis 5.2.1: the window
around the crossing whose origin is later aligned with the wheel-crossing impact).

The ring keeps whole blocks, bounded by a sample count, so memory stays flat over hours. A cut
never interpolates: samples the ring does not hold (a gap in the source's ``first_sample_index``,
or already evicted) are zeros in the cut and reported, with clipping, to the caller.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Callable

import numpy as np

from aba_acquisition.channels import Block, ChannelInfo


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
        if self._blocks:
            last = self._blocks[-1]
            if block.first_sample_index < last.end_sample_index or \
                    block.sample_rate_hz != last.sample_rate_hz:
                self.restarts += 1
                self._blocks.clear()
                self._samples = 0
            elif block.first_sample_index > last.end_sample_index:
                self.gaps += 1
        self._blocks.append(block)
        self._samples += block.n_samples
        capacity = int(self.capacity_s * block.sample_rate_hz)
        while len(self._blocks) > 1 and self._samples - self._blocks[0].n_samples >= capacity:
            self._samples -= self._blocks.popleft().n_samples

    def stamps(self) -> tuple[np.ndarray, np.ndarray]:
        """(sample indices, stamps_ns) of the first sample of every buffered block."""
        idx = np.array([b.first_sample_index for b in self._blocks], dtype=np.int64)
        t = np.array([b.stamp_ns for b in self._blocks], dtype=np.int64)
        return idx, t

    def stamp_of(self, sample_index: np.ndarray) -> np.ndarray:
        """Time of samples by index, from the stamp of the block they are in (or the nearest)."""
        idx, t = self.stamps()
        q = np.asarray(sample_index, dtype=np.int64)
        k = np.clip(np.searchsorted(idx, q, side='right') - 1, 0, idx.size - 1)
        fs = self.sample_rate_hz
        return t[k] + np.round((q - idx[k]) * 1e9 / fs).astype(np.int64)

    def cut(self, channel_name: str, start_index: int, stop_index: int) -> Cut:
        """Samples ``[start_index, stop_index)`` of one channel."""
        n = max(0, stop_index - start_index)
        data = np.zeros(n, dtype=np.float32)
        have = np.zeros(n, dtype=bool)
        clipped = False
        for b in self._blocks:
            lo, hi = max(start_index, b.first_sample_index), min(stop_index, b.end_sample_index)
            if lo >= hi:
                continue
            names = [c.name for c in b.channels]
            if channel_name not in names:
                continue
            ch = names.index(channel_name)
            data[lo - start_index:hi - start_index] = b.data[ch, lo - b.first_sample_index:hi - b.first_sample_index]
            have[lo - start_index:hi - start_index] = True
            clipped = clipped or bool(b.clipped[ch])
        return Cut(data=data, missing=int(n - have.sum()), clipped=clipped)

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
        if np.any(np.diff(t) < 0):                                 # stamps went back: no shortcut
            return self.start_index, self.end_index
        last = np.append(first[1:] - 1, self.end_index - 1)       # segment b: [first[b], last[b]]
        fs = self.sample_rate_hz
        knots = np.asarray(knots_ns, dtype=np.int64)
        knots = knots[(knots >= t[0]) & (knots <= t[-1] + (last[-1] - first[-1] + 1) * 1e9 / fs)]
        parts = [first, last]
        seg = np.searchsorted(t, knots, side='right') - 1
        for s_ in (seg, np.maximum(seg - 1, 0)):                  # and the previous block (stamp jitter)
            near = first[s_] + np.floor((knots - t[s_]) * fs / 1e9).astype(np.int64)
            parts += [np.clip(near + d, first[s_], last[s_]) for d in (-1, 0, 1, 2)]
        grid = np.concatenate(parts)
        grid = np.unique(grid)
        xg = x_of_stamp(self.stamp_of(grid))
        if grid.size == 1:
            hit = np.array([xg[0] >= lo - margin and xg[0] <= hi + margin])
            return (int(grid[0]), int(grid[0]) + 1) if hit[0] else (self.start_index, self.start_index)
        a, b = xg[:-1], xg[1:]
        hit = np.flatnonzero((np.minimum(a, b) - margin <= hi) & (np.maximum(a, b) + margin >= lo))
        if hit.size == 0:
            return self.start_index, self.start_index
        return int(grid[hit[0]]), int(grid[hit[-1] + 1]) + 1
