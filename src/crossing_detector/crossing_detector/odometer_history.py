"""The odometer's recent history: distance at any recent time (the latency correction of GPS
measurements and the along-track position of every buffered ABA sample, thesis 5.2.1)."""
from __future__ import annotations

import math

import numpy as np

from . import tacho_kernel


class OdometerHistory:
    """The latest `size` (stamp_ns, signed odometer distance) pairs: distance at any recent time.

    Kept contiguous in a buffer of twice the size (compacted when it fills), so reading the
    history in time order is a view, not a gather; the stamps are kept as float64 too (what
    `np.interp` reads), so a lookup converts no array."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._t = np.zeros(2 * size, dtype=np.int64)
        self._d = np.zeros(2 * size, dtype=np.float64)
        self._tf = np.zeros(2 * size, dtype=np.float64)   # _t as float64
        self._ix = np.array([0, 0, size], dtype=np.int64)  # first valid entry, next write position, size
        self._f = np.array([math.nan])                     # latest reported signed speed (NaN: none)

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The arrays `tacho_kernel` appends to (stamps, distances, stamps as float64, indices, speed)."""
        return self._t, self._d, self._tf, self._ix, self._f

    def kernel_slots(self) -> list[tuple[object, str]]:
        """The same as (owner, attribute), for `tacho_kernel.pack` (which rebinds them to views)."""
        return [(self, name) for name in ('_t', '_d', '_tf', '_ix', '_f')]

    @property
    def _lo(self) -> int:
        return self._ix.item(0)

    @property
    def _hi(self) -> int:
        return self._ix.item(1)

    @property
    def speed_mps(self) -> float | None:
        """Latest reported signed speed (extrapolation after the latest sample), None if none."""
        v = self._f.item(0)
        return None if math.isnan(v) else v

    @speed_mps.setter
    def speed_mps(self, value: float | None) -> None:
        self._f[0] = math.nan if value is None else value

    def __len__(self) -> int:
        ix = self._ix
        return ix.item(1) - ix.item(0)

    def append(self, t_ns: int, d_m: float) -> None:
        tacho_kernel.history_append(self._t, self._d, self._tf, self._ix, int(t_ns), float(d_m))

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(stamps_ns, distances_m) in time order (read-only views, valid until the next append)."""
        t, d = self._t[self._lo:self._hi], self._d[self._lo:self._hi]
        t.flags.writeable = d.flags.writeable = False
        return t, d

    @property
    def latest(self) -> tuple[int, float]:
        """The newest (stamp_ns, distance_m), (0, 0.0) before the first."""
        hi = self._ix.item(1)
        return (self._t.item(hi - 1), self._d.item(hi - 1)) if hi else (0, 0.0)

    def rate_mps(self, t_ns: int | None = None, span_ns: int = 200_000_000) -> float:
        """Signed odometer rate over `span_ns` centred on `t_ns` as far as the history reaches
        (default: ending at the latest sample; `tacho_kernel.history_rate_mps`)."""
        return tacho_kernel.history_rate_mps(self._tf, self._t, self._d, self._ix, t_ns is not None,
                                             0 if t_ns is None else int(t_ns), span_ns)

    def distance_at(self, t_ns) -> np.ndarray:
        """Odometer at the given stamps: interpolated inside the history, extrapolated with the
        latest rate after it, clamped before its start."""
        t, d = self.arrays()
        q = np.asarray(t_ns, dtype=np.int64)
        if t.size == 0:
            raise ValueError('no odometer data yet')
        out = np.interp(q.astype(np.float64), self._tf[self._lo:self._hi], d)
        after = q > t[-1]
        if after.any():
            rate = self.rate_mps() if self.speed_mps is None else self.speed_mps
            out = np.where(after, d[-1] + rate * (q - t[-1]) * 1e-9, out)
        return out

    def distance_at_one(self, t_ns: int) -> float:
        """`distance_at` of one stamp, in scalar arithmetic (a GPS measurement's latency): the
        same value, np.interp's formula on the same float64 stamps (`tacho_kernel.history_at`)."""
        if self._ix.item(1) == self._ix.item(0):
            raise ValueError('no odometer data yet')
        return tacho_kernel.history_at(self._tf, self._t, self._d, self._ix, self._f, int(t_ns))

    def time_at(self, distance_m: float) -> int:
        """Stamp at which the odometer read `distance_m` (a run in one direction: the history is
        monotone); before the history's start: its first stamp, after its end: its last."""
        t, d = self.arrays()
        if t.size == 0:
            raise ValueError('no odometer data yet')
        tf = self._tf[self._lo:self._hi]
        if d[-1] < d[0]:
            t, d, tf = t[::-1], d[::-1], tf[::-1]
        if np.any(np.diff(d) < 0):                # reversed within the history: no unique answer
            return int(t[0] if t[0] < t[-1] else t[-1])
        return int(np.interp(distance_m, d, tf))
