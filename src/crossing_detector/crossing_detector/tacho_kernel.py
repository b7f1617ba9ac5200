"""One odometer reading through the localizer core, compiled (numba): the position filter's
odometer bookkeeping and prediction (`fusion.PositionFilter.odometer`), the odometer history's
append (`odometer_history`), the projections of the new state, the trigger distance and the
passage trigger's step (`trigger_kernel`), in one call per reading (`Localizer._odometer_step`),
the node's and the batch's alike. What is rare stays in Python: a fired passage, a reversal, an
out-of-order reading (the returned code says which).

At 21,600 tacho readings in a 7-minute run the Python path cost ~11 us a reading, mostly call
overhead of ~15 small functions; this is one dispatch. The filter's scalars live in arrays
(``s``, ``si``, the constants ``k``; `PositionFilter` reads them through properties), so the
filter and this step share them; the arithmetic is that of the Python code it replaced, in the
same order (bit-identical on the benchmark runs).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .fusion_kernel import PSI, SCALE, _wrap, predict, sigma_along_compiled
from .trigger_kernel import step as trigger_step

# s: the filter's float scalars
S_LAST_RAW, S_HAS_RAW, S_ODO, S_D_STATE, S_HAS_D_STATE, S_SLACK, S_UNOBSERVED = range(7)
# si: its integer scalars
I_SIGN, I_STATE_NS, I_HAS_STATE_NS = range(3)
# k: the prediction's constants (`PositionFilter.__init__`)
K_CURVATURE_LENGTH, K_ODO_NOISE, K_GPS_ODO_NOISE, K_LATERAL_NOISE, K_HEADING_VAR, K_UNSEEN_SCALE, \
    K_CURVATURE_SIGMA, K_SCALE_NOISE = range(8)
# lk: the trigger distance's constants (`Localizer`), the rearmost channel behind the antenna per sign
L_WINDOW_AFTER, L_SEARCH_SIGMAS, L_MIN_SEARCH, L_MAX_SEARCH, L_BEHIND_FORWARD, L_BEHIND_BACK, \
    L_OFFSET_FACING = range(7)
# the returned code: flags, and the number of passages fired times FIRED
OUT_OF_ORDER, TURNED, FIRED = 1, 2, 4
_V, _M, _IV, _IM = 'float64[::1]', 'float64[:, ::1]', 'int64[::1]', 'int64[:, ::1]'
_HISTORY = f'{_IV}, {_V}, {_V}, {_IV}, {_V}'          # OdometerHistory.kernel_arrays()
_FILTER = f'{_V}, {_M}, {_HISTORY}, {_V}, {_IV}, {_V}'    # x, P, the history's, the filter's s, si, k


@njit(f'void({_IV}, {_V}, {_V}, {_IV}, int64, float64)', cache=True)
def history_append(t, d, tf, ix, t_ns: int, d_m: float) -> None:
    """`OdometerHistory.append`: kept contiguous in twice its size, compacted when it fills."""
    lo, hi, size = ix[0], ix[1], ix[2]
    if hi == t.size:                 # full: keep the newest size - 1 at the front
        keep = size - 1
        t[:keep] = t[hi - keep:hi]
        d[:keep] = d[hi - keep:hi]
        tf[:keep] = tf[hi - keep:hi]
        lo, hi = 0, keep
    t[hi] = t_ns
    tf[hi] = float(t_ns)             # correctly rounded, as NumPy's int64 -> float64 cast
    d[hi] = d_m
    hi += 1
    if hi - size > lo:
        lo = hi - size
    ix[0], ix[1] = lo, hi


@njit(cache=True)
def _interpolate(tf, d, lo: int, hi: int, t_ns: int) -> float:
    """np.interp's formula at one stamp on the float64 stamps, up to the latest (clamped before
    the first)."""
    x = float(t_ns)
    j = lo + np.searchsorted(tf[lo:hi], x, side='right') - 1      # tf[j] <= x < tf[j + 1]
    if j < lo:
        return d[lo]
    x0, d0 = tf[j], d[j]
    if j == hi - 1 or x0 == x:
        return d0
    x1, d1 = tf[j + 1], d[j + 1]
    return (d1 - d0) / (x1 - x0) * (x - x0) + d0


@njit(f'float64({_V}, {_IV}, {_V}, {_IV}, boolean, int64, int64)', cache=True)
def history_rate_mps(tf, t, d, ix, at: bool, t_ns: int, span_ns: int) -> float:
    """`OdometerHistory.rate_mps`: the signed rate over `span_ns` centred on `t_ns` (`at`; else
    ending at the latest sample) as far as the history reaches."""
    lo, hi = ix[0], ix[1]
    if hi - lo < 2:
        return 0.0
    first, last = t[lo], t[hi - 1]
    t1 = min(t_ns + span_ns // 2, last) if at else last
    t0 = max(t1 - span_ns, first)
    if t1 <= t0:
        return 0.0
    # both ends inside the history: `_interpolate` (it never extrapolates here)
    return (_interpolate(tf, d, lo, hi, t1) - _interpolate(tf, d, lo, hi, t0)) / ((t1 - t0) * 1e-9)


@njit(f'float64({_V}, {_IV}, {_V}, {_IV}, {_V}, int64)', cache=True)
def history_at(tf, t, d, ix, hf, t_ns: int) -> float:
    """`OdometerHistory.distance_at_one` (the history not empty): interpolated, after the latest
    sample extrapolated with the reported speed (or the rate)."""
    lo, hi = ix[0], ix[1]
    t_last = t[hi - 1]
    if t_ns > t_last:
        rate = history_rate_mps(tf, t, d, ix, False, 0, 200_000_000) if math.isnan(hf[0]) else hf[0]
        return d[hi - 1] + rate * (t_ns - t_last) * 1e-9
    return _interpolate(tf, d, lo, hi, t_ns)


@njit(f'void({_V}, {_M}, {_V}, {_V}, float64, boolean)', cache=True)
def dead_reckon(x, P, s, k, dd: float, scaled: bool) -> None:
    """`PositionFilter.dead_reckon`: the prediction over `dd` odometer metres with its heading
    noise, the random walk plus the curves no fix or course has seen over the track run (a
    curvature of up to 1/`min_curve_radius_m`, 2 sigma, Gauss-Markov over `curvature_length_m`,
    integrated over the distance unobserved)."""
    if dd == 0.0:
        return
    noise = k[K_ODO_NOISE] if scaled else k[K_GPS_ODO_NOISE]
    a = abs((x[SCALE] if scaled else 1.0) * dd)        # track run (`fusion_kernel.predict`'s |s|)
    ell = k[K_CURVATURE_LENGTH]
    L0 = s[S_UNOBSERVED]
    L1 = L0 + a
    s[S_UNOBSERVED] = L1
    unseen = k[K_UNSEEN_SCALE] * (L1 - L0 + ell * (math.exp(-L1 / ell) - math.exp(-L0 / ell)))
    s[S_SLACK] = predict(x, P, dd, scaled, s[S_SLACK], ell, noise, k[K_LATERAL_NOISE],
                         k[K_HEADING_VAR] * a + unseen, k[K_CURVATURE_SIGMA], k[K_SCALE_NOISE])


@njit(f'int64({_FILTER}, int64, float64, int64, float64, boolean, boolean)', cache=True)
def odometer(x, P, t, d, tf, ix, hf, s, si, k, t_ns: int, distance_m: float, direction: int,
             speed_mps: float, scaled: bool, initialized: bool) -> int:
    """`PositionFilter.odometer` (its docstring) after the source check; returns OUT_OF_ORDER for
    a reading older than the latest, else 0. `speed_mps` NaN: none."""
    last_raw = s[S_LAST_RAW]
    has_raw = s[S_HAS_RAW] != 0.0
    delta = distance_m - last_raw if has_raw else 0.0
    known = direction == 1 or direction == -1
    if known:
        delta = abs(delta) * direction
    sign = direction if known else (1 if delta >= 0 else -1)
    if math.isfinite(speed_mps):
        hf[0] = abs(speed_mps) * sign
    lo, hi = ix[0], ix[1]
    if not has_raw:
        s[S_LAST_RAW], s[S_HAS_RAW] = distance_m, 1.0
        if hi == lo or t_ns > t[hi - 1]:
            history_append(t, d, tf, ix, t_ns, s[S_ODO])
        return 0
    latest_ns = t[hi - 1] if hi else 0
    if t_ns <= latest_ns:
        if t_ns < latest_ns or distance_m != last_raw:
            return OUT_OF_ORDER
        return 0                               # same edge again (stand-still): nothing new
    s[S_LAST_RAW] = distance_m
    if delta != 0.0:
        si[I_SIGN] = 1 if delta > 0 else -1
    odo = s[S_ODO] + delta
    s[S_ODO] = odo
    history_append(t, d, tf, ix, t_ns, odo)
    if initialized:
        if s[S_HAS_D_STATE] == 0.0:
            s[S_D_STATE], s[S_HAS_D_STATE] = odo, 1.0
        dead_reckon(x, P, s, k, odo - s[S_D_STATE], scaled)
        s[S_D_STATE] = odo
        si[I_STATE_NS], si[I_HAS_STATE_NS] = t_ns, 1
    return 0


@njit(f'float64({_V}, float64)', cache=True)
def search_half_width_m(lk: np.ndarray, sigma_along_m: float) -> float:
    """Half width of the impact search for a position sigma along the running direction:
    ``search_sigmas`` sigma, within [``min_search_m``, ``max_search_m``]."""
    return min(max(lk[L_SEARCH_SIGMAS] * sigma_along_m, lk[L_MIN_SEARCH]), lk[L_MAX_SEARCH])


@njit(f'float64({_V}, float64, int64)', cache=True)
def trigger_distance_m(lk: np.ndarray, sigma_along_m: float, motion_sign: int) -> float:
    """Antenna distance past a nose tip when the last wheel has run window + search margin:
    ``window_after_m`` + the search's half width + the rearmost vertical channel behind the antenna."""
    behind = lk[L_BEHIND_FORWARD if motion_sign > 0 else L_BEHIND_BACK]
    return lk[L_WINDOW_AFTER] + search_half_width_m(lk, sigma_along_m) + behind


@njit(f'float64({_V}, int64)', cache=True)
def reversal_fire_m(lk: np.ndarray, motion_sign: int) -> float:
    """How far past its nose tip the antenna had to be for a crossing armed when the coach turns
    back (now running `motion_sign`) to fire: the last wheel of the old running direction past
    the impact and the shortest search."""
    behind = lk[L_BEHIND_BACK if motion_sign > 0 else L_BEHIND_FORWARD]
    return behind + max(lk[L_OFFSET_FACING], 0.0) + lk[L_MIN_SEARCH]


@njit(cache=True)
def _step(x, P, t, d, tf, ix, hf, s, si, k, frames, meta_i, meta_f, lists, dirs, vals, fired, lk,
         t_ns: int, distance_m: float, direction: int, speed_mps: float, scaled: bool, initialized: bool,
         prev_sign: int) -> int:
    """`step` on the unpacked arrays: `odometer`, then (filter initialised) the running direction's heading,
    the position sigma along and across it, the trigger distance and `trigger_kernel.step`.
    `prev_sign`: the running direction before (a change: TURNED, and armed crossings may fire on
    the reversal). Returns OUT_OF_ORDER | TURNED | FIRED x the rows of `fired` written."""
    code = odometer(x, P, t, d, tf, ix, hf, s, si, k, t_ns, distance_m, direction, speed_mps, scaled, initialized)
    sign = si[I_SIGN]
    turned = sign != prev_sign
    if turned:
        code |= TURNED
    if not initialized:
        return code
    heading = _wrap(x[PSI] + (0.0 if sign > 0 else math.pi))
    ee, en, nn = P[0, 0], P[0, 1], P[1, 1]
    sigma_m = sigma_along_compiled(ee, en, nn, heading)
    sigma_lat = sigma_along_compiled(ee, en, nn, heading + 0.5 * math.pi)
    heading_sigma = math.sqrt(max(P[PSI, PSI], 0.0))
    fire_m = reversal_fire_m(lk, sign) if turned else math.inf
    n = trigger_step(frames, meta_i, meta_f, lists, dirs, vals, fired, x[0], x[1], heading,
                     trigger_distance_m(lk, sigma_m, sign), sigma_lat, heading_sigma, fire_m)
    return code + FIRED * n


# `pack`'s order of the step's arrays: the history's (`OdometerHistory.kernel_arrays`), the filter's
# scalars and constants, the trigger's (`TriggerState.arrays`), the trigger distance's constants
STEP_ARRAYS = 16


def pack(slots: list[tuple[object, str]]) -> tuple[np.ndarray, np.ndarray]:
    """The step's arrays (`STEP_ARRAYS` ``getattr(owner, name)``, in `step`'s order) moved into one
    float64 and one int64 buffer, each attribute rebound to its view there (same shape and values,
    contiguous), so that `step` takes two arguments, not sixteen: numba unboxes every array
    argument of every call (~0.1 us each). The int64 buffer starts with (offset, rows, columns)
    per array."""
    assert len(slots) == STEP_ARRAYS
    arrays = [getattr(owner, name) for owner, name in slots]
    sizes = {np.float64: 0, np.int64: 3 * len(arrays)}
    head = []
    for a in arrays:
        kind = np.float64 if a.dtype == np.float64 else np.int64
        assert a.dtype == kind and a.ndim in (1, 2)
        head += [sizes[kind], a.shape[0], a.shape[1] if a.ndim == 2 else 1]
        sizes[kind] += a.size
    fbuf, ibuf = np.zeros(sizes[np.float64]), np.zeros(sizes[np.int64], np.int64)
    ibuf[:len(head)] = head
    for (owner, name), a, k in zip(slots, arrays, range(len(arrays))):
        o = head[3 * k]
        view = (fbuf if a.dtype == np.float64 else ibuf)[o:o + a.size].reshape(a.shape)
        view[...] = a
        setattr(owner, name, view)
    return fbuf, ibuf


@njit(cache=True)
def _v(buf, ibuf, k: int):
    o = ibuf[3 * k]
    return buf[o:o + ibuf[3 * k + 1] * ibuf[3 * k + 2]]


@njit(cache=True)
def _m(buf, ibuf, k: int):
    return _v(buf, ibuf, k).reshape((ibuf[3 * k + 1], ibuf[3 * k + 2]))


@njit(f'int64({_V}, {_M}, {_V}, {_IV}, int64, float64, int64, float64, boolean, boolean, int64)', cache=True)
def step(x, P, fbuf, ibuf, t_ns: int, distance_m: float, direction: int, speed_mps: float, scaled: bool,
         initialized: bool, prev_sign: int) -> int:
    """One odometer reading (`_step`) on the filter's `x`, `P` and the arrays `pack` laid out in
    `fbuf`, `ibuf`. Returns OUT_OF_ORDER | TURNED | FIRED x the rows of the trigger's `fired` written."""
    f, i = fbuf, ibuf
    return _step(x, P, _v(i, i, 0), _v(f, i, 1), _v(f, i, 2), _v(i, i, 3), _v(f, i, 4), _v(f, i, 5), _v(i, i, 6),
                 _v(f, i, 7), _m(f, i, 8), _v(i, i, 9), _v(f, i, 10), _m(i, i, 11), _m(i, i, 12), _m(f, i, 13),
                 _m(i, i, 14), _v(f, i, 15), t_ns, distance_m, direction, speed_mps, scaled, initialized, prev_sign)
