"""GPS / tachometer position fusion: an extended Kalman filter driven by the odometer (thesis 5.2.1:
"the tachometer is used to record train speed and ensure optimal positioning of the ABA signals").

State ``x = [east_m, north_m, heading_rad, curvature_1pm, scale, bias_east_m, bias_north_m]`` in a
local plane (`geodesy`):

- ``heading`` is the coach's *forward* orientation (clockwise from north); an odometer increment
  ``dd`` (signed, + when the coach runs forward) moves the antenna by ``scale * dd`` along it,
  so running in reverse needs no special case;
- ``curvature`` (rad per metre of forward travel): a first-order Gauss-Markov process along the
  distance run (``curvature_length_m``): in an outage the prediction keeps a curve for a while,
  then relaxes to straight. Track that no fix or course has seen may curve up to the tightest
  curve of the line (``min_curve_radius_m``, 2 sigma): that heading noise is added over the
  unobserved distance, so in a tunnel on curves the heading and lateral sigma grow as the real
  error can (the trigger's sigma-widened gates then fire and flag the passage);
- ``scale`` = true distance / odometer distance: a wheel diameter that is off by 0.5 % is a
  scale of 1.005 that the GPS fixes estimate;
- ``bias``: the slowly varying part of the GPS error, a Gauss-Markov process in time
  (``fix_error_correlation_s``; a fix's covariance split into it and a white part,
  ``fix_white_fraction``), so correlated fixes are not averaged into a confident wrong position.

The prediction step is the odometer (a midpoint arc), its noise grows with distance run. A heading
error ``dpsi`` makes the predicted displacement longer than the true path by ``dpsi^2 / 2`` per
metre, always the same way: this second-order term is accumulated coherently (``slack``) into the
along-track variance until the next fix. GPS fixes update the position
with their own covariance (NavSatFix ENU ``position_covariance``), latency-corrected with the
odometer history (the fix refers to its own stamp); GPS velocity updates the heading (course) and
the scale (speed). Every update is gated by its Mahalanobis distance (chi-square).

Recovery (`fusion_recovery`; the gate must not lock a wrong state in): the odometer moves the state continuously, so
a run of rejected fixes means one of two things, told apart by how the run *starts*:

- a **step** (the first rejected fix's innovation differs from the previous accepted one's by
  more than ``step_gate_factor`` gate radii of the two fixes' white noise and of the
  dead-reckoning error grown since): the GPS jumped (multipath) while the odometer did not. The
  filter keeps running on the odometer and rejects every fix its covariance (growing with the
  distance run) rules out; a persistent offset is taken once that covariance can no longer rule
  it out (the gate accepts it), or re-initialised after ``max_gps_jump_s``; fixes that agree with
  dead reckoning again are accepted at once;
- a **creep** (the innovation grows across the gate): the state drifted off; after
  ``max_consecutive_rejects`` fixes the position is re-initialised from the latest fix.

A run of ``course_reset_count`` rejected GPS courses re-initialises the heading from the course
(curvature prior widened) and re-derives the position from the state of the latest accepted
course, or takes the latest fix if that disagrees. `trusted` is False while a run of rejections
lasts and until ``trust_after_fixes`` fixes confirm a re-initialised state, or a fix the gate
passed only because the state was that uncertain (the first after an outage).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.stats import chi2

from . import fusion_kernel, fusion_update_kernel
from . import tacho_kernel as tk
from .fusion_config import DEFAULT_FUSION_CONFIG, FusionConfig
from .fusion_kernel import BE, BN, E, N, NS, PSI, SCALE
from .fusion_kernel import sigma_along_m as _sigma_along_m
from .fusion_recovery import RecoveryState, beyond_own_gate, is_step, reset_heading, reset_position
from .geodesy import en_heading_rad, wrap_angle
from .odometer_history import OdometerHistory


@dataclass
class FilterStats:
    fixes_accepted: int = 0
    fixes_rejected: int = 0
    fixes_ignored: int = 0          # no fix / NaN
    courses_accepted: int = 0
    courses_rejected: int = 0
    resets: int = 0                 # position re-initialised from GPS
    heading_resets: int = 0         # heading re-initialised from the GPS course
    jumps: int = 0                  # runs of rejected fixes that started as a step (GPS jump)
    out_of_order_odometer: int = 0


class _Slot:
    """A scalar of the filter kept in one of its arrays (``_s`` floats, ``_si`` integers: where
    `tacho_kernel` updates it); with `has` the index of its "is set" flag (unset: None)."""

    def __init__(self, array: str, index: int, doc: str, has: int | None = None) -> None:
        self.array, self.index, self.has, self.__doc__ = array, index, has, doc

    def __get__(self, f: PositionFilter | None, owner: type | None = None) -> Any:
        if f is None:
            return self
        a = getattr(f, self.array)
        return a.item(self.index) if self.has is None or a.item(self.has) else None

    def __set__(self, f: PositionFilter, value: Any) -> None:
        a = getattr(f, self.array)
        if self.has is None:
            a[self.index] = value
        else:
            a[self.index], a[self.has] = (0, 0) if value is None else (value, 1)


class PositionFilter:
    """The EKF above; feed `odometer`, `fix` and `velocity` in (roughly) stamp order."""

    def __init__(self, config: FusionConfig = DEFAULT_FUSION_CONFIG) -> None:
        self.config = config
        self.x = np.zeros(NS)
        self.P = np.eye(NS)
        self.initialized = False
        self.history = OdometerHistory(config.history_size)
        self.stats = FilterStats()
        self.source: str | None = None        # 'tacho' | 'gps': what drives the odometer
        self.last_fix_ns: int | None = None   # stamp of the latest accepted fix
        # the odometer's scalars in arrays (`tacho_kernel` updates them; the properties below read
        # them): last raw reading, cumulative odometer, the reading the state refers to, slack,
        # distance unobserved; the running direction and the state's stamp
        self._s = np.zeros(7)
        self._si = np.array([1, 0, 0], dtype=np.int64)
        self._k = np.zeros(8)
        self._k[[tk.K_CURVATURE_LENGTH, tk.K_ODO_NOISE, tk.K_GPS_ODO_NOISE, tk.K_LATERAL_NOISE, tk.K_HEADING_VAR,
                 tk.K_UNSEEN_SCALE, tk.K_CURVATURE_SIGMA, tk.K_SCALE_NOISE]] = [
            config.curvature_length_m, config.odometer_noise_m_per_sqrt_m, config.gps_odometer_noise_m_per_sqrt_m,
            config.lateral_noise_m_per_sqrt_m, config.heading_noise_rad_per_sqrt_m ** 2,
            2.0 * (0.5 / config.min_curve_radius_m) ** 2 * config.curvature_length_m,
            config.curvature_sigma_per_m, config.scale_noise_per_sqrt_m]
        self._anchor: tuple[int, float, float, float] | None = None  # (t, e, n, odo) for heading init
        self._pending_course: tuple[int, float, float] | None = None  # (t, course, speed) before init
        self.recovery = RecoveryState(since_reset=config.trust_after_fixes)   # `fusion_recovery`'s memory
        self.bias_ns = 0                      # stamp the GPS bias estimate refers to
        self.gate2 = chi2.ppf(config.gate_probability, 2)   # chi-square gate of a 2-D update (a fix)
        self._gate1 = chi2.ppf(config.gate_probability, 1)
        self._wide_gate2 = config.step_gate_factor ** 2 * self.gate2   # a fix beyond it re-initialises in effect
        self._correlated = config.fix_error_correlation_s != 0          # the fixes' error has a bias part
        self._min_fix_var = config.min_fix_sigma_m ** 2
        self._speed_var_m2ps2 = config.course_sigma_mps ** 2         # of a GPS speed

    # ---- inputs -------------------------------------------------------------------------------
    def odometer(self, t_ns: int, distance_m: float, direction: int = 0,
                 speed_mps: float | None = None, source: str = 'tacho') -> None:
        """A tachometer reading: cumulative distance (signed), direction (+1, -1, 0 unknown) and
        speed. A known direction overrides the sign of the distance increment (a tacho that counts
        distance unsigned still runs the filter backwards); the speed, signed the same way,
        extrapolates the odometer after the latest pulse edge (0 at stand-still).

        ``source='gps'``: distance integrated from GPS speed while the tachometer is silent; it is
        not scaled by the odometer scale and has its own, larger noise. A change of source starts
        a new baseline (no jump). Compiled: `tacho_kernel.odometer`."""
        self.use_source(source)
        history = self.history
        code = tk.odometer(self.x, self.P, *history.kernel_arrays(), self._s, self._si, self._k, int(t_ns),
                           float(distance_m), int(direction), math.nan if speed_mps is None else float(speed_mps),
                           source != 'gps', self.initialized)
        if code & tk.OUT_OF_ORDER:
            self.stats.out_of_order_odometer += 1

    def use_source(self, source: str) -> None:
        """What drives the odometer from now on; a change starts a new baseline (no jump)."""
        if source != self.source:
            self.source = source
            self._s[tk.S_HAS_RAW] = 0.0

    def kernel_slots(self) -> list[tuple[object, str]]:
        """The arrays `tacho_kernel.step` runs an odometer reading on besides `x` and `P` (which a
        reset may replace), as (owner, attribute) for `tacho_kernel.pack`: the history's, the
        scalars, the constants."""
        return [*self.history.kernel_slots(), (self, '_s'), (self, '_si'), (self, '_k')]

    def fix(self, t_ns: int, east_m: float, north_m: float, cov_en: np.ndarray | None) -> str:
        """A GPS fix in the local plane with its 2x2 (east, north) covariance [m^2] (None: unknown).
        Returns 'initialized', 'accepted', 'rejected', 'reset' or 'waiting' (heading not yet known)."""
        z = np.array([east_m, north_m], dtype=float)
        R = self._fix_covariance(cov_en)
        if not (math.isfinite(east_m) and math.isfinite(north_m)):
            self.stats.fixes_ignored += 1
            return 'ignored'
        if not self.initialized:
            return self._try_initialize(t_ns, z, R)
        t_ns, recovery = int(t_ns), self.recovery
        recovery.last_fix = (t_ns, z, R)
        y, H, R_white = np.empty(2), np.empty((2, NS)), np.empty((2, 2))
        cfg = self.config
        d2 = fusion_update_kernel.fix_update(
            self.x, self.P, z, R, self._correlated, self._bias_decay(t_ns), cfg.fix_white_fraction,
            self.lag_m(t_ns), self.distance_scale, self.source != 'gps', self.gate2, y, H, R_white)
        if d2 < 0:
            recovery.last_innovation = (y, R_white, self.P.copy())
            self.slack_m = self.unobserved_m = 0.0
            self.stats.fixes_accepted += 1
            recovery.consecutive_rejects = 0
            # a fix accepted only because the state was that uncertain (the first after an outage)
            # re-initialises in effect: heading and curvature are confirmed by the fixes after it
            recovery.since_reset = 0 if beyond_own_gate(y, R, self._wide_gate2) else recovery.since_reset + 1
            self.last_fix_ns = t_ns
            return 'accepted'
        self.stats.fixes_rejected += 1
        if recovery.consecutive_rejects == 0:
            recovery.streak_start_ns = t_ns
            recovery.streak_step = is_step(self, y, H, R_white, d2)
            self.stats.jumps += recovery.streak_step
        recovery.consecutive_rejects += 1
        if recovery.streak_step:
            due = (t_ns - recovery.streak_start_ns) * 1e-9 >= cfg.max_gps_jump_s
        else:
            due = recovery.consecutive_rejects >= cfg.max_consecutive_rejects
        if due:
            reset_position(self, t_ns, z, R)
            return 'reset'
        return 'rejected'

    def velocity(self, t_ns: int, v_east_mps: float, v_north_mps: float) -> str:
        """GPS velocity (ENU): course updates the heading, speed the odometer scale."""
        speed = math.hypot(v_east_mps, v_north_mps)
        if not self.initialized:
            if speed >= self.config.min_course_speed_mps:
                self._pending_course = (int(t_ns), en_heading_rad(v_east_mps, v_north_mps), speed)
            return 'waiting'
        if speed < self.config.min_course_speed_mps or not math.isfinite(speed):
            return 'ignored'
        cfg = self.config
        sigma = cfg.course_sigma_mps / speed
        course = en_heading_rad(v_east_mps, v_north_mps)
        turn = self.distance_scale * self.lag_m(t_ns)     # heading at the course's stamp: back along a curve
        rate = abs(self.history.rate_mps(t_ns)) if cfg.use_gps_speed and self.source != 'gps' else 0.0
        x_agreed, P_agreed = np.empty(NS), np.empty((NS, NS))
        ok = fusion_update_kernel.velocity_update(
            self.x, self.P, course, sigma ** 2, turn, self.motion_sign < 0, self._gate1,
            rate if rate > cfg.min_course_speed_mps else 0.0, speed, self._speed_var_m2ps2, x_agreed, P_agreed)
        recovery = self.recovery
        if ok:
            recovery.course_agreed = (int(t_ns), x_agreed, P_agreed, self.odometer_m, self.bias_ns)
            recovery.course_rejects = 0
            self.unobserved_m = 0.0
            self.stats.courses_accepted += 1
            return 'accepted'
        if recovery.course_rejects == 0:
            recovery.first_course_reject_ns = int(t_ns)
        recovery.course_rejects += 1
        if recovery.course_rejects >= cfg.course_reset_count:
            reset_heading(self, t_ns, course, sigma)
            return 'reset'
        self.stats.courses_rejected += 1
        return 'rejected'

    def along_track(self, heading_rad: float, along_m: float, sigma_m: float, point_en: np.ndarray) -> bool:
        """A landmark (a crossing whose impact was found): the antenna is `along_m` past `point_en`
        along `heading_rad` now, abeam within `landmark_lateral_sigma_m`. Gated like every update."""
        if not self.initialized or not self.trusted:
            return False
        u = np.array([math.sin(heading_rad), math.cos(heading_rad)])
        H = np.zeros((2, NS))
        H[0, E], H[0, N] = u
        H[1, E], H[1, N] = -u[1], u[0]
        d = self.x[:2] - np.asarray(point_en, float)
        y, R = np.array([along_m - d @ u, -d @ H[1, :2]]), np.diag([sigma_m, self.config.landmark_lateral_sigma_m])
        ok = self._update(y, H, R ** 2, self.gate2) is None
        if ok:
            self.slack_m = 0.0
        return ok

    def restart_from(self, x: np.ndarray, P: np.ndarray, source: str | None) -> None:
        """Set the state to `x`, `P` (a scratch filter run along a re-traced track, `retrace`),
        nothing unobserved since."""
        self.x, self.P, self.source = x.copy(), P.copy(), source
        self.initialized = True
        self.slack_m = self.unobserved_m = 0.0
        self.recovery.course_agreed = None

    def dead_reckon(self, dd: float) -> None:
        """The odometer prediction alone over `dd` odometer metres (negative: back along the track)."""
        self._predict(dd)

    # ---- the odometer's scalars (`tacho_kernel`'s arrays) -------------------------------------
    motion_sign = _Slot('_si', tk.I_SIGN, '+1 coach running forward, -1 in reverse.')
    state_ns = _Slot('_si', tk.I_STATE_NS, 'Stamp the state refers to.', tk.I_HAS_STATE_NS)
    slack_m = _Slot('_s', tk.S_SLACK, 'Coherent along-track error bound since the last fix.')
    unobserved_m = _Slot('_s', tk.S_UNOBSERVED, 'Distance run since the last accepted fix or course.')
    _odo_m = _Slot('_s', tk.S_ODO, 'Signed cumulative odometer.')
    _d_state = _Slot('_s', tk.S_D_STATE, 'Odometer reading the state refers to.', tk.S_HAS_D_STATE)

    # ---- outputs ------------------------------------------------------------------------------
    @property
    def position_en(self) -> np.ndarray:
        return self.x[:2].copy()

    @property
    def heading_rad(self) -> float:
        """Coach forward orientation."""
        return float(self.x[PSI])

    @property
    def motion_heading_rad(self) -> float:
        """Heading of the running direction (the coach's orientation, flipped when reversing)."""
        return wrap_angle(self.x.item(PSI) + (0.0 if self.motion_sign > 0 else math.pi))

    @property
    def trusted(self) -> bool:
        """Initialised, GPS not currently contradicting the state (fixes or courses), and any
        re-initialisation confirmed by `trust_after_fixes` accepted fixes."""
        return (self.initialized and self.recovery.consecutive_rejects == 0 and self.recovery.course_rejects < 2
                and self.recovery.since_reset >= self.config.trust_after_fixes)

    @property
    def scale(self) -> float:
        return float(self.x[SCALE])

    @property
    def distance_scale(self) -> float:
        """True distance per odometer metre: the scale for the tachometer, 1 for GPS speed."""
        return 1.0 if self.source == 'gps' else float(self.x[SCALE])

    @property
    def odometer_m(self) -> float:
        """The odometer reading the state refers to."""
        return float(self._odo_m if self._d_state is None else self._d_state)

    @property
    def heading_sigma_rad(self) -> float:
        """1-sigma uncertainty of the heading."""
        return math.sqrt(max(float(self.P[PSI, PSI]), 0.0))

    def sigma_along_m(self, heading_rad: float, P: np.ndarray | None = None) -> float:
        """1-sigma position uncertainty along a heading (of this state, or of a saved `P`)."""
        item = (self.P if P is None else P).item     # Python floats: no NumPy scalar arithmetic
        return _sigma_along_m(item(0, 0), item(0, 1), item(1, 1), heading_rad)

    def sigmas_along_left_m(self, heading_rad: float) -> tuple[float, float]:
        """`sigma_along_m` along a heading and across it (heading + 90 deg), in one call."""
        item = self.P.item
        ee, en, nn = item(0, 0), item(0, 1), item(1, 1)
        return _sigma_along_m(ee, en, nn, heading_rad), _sigma_along_m(ee, en, nn, heading_rad + 0.5 * math.pi)

    def outage_s(self, now_ns: int | None = None) -> float:
        """Time since the latest accepted fix (stream time), inf before the first."""
        if self.last_fix_ns is None:
            return math.inf
        now = now_ns if now_ns is not None else (self.history.latest[0] if len(self.history) else self.last_fix_ns)
        return max(0.0, (now - self.last_fix_ns) * 1e-9)

    # ---- internals ----------------------------------------------------------------------------
    def _fix_covariance(self, cov_en: np.ndarray | None) -> np.ndarray:
        """The fix covariance symmetrised, its smaller eigenvalue raised to `min_fix_sigma_m`^2
        (the 2x2 eigenvalue in closed form: LAPACK's call overhead is most of its cost here)."""
        (a, b), (c, d) = ((math.nan,) * 2,) * 2 if cov_en is None else np.asarray(cov_en, dtype=float).tolist()
        if not math.isfinite(a + b + c + d) or a + d <= 0:
            return np.eye(2) * self.config.default_fix_sigma_m ** 2
        off = 0.5 * (b + c)
        raise_by = max(0.0, self._min_fix_var - (0.5 * (a + d) - math.hypot(0.5 * (a - d), off)))
        return np.array((a + raise_by, off, off, d + raise_by)).reshape(2, 2)

    def fix_model(self, t_ns: int) -> tuple[np.ndarray, np.ndarray]:
        """A fix taken at `t_ns` as the state predicts it (antenna back along the odometer lag,
        plus the GPS bias) and its measurement matrix (`fusion_update_kernel.fix_model`)."""
        h, H = np.empty(2), np.empty((2, NS))
        fusion_update_kernel.fix_model(self.x, self.lag_m(t_ns), self.distance_scale, self.source != 'gps', h, H)
        return h, H

    def lag_m(self, t_ns: int) -> float:
        """Odometer distance run from `t_ns` to the state's reading (latency of a measurement)."""
        if len(self.history) == 0 or self._d_state is None:
            return 0.0
        return self._d_state - self.history.distance_at_one(int(t_ns))

    def _try_initialize(self, t_ns: int, z: np.ndarray, R: np.ndarray) -> str:
        cfg = self.config
        odo = self.history.distance_at_one(int(t_ns)) if len(self.history) else 0.0
        heading = None
        course = self._pending_course
        if course is not None and abs(course[0] - t_ns) < 2_000_000_000:
            heading = course[1], cfg.course_sigma_mps / course[2]
        elif self._anchor is not None:
            _, e0, n0, odo0 = self._anchor
            base = math.hypot(z[0] - e0, z[1] - n0)
            if base >= cfg.init_baseline_m:
                sigma = 2.0 * math.sqrt(np.trace(R)) / base
                heading = en_heading_rad(z[0] - e0, z[1] - n0), sigma
        if heading is None:
            if self._anchor is None:
                self._anchor = (int(t_ns), float(z[0]), float(z[1]), odo)
            return 'waiting'
        moving_back = self.motion_sign < 0
        self.x = np.zeros(NS)
        self.x[PSI] = wrap_angle(heading[0] + (math.pi if moving_back else 0.0))
        self.x[SCALE] = 1.0
        self.P = np.diag([0.0, 0.0, heading[1] ** 2, cfg.curvature_sigma_per_m ** 2,
                          cfg.initial_scale_sigma ** 2, 0.0, 0.0])
        self.set_position(z, R)
        self.bias_ns = int(t_ns)
        self.initialized = True
        self._d_state = odo
        self.state_ns = int(t_ns)
        self.last_fix_ns = int(t_ns)
        self.stats.fixes_accepted += 1
        # catch up with odometer readings newer than the fix
        if len(self.history) and self.history.latest[1] != odo:
            self._predict(self.history.latest[1] - odo)
            self._d_state = self.history.latest[1]
            self.state_ns = self.history.latest[0]
        return 'initialized'

    def _split(self, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A fix covariance as (white part, correlated part) (`fusion_update_kernel.split`)."""
        R_white, R_bias = np.empty((2, 2)), np.empty((2, 2))
        fusion_update_kernel.split(R, self._correlated, self.config.fix_white_fraction, R_white, R_bias)
        return R_white, R_bias

    def set_position(self, z: np.ndarray, R: np.ndarray) -> None:
        """Position := a fix (error = bias + white), bias estimate 0; other correlations dropped."""
        _, R_bias = self._split(R)
        pos, bias = slice(E, N + 1), slice(BE, BN + 1)
        self.x[pos] = z
        self.x[bias] = 0.0
        for sl in (pos, bias):
            self.P[sl, :] = 0.0
            self.P[:, sl] = 0.0
        self.P[pos, pos] = R
        self.P[bias, bias] = R_bias
        self.P[pos, bias] = self.P[bias, pos] = -R_bias

    def _bias_decay(self, t_ns: int) -> float:
        """The Gauss-Markov factor of the GPS bias from the previous fix to this one (the bias
        stamp moved on)."""
        tau = self.config.fix_error_correlation_s
        dt = max(0.0, (t_ns - self.bias_ns) * 1e-9)
        self.bias_ns = max(self.bias_ns, t_ns)
        return math.exp(-dt / tau) if tau else 1.0

    def _predict(self, dd: float) -> None:
        """The odometer step (`tacho_kernel.dead_reckon`: `fusion_kernel.predict`'s midpoint arc,
        its noise, the slack, the heading noise of unseen curves)."""
        tk.dead_reckon(self.x, self.P, self._s, self._k, float(dd), self.source != 'gps')

    def _update(self, y: np.ndarray, H: np.ndarray, R: np.ndarray, gate2: float,
                gate_R: np.ndarray | None = None) -> float | None:
        """Gated Kalman update (`fusion_kernel.update`, Joseph form): None when applied, else the
        rejected Mahalanobis distance^2. The arrays are C-contiguous float64 (the kernel's
        signature: any other is a TypeError, never a silent conversion)."""
        d2 = fusion_kernel.update(self.x, self.P, y, H, R, R if gate_R is None else gate_R, float(gate2))
        return None if d2 < 0 else d2
