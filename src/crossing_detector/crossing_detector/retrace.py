"""Re-tracing the track run while the position was not trusted (issue 16: crossings lost after a
large position correction).

After a tunnel over tight curves the dead-reckoned estimate can be tens of degrees and hundreds of
metres off; when GPS corrects it, the crossings passed meanwhile were never near the estimate and
never fired. Once the filter is good again, the track run since the last good state ``A`` is
re-traced by a fixed-interval smoother in two-filter form (Fraser-Potter): the filter's own
odometer prediction run forward from ``A`` and backward from the corrected state ``B``, fused on
(east, north, heading) with their covariances, ``P_s = (P_f^-1 + P_b^-1)^-1``. Near either end the
re-traced track is as good as that end's state, in the middle its sigma says how far it can be
off. The crossings whose nose tip the re-traced track passes (abeam and along the through route
within the trigger's tolerances, widened to 3 sigma as in `PassageTrigger.step`) are returned with
the smoothed state there, for the localizer to window (thesis 5.2.1: the window is placed along
the odometer from a known position) or flag.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Callable, NamedTuple

import numpy as np

from .fusion import PositionFilter
from .fusion_kernel import E, N, PSI
from .fusion_config import FusionConfig
from .pass_trigger import PassageTrigger, RegisterPlane, Triggered, gate_limits

STEP_M = 1.0          # odometer step of the re-traced track
_EPS = 1e-9           # regularises a covariance block of zero (a state set exactly)


class GoodState(NamedTuple):
    """A filter state known to be good: trusted, position sigma within the limit (a named tuple:
    one is taken at every good GPS update)."""
    x: np.ndarray
    P: np.ndarray
    odometer_m: float
    stamp_ns: int
    source: str | None


@dataclass(frozen=True)
class Retraced:
    """A crossing the re-traced track passed: the smoothed antenna state at its nose tip."""
    trig: Triggered
    odometer_m: float          # odometer reading when the antenna passed the nose tip
    stamp_ns: int
    motion_sign: int
    position_en: np.ndarray
    P: np.ndarray              # the end state's covariance with the smoothed (east, north, heading) block
    clear: bool                # abeam and along the through route within the un-widened tolerances


def odometer_path(a: GoodState, b: GoodState, stamps_ns: np.ndarray, distances_m: np.ndarray,
                  step_m: float = STEP_M) -> tuple[np.ndarray, np.ndarray]:
    """(odometer readings, stamps) from `a` to `b`: the history samples between them (reversals
    kept), thinned to about `step_m`; where the history does not reach back to `a`, a straight
    run of the odometer in between."""
    inside = (stamps_ns > a.stamp_ns) & (stamps_ns < b.stamp_ns)
    t = np.concatenate(([a.stamp_ns], stamps_ns[inside], [b.stamp_ns])).astype(np.int64)
    d = np.concatenate(([a.odometer_m], distances_m[inside], [b.odometer_m]))
    keep = [0]
    for j in range(1, d.size - 1):
        turn = (d[j] - d[keep[-1]]) * (d[j + 1] - d[j]) < 0
        if turn or abs(d[j] - d[keep[-1]]) >= step_m:
            keep.append(j)
    keep.append(d.size - 1)
    t, d = t[keep], d[keep]
    # a long step (no history there): subdivided, stamps interpolated
    n = np.maximum(1, np.ceil(np.abs(np.diff(d)) / step_m).astype(int))
    frac = np.concatenate([np.arange(k) / k for k in n] + [np.zeros(1)])
    base = np.concatenate([np.full(k, j) for j, k in enumerate(n)] + [np.array([d.size - 1])])
    nxt = np.minimum(base + 1, d.size - 1)
    return d[base] + frac * (d[nxt] - d[base]), (t[base] + frac * (t[nxt] - t[base])).astype(np.int64)


def _run(f: PositionFilter, start: GoodState, steps_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """States and covariances of the odometer prediction from `start` over `steps_m`."""
    f.restart_from(start.x, start.P, start.source)
    xs, Ps = [f.x[:PSI + 1].copy()], [f.P[:PSI + 1, :PSI + 1].copy()]
    for dd in steps_m:
        f.dead_reckon(float(dd))
        xs.append(f.x[:PSI + 1].copy())
        Ps.append(f.P[:PSI + 1, :PSI + 1].copy())
    return np.array(xs), np.array(Ps)


def smooth(f: PositionFilter, a: GoodState, b: GoodState, path_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two-filter smoother over `path_m` (odometer readings from `a` to `b`): (east, north,
    heading) and their 3x3 covariance at each reading. `f` is a scratch filter (its state is
    overwritten)."""
    steps = np.diff(path_m)
    xf, Pf = _run(f, a, steps)
    xb, Pb = _run(f, b, -steps[::-1])
    xb, Pb = xb[::-1], Pb[::-1]
    xb = xb.copy()
    xb[:, PSI] = xf[:, PSI] + np.angle(np.exp(1j * (xb[:, PSI] - xf[:, PSI])))    # same branch
    reg = _EPS * np.eye(3)
    If, Ib = np.linalg.inv(Pf + reg), np.linalg.inv(Pb + reg)
    Ps = np.linalg.inv(If + Ib)
    xs = np.einsum('kij,kj->ki', Ps, np.einsum('kij,kj->ki', If, xf) + np.einsum('kij,kj->ki', Ib, xb))
    return xs, 0.5 * (Ps + np.transpose(Ps, (0, 2, 1)))


def passed_crossings(geometry: RegisterPlane, path_m: np.ndarray, stamps_ns: np.ndarray, xs: np.ndarray,
                     Ps: np.ndarray, end_P: np.ndarray, lateral_tolerance_m: float,
                     max_heading_error_rad: float) -> list[Retraced]:
    """The crossings whose nose tip the re-traced track (`xs`, `Ps` at the odometer readings
    `path_m`) passes, in the order passed: the antenna's along-track coordinate goes from before
    the tip to past it, abeam and along the through route within the trigger's gates widened by
    the smoothed sigma (`pass_trigger.gate_limits`, as `PassageTrigger.step`)."""
    dd = np.diff(path_m)
    moving = dd != 0
    if not np.any(moving):
        return []
    sign = np.where(dd >= 0, 1.0, -1.0)
    heading = xs[:-1, PSI] + np.where(sign > 0, 0.0, math.pi)       # running direction per segment
    m = np.stack([np.sin(heading), np.cos(heading)], axis=-1)
    p0, p1 = xs[:-1, :2], xs[1:, :2]
    lo, hi = np.minimum(p0, p1).min(axis=0), np.maximum(p0, p1).max(axis=0)
    var_pos = Ps[:, E, E] + Ps[:, N, N]
    reach = 3.0 * math.sqrt(float(var_pos.max())) + lateral_tolerance_m
    en = geometry.en
    near = np.flatnonzero(np.all((en >= lo - reach) & (en <= hi + reach), axis=1))
    out: list[Retraced] = []
    for i in near:
        u = geometry.unit[i]
        cos_dir = m @ u
        s = np.where(cos_dir >= 0, 1.0, -1.0)
        a0, a1 = s * ((p0 - en[i]) @ u), s * ((p1 - en[i]) @ u)
        for j in np.flatnonzero(moving & (a0 < 0) & (a1 >= 0)):
            w = float(-a0[j] / (a1[j] - a0[j]))
            k = j if w < 0.5 else j + 1
            pos = p0[j] + w * (p1[j] - p0[j])
            left = np.array([-m[j, 1], m[j, 0]])
            sig_lat = math.sqrt(max(float(left @ Ps[k][:2, :2] @ left), 0.0))
            sig_psi = math.sqrt(max(float(Ps[k][PSI, PSI]), 0.0))
            lateral = abs(float((pos - en[i]) @ np.array([-u[1], u[0]])))
            tol, min_cos = gate_limits(lateral_tolerance_m, max_heading_error_rad, sig_lat, sig_psi)
            if lateral > tol or abs(cos_dir[j]) < min_cos:
                continue
            P = end_P.copy()
            P[:PSI + 1, :] = P[:, :PSI + 1] = 0.0
            P[:PSI + 1, :PSI + 1] = Ps[k]
            clear = lateral <= lateral_tolerance_m and abs(cos_dir[j]) >= math.cos(max_heading_error_rad)
            out.append(Retraced(Triggered(int(i), 'facing' if cos_dir[j] >= 0 else 'trailing'),
                                float(path_m[j] + w * dd[j]),
                                int(stamps_ns[j] + w * (stamps_ns[j + 1] - stamps_ns[j])),
                                int(sign[j]), np.asarray(pos, float), P, bool(clear)))
    return sorted(out, key=lambda r: r.stamp_ns)


class Retracer:
    """Watches the GPS updates of a `PositionFilter` for a large correction (the position moved by
    more than `rearm_m`, or its sigma was above `sigma_limit_m` before the update) and, once the
    filter is good again (trusted, sigma within the limit), re-traces the track from the last good
    state: the crossings the re-traced track passed that were neither fired nor placed since
    (`fired`) and whose trigger line it passed are returned, each marked passed in the trigger."""

    def __init__(self, geometry: RegisterPlane, filter_config: FusionConfig, lateral_tolerance_m: float,
                 max_heading_error_deg: float, rearm_m: float, sigma_limit_m: float) -> None:
        self.geometry = geometry
        self.lateral_tolerance_m = lateral_tolerance_m
        self.max_heading_error_rad = math.radians(max_heading_error_deg)
        self.rearm_m = rearm_m
        self.sigma_limit_m = sigma_limit_m
        # `_above_limit`'s trace bounds, a margin far above the projection's rounding either side
        self._limit2_below, self._limit2_above = sigma_limit_m ** 2 * (1 - 1e-6), sigma_limit_m ** 2 * (1 + 1e-6)
        self._scratch = PositionFilter(filter_config)
        self._good: GoodState | None = None
        self._corrected = False
        self._fired: deque[tuple[int, float, int, str]] = deque(maxlen=4 * max(64, len(geometry.crossings)))

    def fired(self, stamp_ns: int, odometer_m: float, trig: Triggered) -> None:
        """A passage the trigger fired or the localizer placed (never produced twice)."""
        self._fired.append((int(stamp_ns), float(odometer_m), trig.index, trig.direction))

    def _above_limit(self, f: PositionFilter) -> bool:
        """Is the position sigma of `f` (the larger of along and across the running direction)
        above `sigma_limit_m`? Its square lies between half the trace of the position covariance
        (the two variances' sum) and the trace: decided from the trace unless that is near the
        limit, else projected (`sigmas_along_left_m`)."""
        item = f.P.item
        trace = item(0, 0) + item(1, 1)
        if trace < self._limit2_below:
            return False
        if 0.5 * trace > self._limit2_above:
            return True
        return max(f.sigmas_along_left_m(f.motion_heading_rad)) > self.sigma_limit_m

    def before(self, f: PositionFilter) -> tuple[float, float, bool] | None:
        """What `after` compares with, taken just before a GPS update: (east, north, sigma above
        the limit)."""
        return (f.x.item(E), f.x.item(N), self._above_limit(f)) if f.initialized else None

    def after(self, f: PositionFilter, before: tuple[float, float, bool] | None, trigger: PassageTrigger,
              trigger_m: Callable[[], float]) -> list[Retraced]:
        """After a GPS update: the crossings found by re-tracing, if it is due (else none);
        `trigger_m()`: the trigger distance now (asked only for a re-trace)."""
        if not f.initialized or f.state_ns is None:
            return []
        if before is not None and (before[2] or
                                   math.hypot(f.x.item(E) - before[0], f.x.item(N) - before[1]) > self.rearm_m):
            self._corrected = True
        if not f.trusted or self._above_limit(f):
            return []
        now = GoodState(f.x.copy(), f.P.copy(), f.odometer_m, int(f.state_ns), f.source)
        out = self._retrace(self._good, now, f, trigger, trigger_m()) if self._corrected and self._good else []
        self._good, self._corrected = now, False
        return out

    def _produced(self, a: GoodState, trig: Triggered, trigger: PassageTrigger) -> bool:
        if trigger.quiet_for(trig.index) == trig.direction:
            return True
        near_m = self.rearm_m
        return any(i == trig.index and d == trig.direction and (t >= a.stamp_ns or abs(o - a.odometer_m) <= near_m)
                   for t, o, i, d in self._fired)

    def _retrace(self, a: GoodState, b: GoodState, f: PositionFilter, trigger: PassageTrigger,
                 trigger_m: float) -> list[Retraced]:
        t, d = f.history.arrays()
        path, stamps = odometer_path(a, b, t, d)
        if path.size < 2:
            return []
        xs, Ps = smooth(self._scratch, a, b, path)
        out = []
        for r in passed_crossings(self.geometry, path, stamps, xs, Ps, b.P, self.lateral_tolerance_m,
                                  self.max_heading_error_rad):
            if self._produced(a, r.trig, trigger):
                continue
            if abs(f.distance_scale * (b.odometer_m - r.odometer_m)) < trigger_m:
                continue           # its trigger line is still ahead: `PassageTrigger.step` arms and fires it
            trigger.mark_passed(r.trig)
            self.fired(r.stamp_ns, r.odometer_m, r.trig)
            out.append(r)
        return out
