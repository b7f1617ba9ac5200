"""The passage trigger's per-step test, compiled (numba): `pass_trigger.PassageTrigger.step`'s
candidate set, its armed and quiet crossings and the along-track, lateral and heading gates, held
in arrays so that `tacho_kernel.step` runs a whole tacho reading in one call.

The state (`TriggerState`, one per trigger): ``frames`` (n, 4) nose tip east, north and the
through-route unit vector of every crossing; ``meta_i`` / ``meta_f`` the scalars below; ``lists``
(3, n) the candidate indices (ascending), the armed ones in the order they were armed (a dict's
insertion order: the on-reversal fires of a step come out in it) and the quiet ones; ``dirs``
(4, n) per crossing its armed direction, quiet direction and this step's scratch (near direction,
abeam), directions coded +1 facing, -1 trailing, 0 none; ``vals`` (2, n) armed along-track and
this step's scratch; ``fired`` (n, 3) the step's output rows (index, direction, on reversal).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

# meta_i
HAS_CENTRE, N_CAND, N_ARMED, N_QUIET = range(4)
# meta_f
CENTRE_E, CENTRE_N, RADIUS, REARM, LATERAL_TOL, MAX_HEADING, MARGIN = range(7)
# lists rows
CAND, ARMED, QUIET = range(3)
# dirs rows / vals rows
ARMED_DIR, QUIET_DIR, NEAR_DIR, NEAR_ABEAM = range(4)
ARMED_ALONG, NEAR_ALONG = range(2)
_V, _M, _IV, _IM = 'float64[::1]', 'float64[:, ::1]', 'int64[::1]', 'int64[:, ::1]'


class TriggerState:
    """The arrays of one `PassageTrigger` (see the module docstring)."""

    def __init__(self, en: np.ndarray, unit: np.ndarray, rearm_m: float, lateral_tolerance_m: float,
                 max_heading_error_rad: float, margin_m: float) -> None:
        n = len(en)
        self.frames = np.ascontiguousarray(np.hstack([np.reshape(en, (n, 2)), np.reshape(unit, (n, 2))]),
                                           dtype=np.float64)
        self.meta_i = np.zeros(4, np.int64)
        self.meta_f = np.array([0.0, 0.0, 0.0, rearm_m, lateral_tolerance_m, max_heading_error_rad, margin_m])
        self.lists = np.zeros((3, n), np.int64)
        self.dirs = np.zeros((4, n), np.int64)
        self.vals = np.zeros((2, n), np.float64)
        self.fired = np.zeros((max(n, 1), 3), np.int64)

    NAMES = ('frames', 'meta_i', 'meta_f', 'lists', 'dirs', 'vals', 'fired')

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The arguments of `step` before the per-step values (`NAMES`)."""
        return self.frames, self.meta_i, self.meta_f, self.lists, self.dirs, self.vals, self.fired

    def slots(self) -> list[tuple[object, str]]:
        """The same as (owner, attribute) for `tacho_kernel.pack`."""
        return [(self, name) for name in self.NAMES]


#: the heading gate widened with the heading sigma stops here (beyond it "along the route" means little)
MAX_WIDENED_HEADING_RAD = math.radians(80.0)


def gate_limits(lateral_tolerance_m: float, max_heading_error_rad: float, lateral_sigma_m: float,
                heading_sigma_rad: float) -> tuple[float, float]:
    """The abeam and heading gates of a passage, widened to 3 sigma of the position: (largest
    lateral offset [m], smallest |cos| of the angle between motion and through route)."""
    heading = min(max(max_heading_error_rad, 3.0 * heading_sigma_rad), MAX_WIDENED_HEADING_RAD)
    return max(lateral_tolerance_m, 3.0 * lateral_sigma_m), math.cos(heading)


_gate_limits = njit(cache=True)(gate_limits)


@njit(f'int64({_M}, {_IV}, {_V}, {_IM}, float64, float64, float64)', cache=True)
def near_candidates(frames, meta_i, meta_f, lists, east_m: float, north_m: float, reach_m: float) -> int:
    """The crossings that can be within `reach_m` of the antenna (`lists[CAND, :n]`, ascending; n
    returned): the set is rebuilt, with `MARGIN` to spare, when the antenna has moved so far from
    where it was built that a crossing outside it could be within reach (triangle inequality)."""
    if (meta_i[HAS_CENTRE] == 0
            or math.hypot(east_m - meta_f[CENTRE_E], north_m - meta_f[CENTRE_N]) + reach_m > meta_f[RADIUS]):
        meta_i[HAS_CENTRE] = 1
        meta_f[CENTRE_E], meta_f[CENTRE_N] = east_m, north_m
        radius = reach_m + meta_f[MARGIN]
        meta_f[RADIUS] = radius
        n = 0
        for i in range(frames.shape[0]):
            if math.hypot(frames[i, 0] - east_m, frames[i, 1] - north_m) <= radius:
                lists[CAND, n] = i
                n += 1
        meta_i[N_CAND] = n
    return meta_i[N_CAND]


@njit(cache=True)
def _remove(lists, meta_i, row: int, count: int, i: int) -> None:
    """Crossing `i` out of list `row` (its order kept)."""
    n = meta_i[count]
    j = 0
    for k in range(n):
        if lists[row, k] != i:
            lists[row, j] = lists[row, k]
            j += 1
    meta_i[count] = j


@njit(f'void({_IM}, {_IM}, {_IV}, int64, int64)', cache=True)
def mark_passed(lists, dirs, meta_i, i: int, direction: int) -> None:
    """Crossing `i` quiet for `direction` and no longer armed (a passage produced elsewhere)."""
    if dirs[QUIET_DIR, i] == 0:
        lists[QUIET, meta_i[N_QUIET]] = i
        meta_i[N_QUIET] += 1
    dirs[QUIET_DIR, i] = direction
    if dirs[ARMED_DIR, i] != 0:
        dirs[ARMED_DIR, i] = 0
        _remove(lists, meta_i, ARMED, N_ARMED, i)


@njit(f'int64({_M}, {_IV}, {_V}, {_IM}, {_IM}, {_M}, {_IM}, ' + ', '.join(['float64'] * 7) + ')', cache=True)
def step(frames, meta_i, meta_f, lists, dirs, vals, fired, east_m: float, north_m: float,
         motion_heading_rad: float, trigger_m: float, lateral_sigma_m: float, heading_sigma_rad: float,
         reversal_fire_m: float) -> int:
    """`PassageTrigger.step` on the arrays: returns how many rows of `fired` it wrote. The reach:
    the farthest a crossing can be from the antenna and still be armed or fire, `rearm_m` +
    `trigger_m` along its route and the sigma-widened lateral tolerance abeam (`gate_limits`; dead reckoning
    through a long tunnel on a curve can put the estimate tens of metres to the side; those
    crossings must stay candidates, to be fired and flagged rather than silently lost)."""
    reach = meta_f[REARM] + trigger_m
    tol, min_cos = _gate_limits(meta_f[LATERAL_TOL], meta_f[MAX_HEADING], lateral_sigma_m, heading_sigma_rad)
    n_cand = near_candidates(frames, meta_i, meta_f, lists, east_m, north_m, math.hypot(reach, tol))
    if n_cand == 0 and meta_i[N_ARMED] == 0 and meta_i[N_QUIET] == 0:
        return 0
    mx, my = math.sin(motion_heading_rad), math.cos(motion_heading_rad)
    for k in range(n_cand):
        i = lists[CAND, k]
        dx, dy = east_m - frames[i, 0], north_m - frames[i, 1]
        ux, uy = frames[i, 2], frames[i, 3]
        along = dx * ux + dy * uy              # facing; trailing: the other way (the same |along|)
        if abs(along) <= reach:
            cos_dir = ux * mx + uy * my
            dirs[NEAR_ABEAM, i] = abs(-dx * uy + dy * ux) <= tol and abs(cos_dir) >= min_cos
            if cos_dir >= 0:
                dirs[NEAR_DIR, i], vals[NEAR_ALONG, i] = 1, along
            else:
                dirs[NEAR_DIR, i], vals[NEAR_ALONG, i] = -1, -along
    j = 0
    for k in range(meta_i[N_QUIET]):            # out of reach, or its direction flipped: not quiet
        i = lists[QUIET, k]
        if dirs[NEAR_DIR, i] == 0 or dirs[NEAR_DIR, i] != dirs[QUIET_DIR, i]:
            dirs[QUIET_DIR, i] = 0
        else:
            lists[QUIET, j] = i
            j += 1
    meta_i[N_QUIET] = j
    n_fired = 0
    j = 0
    for k in range(meta_i[N_ARMED]):            # out of reach, or its direction flipped: disarmed
        i = lists[ARMED, k]
        direction = dirs[ARMED_DIR, i]
        if dirs[NEAR_DIR, i] == 0 or dirs[NEAR_DIR, i] != direction:
            dirs[ARMED_DIR, i] = 0
            if dirs[NEAR_DIR, i] != 0 and dirs[NEAR_ABEAM, i] != 0 and vals[ARMED_ALONG, i] >= reversal_fire_m:
                fired[n_fired, 0], fired[n_fired, 1], fired[n_fired, 2] = i, direction, 1
                n_fired += 1
        else:
            lists[ARMED, j] = i
            j += 1
    meta_i[N_ARMED] = j
    for k in range(n_cand):                     # ascending
        i = lists[CAND, k]
        direction = dirs[NEAR_DIR, i]
        if direction == 0 or dirs[QUIET_DIR, i] != 0:
            continue
        if vals[NEAR_ALONG, i] < trigger_m:
            if dirs[ARMED_DIR, i] == 0:
                lists[ARMED, meta_i[N_ARMED]] = i
                meta_i[N_ARMED] += 1
            dirs[ARMED_DIR, i], vals[ARMED_ALONG, i] = direction, vals[NEAR_ALONG, i]
        elif dirs[NEAR_ABEAM, i] != 0 and dirs[ARMED_DIR, i] == direction:
            mark_passed(lists, dirs, meta_i, i, direction)
            fired[n_fired, 0], fired[n_fired, 1], fired[n_fired, 2] = i, direction, 0
            n_fired += 1
    for k in range(n_cand):                     # the scratch cleared for the next step
        dirs[NEAR_DIR, lists[CAND, k]] = 0
    return n_fired
