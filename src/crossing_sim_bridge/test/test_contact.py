"""Hertz contact constant and the condensed contact solve."""
import math

import pytest

from crossing_sim_bridge.contact import hertz_constant_from_patch, solve_penetration


@pytest.mark.parametrize('free, s', [(1e-4, 1e-9), (3e-4, 5e-10), (2e-5, 2e-9)])
def test_solve_penetration_satisfies_the_condensed_equation(free, s):
    c = 7e10
    for guess in (0.0, free / 2, free * 3):
        d = solve_penetration(free, s, c, guess)
        assert 0 < d < free
        assert d + s * c * d ** 1.5 == pytest.approx(free, rel=1e-9)


def test_loss_of_contact_gives_zero():
    assert solve_penetration(-1e-6, 1e-9, 7e10, 1e-5) == 0.0
    assert solve_penetration(0.0, 1e-9, 7e10, 1e-5) == 0.0


def test_bad_patch_and_material():
    with pytest.raises(ValueError):
        hertz_constant_from_patch(74.9e3, 0.0, 3.3e-3)
    with pytest.raises(ValueError):
        hertz_constant_from_patch(74.9e3, 9.0e-3, 3.3e-3, poisson=0.7)
    with pytest.raises(ValueError):
        hertz_constant_from_patch(74.9e3, 9.0e-3, 3.3e-3, young_pa=0.0)


def test_larger_patch_for_the_same_force_is_softer():
    """Same force on a larger ellipse: smaller approach, so a larger C_H (delta ~ p0 b)."""
    small = hertz_constant_from_patch(80e3, 8e-3, 3e-3)
    large = hertz_constant_from_patch(80e3, 12e-3, 4.5e-3)
    assert math.isfinite(small) and large > small


def test_hertz_constant_from_a_circular_patch_matches_hertz_theory():
    """a = b: a = (3 F R / (4 E*))^(1/3) and delta = a^2 / R (Johnson 4.2, E* = E / (2 (1 - nu^2)))."""
    e_star = 210e9 / (2 * (1 - 0.3 ** 2))
    f, r = 80e3, 0.2
    a = (3 * f * r / (4 * e_star)) ** (1 / 3)
    assert hertz_constant_from_patch(f, a, a) == pytest.approx(f / (a * a / r) ** 1.5, rel=1e-9)


def test_thesis_patches_give_a_stiffer_wing_rail_than_nose():
    """Table 2.1: wing rail 74.9 kN on 9.0 x 3.3 mm, nose 167.1 kN on 12.6 x 3.0 mm."""
    wing = hertz_constant_from_patch(74.9e3, 9.0e-3, 3.3e-3)
    nose = hertz_constant_from_patch(167.1e3, 12.6e-3, 3.0e-3)
    assert 90e9 < wing < 105e9 and 80e9 < nose < 92e9
    assert hertz_constant_from_patch(74.9e3, 3.3e-3, 9.0e-3) == pytest.approx(wing)   # axis order
    with pytest.raises(ValueError):
        hertz_constant_from_patch(0.0, 9e-3, 3e-3)
