"""Recovery of the GPS / tachometer position filter from a wrong state (`fusion.PositionFilter`,
whose docstring describes it, thesis 5.2.1): telling a GPS step from a drift, re-initialising the
position from a fix, resetting the heading from the GPS course with the position re-derived, and
noticing a fix that re-initialises in effect. A mixin: its methods work on the filter's state."""
from __future__ import annotations

import math

import numpy as np

from .fusion_kernel import KAPPA, PSI
from .geodesy import wrap_angle


class FilterRecovery:
    """The recovery methods of `fusion.PositionFilter` (state, covariance and counters are its)."""

    def _beyond_own_gate(self, y: np.ndarray, R: np.ndarray) -> bool:
        """Is innovation `y` beyond `step_gate_factor` gate radii of the fix's own 2x2 covariance `R`?"""
        ((a, b), (_, d)), (y0, y1) = R.tolist(), y.tolist()
        d2 = (d * y0 * y0 - 2.0 * b * y0 * y1 + a * y1 * y1) / (a * d - b * b)
        return d2 > self.config.step_gate_factor ** 2 * self._gate2

    def _is_step(self, y: np.ndarray, H: np.ndarray, R_white: np.ndarray, d2: float) -> bool:
        """Does this first rejected fix start a step (a GPS jump)? Its innovation moved from the
        previous accepted fix's by more than `step_gate_factor` gate radii of the two fixes' white
        noise plus the dead-reckoning error grown since (after an outage a drifted state is no
        GPS step), or it lies that far beyond the gate itself."""
        gate = self.config.step_gate_factor ** 2 * self._gate2
        if self._last_innovation is None:
            return d2 > gate
        y0, R0, P0 = self._last_innovation
        dy = y - y0
        w, v = np.linalg.eigh(H @ (self.P - P0) @ H.T)          # growth (its positive part)
        S = R_white + R0 + (v * np.maximum(w, 0.0)) @ v.T
        return float(dy @ np.linalg.solve(S, dy)) > gate

    def _reset_position(self, t_ns: int, z: np.ndarray, R: np.ndarray) -> None:
        """Position := the fix `z` taken at `t_ns`, carried to the state along the odometer."""
        k, lag = self.distance_scale, self._lag_m(t_ns)
        self._set_position(z + k * lag * np.array([math.sin(self.x[PSI]), math.cos(self.x[PSI])]), R)
        self.stats.resets += 1
        self._consecutive_rejects = 0
        self._last_innovation = self._course_agreed = None
        self._since_reset = 0
        self._slack_m = self._unobserved_m = 0.0
        self.last_fix_ns = int(t_ns)

    def _reset_heading(self, t_ns: int, course_rad: float, sigma_rad: float) -> None:
        """Heading := a GPS course (of the running direction); curvature prior widened; the position
        the wrong heading carried off re-derived (`_rederive`: what it knew before the step is kept,
        not replaced by one fix's correlated error), else re-initialised from the latest fix."""
        cfg = self.config
        heading = wrap_angle(course_rad + (0.0 if self.motion_sign > 0 else math.pi))
        self.stats.heading_resets += 1
        self._course_rejects = 0
        self._since_reset = 0
        if self._rederive():
            return
        self.x[PSI] = heading
        self.x[KAPPA] = 0.0
        for i in (PSI, KAPPA):
            self.P[i, :] = 0.0
            self.P[:, i] = 0.0
        self.P[PSI, PSI] = sigma_rad ** 2
        self.P[KAPPA, KAPPA] = 1.0 / cfg.min_curve_radius_m ** 2
        if self._last_fix is not None and abs(int(t_ns) - self._last_fix[0]) < 2_000_000_000:
            self._reset_position(*self._last_fix)

    def _rederive(self) -> bool:
        """The state of the latest accepted course run along the odometer to now (curvature variance
        at least 1/`min_curve_radius_m`^2): taken (True) if that course came within 2 s before the
        rejected run and the latest fix passes its gate, else the state is left (False)."""
        cfg, agreed, fix = self.config, self._course_agreed, self._last_fix
        if agreed is None or fix is None or self._first_course_reject_ns - agreed[0] > 2_000_000_000:
            return False
        _, x0, P0, odo0, bias_ns = agreed
        saved = self.x, self.P, self._slack_m, self._unobserved_m
        self.x, self.P = x0.copy(), P0.copy()
        self.P[KAPPA, KAPPA] += max(0.0, 1.0 / cfg.min_curve_radius_m ** 2 - float(P0[KAPPA, KAPPA]))
        self._slack_m = self._unobserved_m = 0.0
        self._predict(self.odometer_m - odo0)
        h, H = self._fix_model(fix[0])
        y = fix[1] - h
        if float(y @ np.linalg.solve(H @ self.P @ H.T + fix[2], y)) > self._gate2:
            self.x, self.P, self._slack_m, self._unobserved_m = saved
            return False
        self._bias_ns = bias_ns
        self._last_innovation = None
        return True
