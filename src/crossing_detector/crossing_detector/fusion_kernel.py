"""The position filter's per-message numerics, compiled (numba): the odometer prediction and the
gated Kalman update of `fusion.PositionFilter`, the equations of its docstring (thesis 5.2.1).

At 7 states NumPy's per-call overhead is most of the cost of a step (about 20 us for a
prediction, 30 us for an update, 21,000 and 12,000 of them in a 7-minute run); here a step is
1-2 us. The products are explicit loops (no BLAS), so results agree with NumPy's to the last
bits only. The two entry points are compiled for their argument types when this module is
imported (eager signatures), once per machine (``cache=True``: the first import after an install
takes seconds, `tools/setup.sh` does it; later imports load the cache in ~0.2 s), so a node never
stalls on its first message while its input queues fill.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .geodesy import wrap_angle

E, N, PSI, KAPPA, SCALE, BE, BN = range(7)
NS = 7

_wrap = njit(cache=True)(wrap_angle)


def sigma_along_m(ee: float, en: float, nn: float, heading_rad: float) -> float:
    """1-sigma of a position covariance ((ee, en), (en, nn)) [m^2] along a heading."""
    e, n = math.sin(heading_rad), math.cos(heading_rad)
    var = ee * e * e + 2.0 * en * e * n + nn * n * n
    return math.sqrt(0.0 if var < 0.0 else var)


sigma_along_compiled = njit(cache=True)(sigma_along_m)   # the same source, for `tacho_kernel`


@njit(cache=True)
def _mul(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A B (zero entries of A skipped: the transition and measurement matrices are sparse)."""
    out = np.zeros((A.shape[0], B.shape[1]))
    for i in range(A.shape[0]):
        for k in range(A.shape[1]):
            a = A[i, k]
            if a != 0.0:
                for j in range(B.shape[1]):
                    out[i, j] += a * B[k, j]
    return out


@njit(cache=True)
def _mul_t(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A B'."""
    out = np.zeros((A.shape[0], B.shape[0]))
    for i in range(A.shape[0]):
        for j in range(B.shape[0]):
            acc = 0.0
            for k in range(A.shape[1]):
                acc += A[i, k] * B[j, k]
            out[i, j] = acc
    return out


@njit(cache=True)
def _fpft(F: np.ndarray, P: np.ndarray) -> np.ndarray:
    """F P F'."""
    return _mul_t(_mul(F, P), F)


_VEC, _MAT = 'float64[::1]', 'float64[:, ::1]'


@njit(f'float64({_VEC}, {_MAT}, float64, boolean, float64, float64, float64, float64, float64, float64, float64)',
      cache=True)
def predict(x: np.ndarray, P: np.ndarray, dd: float, scaled: bool, slack_m: float, curvature_length_m: float,
            noise_m_per_sqrt_m: float, lateral_noise_m_per_sqrt_m: float, heading_var_rad2: float,
            curvature_sigma_per_m: float, scale_noise_per_sqrt_m: float) -> float:
    """The odometer step `dd` [m] (a midpoint arc) on `x` and `P` in place; returns the coherent
    along-track slack after it. `scaled`: a tachometer distance (times the scale state), else
    distance from GPS speed; `noise_m_per_sqrt_m`: the along-track noise of that source;
    `heading_var_rad2`: the heading noise of this step (random walk and unseen curves)."""
    psi, kappa = x[PSI], x[KAPPA]
    k = x[SCALE] if scaled else 1.0
    s = k * dd
    mid = psi + 0.5 * kappa * s
    sm, cm = math.sin(mid), math.cos(mid)
    a = abs(s)
    decay = math.exp(-a / curvature_length_m)
    half_ss = 0.5 * s * s
    kd = kappa * dd if scaled else 0.0
    f_es = dd * sm + 0.5 * s * cm * kd if scaled else 0.0
    f_ns = dd * cm - 0.5 * s * sm * kd if scaled else 0.0
    F = np.eye(NS)
    F[E, PSI], F[E, KAPPA], F[E, SCALE] = s * cm, half_ss * cm, f_es
    F[N, PSI], F[N, KAPPA], F[N, SCALE] = -s * sm, -half_ss * sm, f_ns
    F[PSI, KAPPA], F[PSI, SCALE] = s, kd
    F[KAPPA, KAPPA] = decay
    x[E] += s * sm
    x[N] += s * cm
    x[PSI] = _wrap(psi + kappa * s)
    x[KAPPA] = kappa * decay
    inc = 0.5 * P[PSI, PSI] * a
    coherent = (slack_m + inc) ** 2 - slack_m ** 2
    q_along = noise_m_per_sqrt_m ** 2 * a + coherent
    q_left = lateral_noise_m_per_sqrt_m ** 2 * a
    # P := F P F' + Q; Q: the (along, left) position noise turned to (east, north), heading,
    # curvature (Gauss-Markov) and scale noise
    P[:, :] = _fpft(F, P)
    q_en = (q_along - q_left) * sm * cm
    P[E, E] += q_along * sm * sm + q_left * cm * cm
    P[N, N] += q_along * cm * cm + q_left * sm * sm
    P[E, N] += q_en
    P[N, E] += q_en
    P[PSI, PSI] += heading_var_rad2
    P[KAPPA, KAPPA] += curvature_sigma_per_m ** 2 * (1.0 - decay ** 2)
    P[SCALE, SCALE] += scale_noise_per_sqrt_m ** 2 * a
    return slack_m + inc


@njit(f'void({_VEC}, {_MAT}, float64, {_MAT})', cache=True)
def decay_bias(x: np.ndarray, P: np.ndarray, a: float, R_bias: np.ndarray) -> None:
    """The Gauss-Markov step of the GPS bias states with factor `a` on `x`, `P` in place:
    P := F P F' + (1 - a^2) R_bias on the bias block, F the identity but `a` on the bias states
    (their rows and columns scaled)."""
    for i in (BE, BN):
        x[i] *= a
        for j in range(NS):
            P[i, j] *= a
    for i in range(NS):
        for j in (BE, BN):
            P[i, j] *= a
    q = 1.0 - a * a
    for i in range(2):
        for j in range(2):
            P[BE + i, BE + j] += q * R_bias[i, j]


@njit(cache=True)
def _inv_small(S: np.ndarray) -> np.ndarray:
    """Inverse of a 1x1 or 2x2 innovation covariance in closed form."""
    if S.shape[0] == 1 and S[0, 0] != 0.0:
        return 1.0 / S
    if S.shape[0] == 2:
        a, b, c, d = S[0, 0], S[0, 1], S[1, 0], S[1, 1]
        det = a * d - b * c
        if det != 0.0:
            out = np.empty((2, 2))
            out[0, 0], out[0, 1], out[1, 0], out[1, 1] = d / det, -b / det, -c / det, a / det
            return out
    raise ZeroDivisionError('singular innovation covariance')


@njit(f'float64({_VEC}, {_MAT}, {_VEC}, {_MAT}, {_MAT}, {_MAT}, float64)', cache=True)
def update(x: np.ndarray, P: np.ndarray, y: np.ndarray, H: np.ndarray, R: np.ndarray, gate_R: np.ndarray,
           gate2: float) -> float:
    """Gated Kalman update of `x`, `P` in place with innovation `y`, measurement matrix `H`, noise
    `R` (1x1 or 2x2), judged by its Mahalanobis distance^2 against `H P H' + gate_R`: returns -1
    when applied, else the rejected distance^2 (nothing changed). Joseph form, so `P` stays
    symmetric positive."""
    PHt = _mul_t(P, H)
    HPH = _mul(H, PHt)
    Sinv = _inv_small(HPH + R)
    G = Sinv if np.array_equal(gate_R, R) else _inv_small(HPH + gate_R)   # gated by R itself: one inversion
    d2 = 0.0
    for i in range(y.shape[0]):
        for j in range(y.shape[0]):
            d2 += y[i] * G[i, j] * y[j]
    if d2 > gate2:
        return d2
    K = _mul(PHt, Sinv)
    x += _mul(K, y.reshape(-1, 1))[:, 0]
    x[PSI] = _wrap(x[PSI])
    A = np.eye(P.shape[0]) - _mul(K, H)
    P[:, :] = _fpft(A, P) + _mul_t(_mul(K, R), K)
    return -1.0


def warm_up() -> None:
    """Run every kernel once (they are compiled, or loaded from the cache, on import):
    `tools/setup.sh` calls this, so no node or test pays the first compilation (seconds)."""
    x, P = np.zeros(NS), np.eye(NS)
    predict(x, P, 0.1, True, 0.0, 150.0, 0.01, 0.02, 0.001, 5e-4, 2e-6)
    decay_bias(x, P, 0.9, np.eye(2))
    for m in (1, 2):
        H = np.zeros((m, NS))
        H[:, :m] = np.eye(m)
        update(x, P, np.zeros(m), H, np.eye(m), np.eye(m), 1.0)

