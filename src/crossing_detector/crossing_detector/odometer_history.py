"""The odometer's recent history: distance at any recent time (the latency correction of GPS
measurements and the along-track position of every buffered ABA sample, thesis 5.2.1)."""
from __future__ import annotations

import numpy as np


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
        self._lo = 0              # first valid entry
        self._hi = 0              # next write position
        self._latest: tuple[int, float] = (0, 0.0)
        self.speed_mps: float | None = None   # latest reported signed speed (extrapolation)

    def __len__(self) -> int:
        return self._hi - self._lo

    def append(self, t_ns: int, d_m: float) -> None:
        if self._hi == self._t.size:                 # full: keep the newest size - 1 at the front
            keep = self.size - 1
            self._t[:keep] = self._t[self._hi - keep:self._hi]
            self._d[:keep] = self._d[self._hi - keep:self._hi]
            self._tf[:keep] = self._tf[self._hi - keep:self._hi]
            self._lo, self._hi = 0, keep
        hi = self._hi
        self._t[hi] = t_ns
        self._tf[hi] = t_ns              # correctly rounded, as NumPy's int64 -> float64 cast
        self._d[hi] = d_m
        self._hi = hi = hi + 1
        if hi - self.size > self._lo:
            self._lo = hi - self.size
        self._latest = (int(t_ns), float(d_m))

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(stamps_ns, distances_m) in time order (read-only views, valid until the next append)."""
        t, d = self._t[self._lo:self._hi], self._d[self._lo:self._hi]
        t.flags.writeable = d.flags.writeable = False
        return t, d

    @property
    def latest(self) -> tuple[int, float]:
        return self._latest

    def rate_mps(self, t_ns: int | None = None, span_ns: int = 200_000_000) -> float:
        """Signed odometer rate over `span_ns` centred on `t_ns` as far as the history reaches
        (default: ending at the latest sample)."""
        if self._hi - self._lo < 2:
            return 0.0
        first, last = self._t.item(self._lo), self._latest[0]
        t1 = last if t_ns is None else min(int(t_ns) + span_ns // 2, last)
        t0 = max(t1 - span_ns, first)
        if t1 <= t0:
            return 0.0
        # both ends inside the history: `distance_at_one` interpolates (it never extrapolates here)
        return (self.distance_at_one(t1) - self.distance_at_one(t0)) / ((t1 - t0) * 1e-9)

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
        same value, np.interp's formula on the same float64 stamps, without its array overhead."""
        lo, hi = self._lo, self._hi
        if hi == lo:
            raise ValueError('no odometer data yet')
        t_last, d_last = self._latest
        if t_ns > t_last:
            rate = self.rate_mps() if self.speed_mps is None else self.speed_mps
            return d_last + rate * (t_ns - t_last) * 1e-9
        tf, d = self._tf, self._d
        x = float(t_ns)
        j = lo + int(tf[lo:hi].searchsorted(x, 'right')) - 1      # tf[j] <= x < tf[j + 1]
        if j < lo:
            return d.item(lo)
        x0, d0 = tf.item(j), d.item(j)
        if j == hi - 1 or x0 == x:
            return d0
        x1, d1 = tf.item(j + 1), d.item(j + 1)
        return (d1 - d0) / (x1 - x0) * (x - x0) + d0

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
