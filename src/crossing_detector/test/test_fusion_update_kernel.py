"""The compiled GPS updates (`fusion_update_kernel`) against the plain linear-algebra formulas of
`fusion.PositionFilter` (thesis 5.2.1) on random states: bias decay, fix prediction, gate and
Joseph-form update of a fix; course then speed update of a velocity."""
import math

import numpy as np
import pytest

from crossing_detector import fusion_update_kernel as kernel
from crossing_detector.fusion_kernel import BE, BN, E, KAPPA, N, NS, PSI, SCALE


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def _random_state(rng):
    A = rng.normal(size=(NS, NS))
    P = A @ A.T + 0.1 * np.eye(NS)
    x = rng.normal(size=NS)
    x[PSI] = rng.uniform(-math.pi, math.pi)
    x[SCALE] = 1.0 + 0.01 * rng.normal()
    return x, P


def _kalman(x, P, y, H, R, gate_R):
    """Textbook gated update: (x, P after it, Mahalanobis distance^2 on H P H' + gate_R)."""
    S = H @ P @ H.T + R
    K = P @ H.T @ np.linalg.inv(S)
    d2 = float(y @ np.linalg.inv(H @ P @ H.T + gate_R) @ y)
    x = x + K @ y
    x[PSI] = _wrap(x[PSI])
    A = np.eye(NS) - K @ H
    return x, A @ P @ A.T + K @ R @ K.T, d2


def _fix_model(x, lag, k, scaled):
    s, c = math.sin(x[PSI]), math.cos(x[PSI])
    h = np.array([x[E] - k * lag * s + x[BE], x[N] - k * lag * c + x[BN]])
    H = np.zeros((2, NS))
    H[0, E] = H[1, N] = H[0, BE] = H[1, BN] = 1.0
    H[0, PSI], H[1, PSI] = -k * lag * c, k * lag * s      # d h / d heading
    if scaled:
        H[0, SCALE], H[1, SCALE] = -lag * s, -lag * c     # k is the scale state: d h / d scale
    return h, H


def _close(a, b):
    return np.allclose(a, b, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize('correlated', [True, False])
@pytest.mark.parametrize('scaled', [True, False])
def test_compiled_fix_update_is_the_gated_kalman_update_after_the_bias_decay(correlated, scaled):
    rng = np.random.default_rng(7 + 2 * correlated + scaled)
    for _ in range(25):
        x, P = _random_state(rng)
        B = rng.normal(size=(2, 2))
        R = B @ B.T + 0.3 * np.eye(2)
        z = x[:2] + rng.normal(size=2) * 3.0
        a, w, lag = rng.uniform(0.5, 1.0), rng.uniform(0.1, 1.0), rng.normal() * 20.0
        k = x[SCALE] if scaled else 1.0
        # the plain formulas: bias Gauss-Markov step F P F' + Q, the fix predicted, update with
        # the white part of R gated on R itself
        R_white, R_bias = (w * R, (1.0 - w) * R) if correlated else (R, np.zeros((2, 2)))
        xd, Pd = x.copy(), P.copy()
        if correlated:
            F = np.eye(NS)
            F[BE, BE] = F[BN, BN] = a
            Q = np.zeros((NS, NS))
            Q[BE:BN + 1, BE:BN + 1] = (1.0 - a * a) * R_bias
            xd, Pd = F @ x, F @ P @ F.T + Q
        h, H = _fix_model(xd, lag, k, scaled)
        want_y = z - h
        want_x, want_P, d2 = _kalman(xd, Pd, want_y, H, R_white, R)
        for gate2, applied in ((d2 * 1.001, True), (d2 * 0.999, False)):
            gx, gP = x.copy(), P.copy()
            y, gH, gR_white = np.empty(2), np.empty((2, NS)), np.empty((2, 2))
            out = kernel.fix_update(gx, gP, z, R, correlated, a, w, lag, k, scaled, gate2, y, gH, gR_white)
            assert _close(y, want_y) and _close(gH, H) and _close(gR_white, R_white)
            if applied:
                assert out == -1.0
                assert _close(gx, want_x) and _close(gP, want_P)
            else:                                   # rejected: only the bias decay applied
                assert math.isclose(out, d2, rel_tol=1e-10)
                assert _close(gx, xd) and _close(gP, Pd)
        # `fix_model` and `split` alone (what the recovery uses) are the same model
        gh, gH = np.empty(2), np.empty((2, NS))
        kernel.fix_model(xd, lag, k, scaled, gh, gH)
        assert _close(gh, h) and _close(gH, H)
        gw, gb = np.empty((2, 2)), np.empty((2, 2))
        kernel.split(R, correlated, w, gw, gb)
        assert _close(gw, R_white) and _close(gb, R_bias)


@pytest.mark.parametrize('reversing', [False, True])
def test_compiled_velocity_update_is_the_course_then_the_speed_update(reversing):
    rng = np.random.default_rng(3 + reversing)
    for _ in range(25):
        x, P = _random_state(rng)
        turn, rate, sigma = rng.normal() * 30.0, rng.uniform(3.0, 40.0), rng.uniform(0.005, 0.05)
        course = _wrap(x[PSI] + (math.pi if reversing else 0.0) + rng.normal() * 0.5)
        speed, speed_var = rate * x[SCALE] * (1.0 + 0.01 * rng.normal()), rng.uniform(0.01, 0.1)
        # course: the heading of the running direction at the course's stamp, back `turn` along
        # the curvature
        H = np.zeros((1, NS))
        H[0, PSI], H[0, KAPPA] = 1.0, -turn
        y = np.array([_wrap(course - (x[PSI] - x[KAPPA] * turn + (math.pi if reversing else 0.0)))])
        Rc = np.array([[sigma ** 2]])
        xc, Pc, d2 = _kalman(x, P, y, H, Rc, Rc)
        # then the speed: speed = scale * odometer rate
        Hs = np.zeros((1, NS))
        Hs[0, SCALE] = rate
        xs, Ps, d2s = _kalman(xc, Pc, np.array([speed - xc[SCALE] * rate]), Hs, np.array([[speed_var]]),
                              np.array([[speed_var]]))
        gate = max(d2, d2s) * 1.001
        for rate_in, want_x, want_P in ((rate, xs, Ps), (0.0, xc, Pc)):     # rate 0: no speed update
            gx, gP, xa, Pa = x.copy(), P.copy(), np.full(NS, np.nan), np.full((NS, NS), np.nan)
            assert kernel.velocity_update(gx, gP, course, sigma ** 2, turn, reversing, gate, rate_in, speed,
                                          speed_var, xa, Pa)
            assert _close(xa, xc) and _close(Pa, Pc)       # the recovery's state of the accepted course
            assert _close(gx, want_x) and _close(gP, want_P)
        # a course beyond the gate: nothing changes, the accepted-course buffers untouched
        gx, gP, xa, Pa = x.copy(), P.copy(), np.full(NS, np.nan), np.full((NS, NS), np.nan)
        assert not kernel.velocity_update(gx, gP, course, sigma ** 2, turn, reversing, d2 * 0.999, rate, speed,
                                          speed_var, xa, Pa)
        assert np.array_equal(gx, x) and np.array_equal(gP, P) and np.isnan(xa).all() and np.isnan(Pa).all()
