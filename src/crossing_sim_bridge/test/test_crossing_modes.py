"""The crossing modes' shape along the crossing (thesis 4.4: bending waves, longer at lower
frequencies): phi_j = 1 at the reference, 0 at the node, the wavenumber the section's dispersion."""
import math

import numpy as np
import pytest

from crossing_sim_bridge.crossing_modes import CrossingModes

FS_HZ = 51200.0


def test_shape_is_one_at_the_reference_and_zero_at_each_node():
    cm = CrossingModes()
    assert np.allclose(cm.shapes(np.array([cm.shape_reference_m]))[:, 0], 1.0)
    for j, s0 in enumerate(cm.shape_node_m):
        assert abs(cm.shapes(np.array([s0]))[j, 0]) < 1e-12
        half = math.pi / cm.wavenumbers_per_m()[j]           # the next node, half a wavelength on
        assert abs(cm.shapes(np.array([s0 + half]))[j, 0]) < 1e-12
        assert abs(cm.shapes(np.array([s0 + half / 2]))[j, 0]) >= 1.0 - 1e-9   # the antinode: |phi| >= 1


def test_lower_modes_have_longer_bending_waves():
    """Euler-Bernoulli dispersion: k^4 = omega^2 mu / EI, so k grows like sqrt(f) (thesis 4.4: lower
    natural frequencies, longer ODS wavelengths); a stiffer section makes the waves longer."""
    cm = CrossingModes(frequencies_hz=(150.0, 600.0), modal_masses_kg=(1.0, 1.0), wing_shape_ratio=(1.0, 1.0),
                       damping_ratios=(0.05, 0.05), shape_node_m=(-1.0, -0.5))
    k = cm.wavenumbers_per_m()
    assert k[1] / k[0] == pytest.approx(2.0, rel=1e-12)
    stiff = CrossingModes(frequencies_hz=(150.0, 600.0), modal_masses_kg=(1.0, 1.0), wing_shape_ratio=(1.0, 1.0),
                          damping_ratios=(0.05, 0.05), shape_node_m=(-1.0, -0.5),
                          section_bending_stiffness_n_m2=16 * cm.section_bending_stiffness_n_m2)
    assert stiff.wavenumbers_per_m() == pytest.approx(k / 2, rel=1e-12)


def _pulse_response(cm: CrossingModes, at_m: float) -> float:
    """Peak crossing-mode ABA for a 1 kN, 1 ms force pulse on the nose with the wheel standing at at_m."""
    n = 4096
    force = np.zeros(n)
    force[100:151] = 1e3
    return float(np.abs(cm.axle_box_accel(np.zeros(n), force, np.full(n, at_m), FS_HZ)).max())


def test_a_load_at_a_node_does_not_excite_that_mode():
    one = dict(frequencies_hz=(548.0,), modal_masses_kg=(1225.0,), wing_shape_ratio=(0.414,),
               damping_ratios=(0.038,))
    cm = CrossingModes(**one, shape_node_m=(0.0,))
    at_ref = _pulse_response(cm, cm.shape_reference_m)
    assert at_ref > 0.1
    assert _pulse_response(cm, 0.0) < 1e-9 * at_ref
    further = 0.37                                            # the type-2 irregularity's place
    assert _pulse_response(cm, further) == pytest.approx(at_ref * cm.shapes(np.array([further]))[0, 0], rel=1e-9)
    assert cm.shapes(np.array([further]))[0, 0] > 1.0         # grows along the nose from its node at the tip


@pytest.mark.parametrize('kwargs, match', [
    (dict(shape_node_m=(0.0, 0.0)), 'equal length'),
    (dict(shape_node_m=(-0.416, -0.24, 0.25, -0.185)), 'node lies within'),
    (dict(section_mass_kg_per_m=0.0), 'must be positive'),
])
def test_bad_shape_parameters_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        CrossingModes(**kwargs).validate()
