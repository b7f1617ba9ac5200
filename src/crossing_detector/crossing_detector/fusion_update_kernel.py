"""The position filter's GPS updates, compiled (numba): a fix (bias decay, measurement model,
innovation, gate, update) and a velocity (course, then speed) each in one call, the equations of
`fusion.PositionFilter`'s docstring (thesis 5.2.1). `fix_model` and `split` are the filter's one
copy of the fix's measurement model and of its covariance split, also what the recovery
(`fusion_recovery`) uses through `PositionFilter.fix_model` / `_split`.

A GPS update in NumPy was ~20 small array operations (~20 us); one call here is ~1 us plus its
dispatch. Same arithmetic in the same order as the NumPy expressions it replaces (no fastmath),
so the results are the same to the bit. Eager signatures with ``cache=True``, as `fusion_kernel`
(compiled when imported, once per machine; `tools/setup.sh` imports it).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .fusion_kernel import BE, BN, E, KAPPA, N, NS, PSI, SCALE, _wrap, decay_bias, update

_VEC, _MAT = 'float64[::1]', 'float64[:, ::1]'


@njit(f'void({_MAT}, boolean, float64, {_MAT}, {_MAT})', cache=True)
def split(R: np.ndarray, correlated: bool, white_fraction: float, R_white: np.ndarray, R_bias: np.ndarray) -> None:
    """A fix covariance `R` as its white part and its correlated (bias) part, written into
    `R_white`, `R_bias`: `white_fraction` and the rest of it, all white when not `correlated`."""
    for i in range(2):
        for j in range(2):
            if correlated:
                R_white[i, j] = white_fraction * R[i, j]
                R_bias[i, j] = (1.0 - white_fraction) * R[i, j]
            else:
                R_white[i, j] = R[i, j]
                R_bias[i, j] = 0.0


@njit(f'void({_VEC}, float64, float64, boolean, {_VEC}, {_MAT})', cache=True)
def fix_model(x: np.ndarray, lag_m: float, k: float, scaled: bool, h: np.ndarray, H: np.ndarray) -> None:
    """A fix as state `x` predicts it, written into `h` (east, north), and its measurement matrix
    into `H` (2 x NS): the antenna `k * lag_m` back along the heading (`k` true metres per odometer
    metre), plus the GPS bias; `scaled`: the lag is tachometer distance (depends on the scale)."""
    s, c = math.sin(x[PSI]), math.cos(x[PSI])
    h[0] = x[E] - k * lag_m * s + x[BE]
    h[1] = x[N] - k * lag_m * c + x[BN]
    H[:, :] = 0.0
    H[0, E] = H[1, N] = H[0, BE] = H[1, BN] = 1.0
    H[0, PSI], H[1, PSI] = -k * lag_m * c, k * lag_m * s
    if scaled:
        H[0, SCALE], H[1, SCALE] = -lag_m * s, -lag_m * c


@njit(f'float64({_VEC}, {_MAT}, {_VEC}, {_MAT}, boolean, float64, float64, float64, float64, boolean, float64, '
      f'{_VEC}, {_MAT}, {_MAT})', cache=True)
def fix_update(x: np.ndarray, P: np.ndarray, z: np.ndarray, R: np.ndarray, correlated: bool, decay: float,
               white_fraction: float, lag_m: float, k: float, scaled: bool, gate2: float,
               y: np.ndarray, H: np.ndarray, R_white: np.ndarray) -> float:
    """A GPS fix `z` with covariance `R` on `x`, `P` in place: the bias decayed by `decay` (its
    Gauss-Markov step since the previous fix, when `correlated`), the fix predicted (`fix_model`
    with `lag_m`, `k`, `scaled`), the update with the white part of `R` gated on `R` itself against
    `gate2` (`fusion_kernel.update`). Writes the innovation `y`, measurement matrix `H` and white
    part `R_white` (what the recovery keeps); returns -1 when applied, else the rejected
    Mahalanobis distance^2 (the bias decay stays applied)."""
    R_bias = np.empty((2, 2))
    split(R, correlated, white_fraction, R_white, R_bias)
    if correlated:
        decay_bias(x, P, decay, R_bias)
    h = np.empty(2)
    fix_model(x, lag_m, k, scaled, h, H)
    y[0], y[1] = z[0] - h[0], z[1] - h[1]
    return update(x, P, y, H, R_white, R, gate2)


@njit(f'boolean({_VEC}, {_MAT}, float64, float64, float64, boolean, float64, float64, float64, float64, '
      f'{_VEC}, {_MAT})', cache=True)
def velocity_update(x: np.ndarray, P: np.ndarray, course_rad: float, course_var_rad2: float, turn_m: float,
                    reversing: bool, gate1: float, rate_mps: float, speed_mps: float, speed_var_m2ps2: float,
                    x_agreed: np.ndarray, P_agreed: np.ndarray) -> bool:
    """A GPS velocity on `x`, `P` in place: its course (variance `course_var_rad2`) updates the
    heading of the running direction at the course's stamp (`turn_m` back along the curvature,
    flipped when `reversing`), gated against `gate1`; if accepted, the state after it is copied
    into `x_agreed`, `P_agreed` (the recovery's latest accepted course) and, when `rate_mps` > 0,
    the speed updates the scale (speed = scale * odometer rate, variance `speed_var_m2ps2`, gated
    the same). Returns whether the course was accepted."""
    motion_heading = x[PSI] - x[KAPPA] * turn_m + (math.pi if reversing else 0.0)
    y = np.empty(1)
    y[0] = _wrap(course_rad - motion_heading)
    H = np.zeros((1, NS))
    H[0, PSI], H[0, KAPPA] = 1.0, -turn_m
    R = np.empty((1, 1))
    R[0, 0] = course_var_rad2
    if update(x, P, y, H, R, R, gate1) >= 0:
        return False
    x_agreed[:] = x
    P_agreed[:, :] = P
    if rate_mps > 0:
        H[0, PSI] = H[0, KAPPA] = 0.0
        H[0, SCALE] = rate_mps
        y[0] = speed_mps - x[SCALE] * rate_mps
        R[0, 0] = speed_var_m2ps2
        update(x, P, y, H, R, R, gate1)
    return True


def warm_up() -> None:
    """Run every kernel once (compiled, or loaded from the cache, on import): `tools/setup.sh`
    calls this, so no node or test pays the first compilation (seconds)."""
    x, P, R = np.zeros(NS), np.eye(NS), np.eye(2)
    y, H, R_white = np.empty(2), np.empty((2, NS)), np.empty((2, 2))
    fix_update(x, P, np.zeros(2), R, True, 0.9, 0.25, 1.0, 1.0, True, 10.0, y, H, R_white)
    velocity_update(x, P, 0.1, 0.01, 1.0, False, 10.0, 10.0, 10.0, 0.04, np.empty(NS), np.empty((NS, NS)))

