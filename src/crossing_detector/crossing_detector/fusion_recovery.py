"""Recovery of the GPS / tachometer position filter from a wrong state (`fusion.PositionFilter`,
whose docstring describes it, thesis 5.2.1): telling a GPS step from a drift, re-initialising the
position from a fix, resetting the heading from the GPS course with the position re-derived, and
noticing a fix that re-initialises in effect. Functions of the filter `f`, working on its public
state and on its `RecoveryState` (the counters and the saved fixes, courses and innovations)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .fusion_kernel import KAPPA, PSI
from .geodesy import wrap_angle

if TYPE_CHECKING:
    from .fusion import PositionFilter


@dataclass
class RecoveryState:
    """What the recovery remembers between GPS measurements (`PositionFilter.recovery`)."""
    since_reset: int                        # accepted fixes since the last re-initialisation
    consecutive_rejects: int = 0            # fixes rejected in a row
    streak_step: bool = False               # the current run of rejected fixes started as a step
    streak_start_ns: int = 0
    course_rejects: int = 0                 # GPS courses rejected in a row
    first_course_reject_ns: int = 0         # stamp of the first course of the current rejected run
    course_agreed: tuple | None = None      # (t, x, P, odometer, bias stamp) at the latest accepted course
    last_fix: tuple[int, np.ndarray, np.ndarray] | None = None   # (t, z, R) of the latest fix
    last_innovation: tuple[np.ndarray, ...] | None = None        # (y, R_white, P) of the latest accepted fix


def beyond_own_gate(y: np.ndarray, R: np.ndarray, gate2: float) -> bool:
    """Is innovation `y` beyond the chi-square `gate2` of a 2x2 covariance `R` (closed form)?"""
    ((a, b), (_, d)), (y0, y1) = R.tolist(), y.tolist()
    d2 = (d * y0 * y0 - 2.0 * b * y0 * y1 + a * y1 * y1) / (a * d - b * b)
    return d2 > gate2


def is_step(f: PositionFilter, y: np.ndarray, H: np.ndarray, R_white: np.ndarray, d2: float) -> bool:
    """Does this first rejected fix start a step (a GPS jump)? Its innovation moved from the
    previous accepted fix's by more than `step_gate_factor` gate radii of the two fixes' white
    noise plus the dead-reckoning error grown since (after an outage a drifted state is no
    GPS step), or it lies that far beyond the gate itself."""
    gate = f.config.step_gate_factor ** 2 * f.gate2
    if f.recovery.last_innovation is None:
        return d2 > gate
    y0, R0, P0 = f.recovery.last_innovation
    dy = y - y0
    w, v = np.linalg.eigh(H @ (f.P - P0) @ H.T)          # growth (its positive part)
    S = R_white + R0 + (v * np.maximum(w, 0.0)) @ v.T
    return float(dy @ np.linalg.solve(S, dy)) > gate


def reset_position(f: PositionFilter, t_ns: int, z: np.ndarray, R: np.ndarray) -> None:
    """Position := the fix `z` taken at `t_ns`, carried to the state along the odometer."""
    k, lag = f.distance_scale, f.lag_m(t_ns)
    f.set_position(z + k * lag * np.array([math.sin(f.x[PSI]), math.cos(f.x[PSI])]), R)
    f.stats.resets += 1
    f.recovery.consecutive_rejects = 0
    f.recovery.last_innovation = f.recovery.course_agreed = None
    f.recovery.since_reset = 0
    f.slack_m = f.unobserved_m = 0.0
    f.last_fix_ns = int(t_ns)


def reset_heading(f: PositionFilter, t_ns: int, course_rad: float, sigma_rad: float) -> None:
    """Heading := a GPS course (of the running direction); curvature prior widened; the position
    the wrong heading carried off re-derived (`_rederive`: what it knew before the step is kept,
    not replaced by one fix's correlated error), else re-initialised from the latest fix."""
    cfg = f.config
    heading = wrap_angle(course_rad + (0.0 if f.motion_sign > 0 else math.pi))
    f.stats.heading_resets += 1
    f.recovery.course_rejects = 0
    f.recovery.since_reset = 0
    if _rederive(f):
        return
    f.x[PSI] = heading
    f.x[KAPPA] = 0.0
    for i in (PSI, KAPPA):
        f.P[i, :] = 0.0
        f.P[:, i] = 0.0
    f.P[PSI, PSI] = sigma_rad ** 2
    f.P[KAPPA, KAPPA] = 1.0 / cfg.min_curve_radius_m ** 2
    if f.recovery.last_fix is not None and abs(int(t_ns) - f.recovery.last_fix[0]) < 2_000_000_000:
        reset_position(f, *f.recovery.last_fix)


def _rederive(f: PositionFilter) -> bool:
    """The state of the latest accepted course run along the odometer to now (curvature variance
    at least 1/`min_curve_radius_m`^2): taken (True) if that course came within 2 s before the
    rejected run and the latest fix passes its gate, else the state is left (False)."""
    cfg, agreed, fix = f.config, f.recovery.course_agreed, f.recovery.last_fix
    if agreed is None or fix is None or f.recovery.first_course_reject_ns - agreed[0] > 2_000_000_000:
        return False
    _, x0, P0, odo0, bias_ns = agreed
    saved = f.x, f.P, f.slack_m, f.unobserved_m
    f.x, f.P = x0.copy(), P0.copy()
    f.P[KAPPA, KAPPA] += max(0.0, 1.0 / cfg.min_curve_radius_m ** 2 - float(P0[KAPPA, KAPPA]))
    f.slack_m = f.unobserved_m = 0.0
    f.dead_reckon(f.odometer_m - odo0)
    h, H = f.fix_model(fix[0])
    y = fix[1] - h
    if float(y @ np.linalg.solve(H @ f.P @ H.T + fix[2], y)) > f.gate2:
        f.x, f.P, f.slack_m, f.unobserved_m = saved
        return False
    f.bias_ns = bias_ns
    f.recovery.last_innovation = None
    return True
