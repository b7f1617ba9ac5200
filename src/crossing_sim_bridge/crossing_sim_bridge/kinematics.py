"""Train kinematics from a piecewise-linear speed profile, exact in closed form (no time stepping,
so any sample's position is found without holding the run).

`p` is the distance travelled since the start of the run [m], always increasing (speed > 0);
`t` the time since the start [s]. A profile is linear in distance (`along='distance'`) or in time
(`along='time'`) between breakpoints and constant after the last one.

- linear in distance, v = v0 + k (p - p0): v(t) = v0 e^{k tau}, p(t) = p0 + v0 (e^{k tau} - 1) / k
- linear in time, v = v0 + a tau: p(t) = p0 + v0 tau + a tau^2 / 2
"""
from __future__ import annotations

import math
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


class Motion:
    """A speed profile with stops: braking at `decel_mps2` to stand-still at each stop's travelled
    distance, dwelling there, accelerating back at the same rate until the profile's speed is
    reached again. Same interface as `Kinematics` (p never decreases; v >= 0), still closed form:
    a chain of pieces that are the profile itself (shifted in time), constant-acceleration ramps
    or dwells.

    `stops` are (travelled distance p [m], dwell [s]) in increasing p; a stop whose braking curve
    would begin before the run's start or overlaps the previous stop's acceleration is an error.
    """

    def __init__(self, profile: Kinematics, stops: Sequence[tuple[float, float]] = (),
                 decel_mps2: float = 0.5) -> None:
        from scipy.optimize import brentq
        if not decel_mps2 > 0:
            raise ValueError(f'decel_mps2 must be > 0, got {decel_mps2!r}')
        self.profile, self.decel_mps2 = profile, float(decel_mps2)
        a = self.decel_mps2
        v_max = float(np.max(profile._v0))

        def v_of(p: float) -> float:
            return float(profile.speed_at_distance(p))

        # pieces: (kind, t0, p0, duration_s, p1, v0) with kind 'profile' | 'brake' | 'accel' | 'dwell'
        pieces: list[tuple[str, float, float, float, float, float]] = []
        t, p, prev = 0.0, 0.0, None          # prev: distance of the previous stop (accelerating from it)

        def meet(fn, lo: float, hi: float) -> float:
            return float(brentq(fn, lo, hi, xtol=1e-9))

        for i, (p_stop, dwell) in enumerate(stops):
            if dwell < 0:
                raise ValueError(f'stop {i}: dwell must be >= 0 s, got {dwell:g}')
            if p_stop <= p:
                raise ValueError(f'stop {i} at {p_stop:g} m travelled does not lie after '
                                 f'{"the start" if i == 0 else "the previous stop"} ({p:g} m)')
            brake = lambda q: v_of(q) ** 2 - 2 * a * (p_stop - q)   # noqa: E731  (< 0: still above the curve)
            if prev is None:
                if brake(p) > 0:
                    raise ValueError(f'stop {i} at {p_stop:g} m travelled: no room to brake from '
                                     f'{v_of(p):.1f} m/s at {a:g} m/s^2 after the start')
                p_brake = meet(brake, max(p, p_stop - v_max ** 2 / (2 * a) - 1.0), p_stop)
                pieces.append(('profile', t, p, float(profile.time_at(p_brake) - profile.time_at(p)), p_brake, v_of(p)))
                t += pieces[-1][3]
            else:
                go = lambda q: v_of(q) ** 2 - 2 * a * (q - prev)   # noqa: E731
                p_go = meet(go, prev, prev + v_max ** 2 / (2 * a) + 1.0)
                p_brake = meet(brake, max(prev, p_stop - v_max ** 2 / (2 * a) - 1.0), p_stop) \
                    if brake(prev) <= 0 else prev
                if p_go > p_brake:           # no time to reach the profile's speed between the stops
                    p_go = p_brake = 0.5 * (prev + p_stop)
                v_go = math.sqrt(2 * a * (p_go - prev))
                pieces.append(('accel', t, prev, v_go / a, p_go, 0.0))
                t += v_go / a
                if p_brake > p_go:
                    pieces.append(('profile', t, p_go, float(profile.time_at(p_brake) - profile.time_at(p_go)),
                                   p_brake, v_go))
                    t += pieces[-1][3]
            v_b = math.sqrt(2 * a * (p_stop - p_brake))
            pieces.append(('brake', t, p_brake, v_b / a, p_stop, v_b))
            t += v_b / a
            pieces.append(('dwell', t, p_stop, float(dwell), p_stop, 0.0))
            t += dwell
            p = prev = p_stop
        if prev is not None:
            go = lambda q: v_of(q) ** 2 - 2 * a * (q - prev)   # noqa: E731
            p_go = meet(go, prev, prev + v_max ** 2 / (2 * a) + 1.0)
            v_go = math.sqrt(2 * a * (p_go - prev))
            pieces.append(('accel', t, prev, v_go / a, p_go, 0.0))
            t += v_go / a
            p = p_go
        pieces.append(('profile', t, p, math.inf, math.inf, v_of(p)))
        self._pieces = pieces
        self._t0 = np.array([q[1] for q in pieces])
        self._p0 = np.array([q[2] for q in pieces])
        self.stop_windows_s = tuple((q[1], q[1] + q[3]) for q in pieces if q[0] == 'dwell')

    def state(self, t_s) -> tuple[np.ndarray, np.ndarray]:
        """(p_m, v_mps) at times `t_s` since the start (t >= 0)."""
        t = np.asarray(t_s, dtype=np.float64)
        i = np.clip(np.searchsorted(self._t0, t, side='right') - 1, 0, len(self._pieces) - 1)
        p, v = np.zeros(t.shape), np.zeros(t.shape)
        for j in np.unique(i):
            kind, t0, p0, dur, p1, v0 = self._pieces[j]
            m = i == j
            tau = np.minimum(t[m] - t0, dur) if math.isfinite(dur) else t[m] - t0
            if kind == 'profile':
                p[m], v[m] = self.profile.state(self.profile.time_at(p0) + tau)
            elif kind == 'brake':
                p[m], v[m] = p0 + v0 * tau - 0.5 * self.decel_mps2 * tau * tau, v0 - self.decel_mps2 * tau
            elif kind == 'accel':
                p[m], v[m] = p0 + 0.5 * self.decel_mps2 * tau * tau, self.decel_mps2 * tau
            else:
                p[m], v[m] = p0, 0.0
        return p, np.maximum(v, 0.0)

    def time_at(self, p_m) -> np.ndarray:
        """Time since the start when the travelled distance reaches `p_m` (at a stop: the departure)."""
        p = np.asarray(p_m, dtype=np.float64)
        moving = [j for j, q in enumerate(self._pieces) if q[0] != 'dwell']
        p0 = self._p0[moving]
        k = np.clip(np.searchsorted(p0, p, side='right') - 1, 0, len(moving) - 1)
        out = np.zeros(p.shape)
        for kk in np.unique(k):
            kind, t0, q0, dur, p1, v0 = self._pieces[moving[kk]]
            m = k == kk
            d = p[m] - q0
            a = self.decel_mps2
            if kind == 'profile':
                out[m] = t0 + self.profile.time_at(p[m]) - self.profile.time_at(q0)
            elif kind == 'brake':          # stable root of a/2 tau^2 - v0 tau + d = 0
                out[m] = t0 + 2.0 * d / (v0 + np.sqrt(np.maximum(v0 * v0 - 2.0 * a * d, 0.0)))
            else:
                out[m] = t0 + np.sqrt(np.maximum(2.0 * d / a, 0.0))
        return out

    def speed_at_distance(self, p_m) -> np.ndarray:
        return self.state(self.time_at(p_m))[1]
