"""Train kinematics from a piecewise-linear speed profile, exact in closed form (no time stepping,
so any sample's position is found without holding the run).

`p` is the distance travelled since the start of the run [m], always increasing (speed > 0);
`t` the time since the start [s]. A profile is linear in distance (`along='distance'`) or in time
(`along='time'`) between breakpoints and constant after the last one.

- linear in distance, v = v0 + k (p - p0): v(t) = v0 e^{k tau}, p(t) = p0 + v0 (e^{k tau} - 1) / k
- linear in time, v = v0 + a tau: p(t) = p0 + v0 tau + a tau^2 / 2
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

ALONG = ('distance', 'time')


class Kinematics:
    """p(t), v(t) and t(p) of a speed profile given as [(x, speed_mps), ...] breakpoints."""

    def __init__(self, breakpoints: Sequence[tuple[float, float]], along: str = 'distance') -> None:
        if along not in ALONG:
            raise ValueError(f'speed profile "along" must be one of {ALONG}, got {along!r}')
        bp = np.asarray(breakpoints, dtype=np.float64).reshape(-1, 2)
        if len(bp) == 0:
            raise ValueError('speed profile needs at least one [x, speed] point')
        x, v = bp[:, 0], bp[:, 1]
        if not np.all(np.isfinite(bp)):
            raise ValueError('speed profile values must be finite')
        if np.any(v <= 0):
            raise ValueError(f'speed must be > 0 everywhere on the profile, got {v[v <= 0][0]:g} '
                             f'(stand-still is not simulated)')
        if x[0] < 0 or np.any(np.diff(x) <= 0):
            raise ValueError(f'speed profile {along} breakpoints must start >= 0 and strictly increase')
        if x[0] > 0:
            x, v = np.concatenate([[0.0], x]), np.concatenate([[v[0]], v])
        self.along = along
        n = len(x)
        t0, p0 = np.zeros(n), np.zeros(n)
        slope = np.zeros(n)          # k [1/s] (distance mode) or a [m/s^2] (time mode); last segment 0
        for i in range(n - 1):
            dx, dv = x[i + 1] - x[i], v[i + 1] - v[i]
            slope[i] = dv / dx
            if along == 'distance':
                p0[i + 1] = x[i + 1]
                t0[i + 1] = t0[i] + (np.log(v[i + 1] / v[i]) / slope[i] if dv != 0 else dx / v[i])
            else:
                t0[i + 1] = x[i + 1]
                p0[i + 1] = p0[i] + 0.5 * (v[i] + v[i + 1]) * dx
        self._t0, self._p0, self._v0, self._slope = t0, p0, v, slope

    def _seg_t(self, t: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self._t0, t, side='right') - 1, 0, len(self._t0) - 1)

    def state(self, t_s) -> tuple[np.ndarray, np.ndarray]:
        """(p_m, v_mps) at times `t_s` since the start (t >= 0)."""
        t = np.asarray(t_s, dtype=np.float64)
        i = self._seg_t(t)
        tau, v0, k, p0 = t - self._t0[i], self._v0[i], self._slope[i], self._p0[i]
        if self.along == 'distance':
            kt = k * tau
            growth = np.where(k != 0, np.expm1(kt) / np.where(k != 0, k, 1.0), tau)
            return p0 + v0 * growth, v0 * np.exp(kt)
        return p0 + v0 * tau + 0.5 * k * tau * tau, v0 + k * tau

    def time_at(self, p_m) -> np.ndarray:
        """Time since the start when the travelled distance reaches `p_m` (p >= 0)."""
        p = np.asarray(p_m, dtype=np.float64)
        i = np.clip(np.searchsorted(self._p0, p, side='right') - 1, 0, len(self._p0) - 1)
        d, v0, k = p - self._p0[i], self._v0[i], self._slope[i]
        if self.along == 'distance':
            safe_k = np.where(k != 0, k, 1.0)
            tau = np.where(k != 0, np.log1p(k * d / v0) / safe_k, d / v0)
        else:  # stable root of a/2 tau^2 + v0 tau - d = 0
            tau = 2.0 * d / (v0 + np.sqrt(np.maximum(v0 * v0 + 2.0 * k * d, 0.0)))
        return self._t0[i] + tau

    def speed_at_distance(self, p_m) -> np.ndarray:
        return self.state(self.time_at(p_m))[1]
