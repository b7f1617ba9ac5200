"""Nonlinear Hertzian wheel-rail contact with loss of contact (thesis 2.2.1 uses a 3-D FE contact;
here the normal force follows F = C_H * max(delta, 0)^1.5), on two bodies: the wing rail and the
nose each carry their own contact (two-point contact during the transfer, thesis 2.4.2).

Each body's Hertz constant follows from the contact patch the thesis's 3-D model gives on it
(Table 2.1: semi-axes and normal force on the wing rail before the transfer, on the nose at the
peak force), by Hertz theory for an elliptic contact (`hertz_constant_from_patch`).

This gives about 97 GN/m^1.5 on the wing rail and 85.5 GN/m^1.5 on the nose.
"""
from __future__ import annotations

import math

from scipy.special import ellipk


def solve_penetration(delta_free_m: float, compliance_m_per_n: float, c_hertz: float,
                      guess_m: float) -> float:
    """Penetration delta solving delta = delta_free - S * C_H * delta^1.5 (delta >= 0).

    delta_free is the penetration with zero contact force at this step, S > 0 the compliance of
    everything the contact force acts on (condensed Newmark step). g(delta) is convex and
    increasing, so Newton from a point with g > 0 converges monotonically.
    """
    if delta_free_m <= 0.0:
        return 0.0                                   # loss of contact
    a = compliance_m_per_n * c_hertz
    d = guess_m if 0.0 < guess_m < delta_free_m else delta_free_m
    g = d + a * d ** 1.5 - delta_free_m
    if g < 0.0:
        d = delta_free_m
    for _ in range(50):
        sq = math.sqrt(d)
        g = d + a * d * sq - delta_free_m
        step = g / (1.0 + 1.5 * a * sq)
        d -= step
        if abs(step) <= 1e-13 + 1e-10 * d:
            break
    return max(d, 0.0)


def hertz_constant_from_patch(force_n: float, semi_axis_rolling_m: float, semi_axis_lateral_m: float,
                              young_pa: float = 210e9, poisson: float = 0.3) -> float:
    """C_H [N/m^1.5] of a Hertz contact that carries force_n on an ellipse with these semi-axes.

    Hertz (Johnson, Contact Mechanics 4.2): p0 = 3 P / (2 pi a b) and the approach
    delta = p0 b K(e) / E* with b the smaller semi-axis, e^2 = 1 - b^2 / a^2, K the complete
    elliptic integral of the first kind and E* = E / (2 (1 - nu^2)) for two steel bodies.
    """
    if force_n <= 0 or semi_axis_rolling_m <= 0 or semi_axis_lateral_m <= 0:
        raise ValueError('contact patch: force and semi-axes must be positive')
    if young_pa <= 0 or not 0 <= poisson < 0.5:
        raise ValueError('contact: need E > 0 and 0 <= poisson < 0.5')
    a, b = max(semi_axis_rolling_m, semi_axis_lateral_m), min(semi_axis_rolling_m, semi_axis_lateral_m)
    e_star = young_pa / (2.0 * (1.0 - poisson ** 2))
    p0 = 3.0 * force_n / (2.0 * math.pi * a * b)
    delta = p0 * b * float(ellipk(1.0 - (b / a) ** 2)) / e_star
    return force_n / delta ** 1.5

