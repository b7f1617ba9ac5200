"""Reduced FE model: numerics, determinism, validation of inputs and the SAWP behaviour per state
that the detector and the end-to-end demo rely on (thesis 5.3.2, 5.3.3, 5.4.2)."""
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from crossing_sim_bridge.synthesis import DEFAULT_PARAMS, STATES, merge_params, synthesize_passage
from crossing_sim_bridge.track import TrackParams, _modes_below, assemble, timoshenko_element, track_modes

SPEED_MPS = 9.0           # 32.4 km/h, inside the 28-40 km/h the detector is calibrated for
# a flat rail: no dip, and the wing rail and nose one body for the crossing modes (no load transfer)
FLAT = {'geometry': {'wing_slope_rad': 1e-9, 'nose_tip_depth_m': 1e-12, 'nose_slope_rad': 1e-9},
        'crossing_modes': {'wing_shape_ratio': [1.0, 1.0, 1.0, 1.0]},
        'contact': {'nose_patch_force_n': 74.9e3, 'nose_patch_semi_axes_m': [9.0e-3, 3.3e-3]}}


@pytest.fixture(scope='module')
def facing():
    return {st: synthesize_passage(st, SPEED_MPS, 'facing') for st in STATES}


def test_config_yaml_is_the_defaults():
    path = Path(__file__).resolve().parents[1] / 'config' / 'fe_model.yaml'
    assert yaml.safe_load(path.read_text()) == DEFAULT_PARAMS


def test_timoshenko_element_rigid_body_modes_carry_no_force():
    k, m = timoshenko_element(TrackParams())
    translation = np.array([1.0, 0.0, 1.0, 0.0])
    L = TrackParams().element_length_m
    rotation = np.array([-L / 2, 1.0, L / 2, 1.0])
    assert np.abs(k @ translation).max() < 1e-6 * np.abs(k).max()
    assert np.abs(k @ rotation).max() < 1e-6 * np.abs(k).max()
    # consistent mass: total translational mass of the element
    assert translation @ m @ translation == pytest.approx(TrackParams().mass_kg_per_m * L, rel=1e-9)


def test_timoshenko_pinned_span_matches_the_analytic_frequencies():
    """A 0.6 m pinned-pinned rail span (the pinned-pinned mode of a track, ~1 kHz for UIC54)
    against the closed-form Timoshenko frequencies."""
    from dataclasses import replace
    import scipy.linalg as sla
    L, ne = 0.6, 24
    p = replace(TrackParams(), element_length_m=L / ne)
    k, m = timoshenko_element(p)
    n = 2 * (ne + 1)
    K, M = np.zeros((n, n)), np.zeros((n, n))
    for e in range(ne):
        K[2 * e:2 * e + 4, 2 * e:2 * e + 4] += k
        M[2 * e:2 * e + 4, 2 * e:2 * e + 4] += m
    keep = [d for d in range(n) if d not in (0, n - 2)]
    f_fe = np.sqrt(sla.eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], eigvals_only=True)[:2]) / (2 * math.pi)
    rho_a, ei = p.mass_kg_per_m, p.young_pa * p.inertia_m4
    rho_i = p.mass_kg_per_m / p.area_m2 * p.inertia_m4
    kga = p.shear_coefficient * p.shear_modulus_pa * p.area_m2
    for mode, f in zip((1, 2), f_fe):
        kk = mode * math.pi / L
        a = rho_i * rho_a / kga
        b = -(rho_a + rho_i * kk ** 2 + ei * kk ** 2 * rho_a / kga)
        w2 = (-b - math.sqrt(b * b - 4 * a * ei * kk ** 4)) / (2 * a)
        assert f == pytest.approx(math.sqrt(w2) / (2 * math.pi), rel=0.005)
    assert 950 < f_fe[0] < 1100


def test_time_step_converged_at_the_impact():
    """Newmark at 2 x 25.6 kHz gives the impact force and band energy of a 4 x finer step."""
    from crossing_detector.assess import sawp_curves
    kw = dict(before_m=0.8, after_m=0.8)
    a = synthesize_passage('type1', 10.0, 'facing', **kw)
    b = synthesize_passage('type1', 10.0, 'facing', {'numerics': {'oversample': 8}}, **kw)
    assert a.peak_force_n == pytest.approx(b.peak_force_n, rel=0.01)
    sa, sb = sawp_curves(a.aba_mps2, 25600.0), sawp_curves(b.aba_mps2, 25600.0)
    for x, y in zip(sa, sb):
        assert x.max() == pytest.approx(y.max(), rel=0.03)


def test_track_modes_are_mass_normalised_and_stiffness_plausible():
    modes = track_modes(TrackParams())
    assert np.all(np.diff(modes.omega_rad_s) >= 0)
    assert modes.omega_rad_s.max() <= 2 * math.pi * TrackParams().max_mode_hz
    # static track compliance under a wheel: 1/(80..150 MN/m) for this stiff pad / soft ballast
    x = np.array([15.0, 15.3])
    c = modes.static_compliance_modal(x) + modes.residual_compliance_m_per_n
    assert np.all((c > 1 / 150e6) & (c < 1 / 60e6))


def test_output_layout_and_truth(facing):
    r = facing['nominal']
    assert r.fs_hz == 25600.0
    assert r.aba_mps2.dtype == np.float32 and r.contact_force_n.dtype == np.float32
    assert r.aba_mps2.size == r.contact_force_n.size == r.wheel_position_m.size
    assert abs(r.wheel_position_m[r.nose_index]) <= SPEED_MPS / r.fs_hz
    assert r.impact_index > r.nose_index
    assert 0.23 <= r.impact_position_m <= 0.27          # thesis 2.4.2 / 3.3.2
    assert r.peak_force_n > 1.2 * r.static_load_n
    t = r.truth()
    assert t['impact_index'] == r.impact_index and t['static_load_n'] == 84300.0
    assert t['direction'] == 'facing' and t['state'] == 'nominal'


def test_deterministic():
    a = synthesize_passage('type2', 8.0, 'trailing', before_m=1.0, after_m=1.0)
    b = synthesize_passage('type2', 8.0, 'trailing', before_m=1.0, after_m=1.0)
    assert np.array_equal(a.aba_mps2, b.aba_mps2)
    assert a.impact_index == b.impact_index
    assert a.impact_position_m < 0                      # trailing: impact before the nose tip


def test_track_modes_are_the_same_to_the_last_bit_on_every_computation():
    """ARPACK starts from a random vector unless given one: with it fixed, a second computation (in
    this or any other process) gives the same modes, so cached and fresh passages are identical."""
    k, m, _, _ = assemble(TrackParams(n_bays=16))
    assert k.shape[0] > 600                              # the Lanczos path, not dense LAPACK
    lam = (2 * math.pi * 2000.0) ** 2
    v1, s1 = _modes_below(k, m, lam)
    v2, s2 = _modes_below(k, m, lam)
    assert v1.size > 10 and np.array_equal(v1, v2) and np.array_equal(s1, s2)


def test_flat_track_static_load_and_no_spurious_band_energy(facing):
    from crossing_detector.assess import sawp_curves
    gamma = sawp_curves(facing['nominal'].aba_mps2, 25600.0)[0].max()
    for v in (7.8, 11.1):
        r = synthesize_passage('nominal', v, 'facing', FLAT)
        inner = slice(2000, -2000)
        assert np.mean(r.contact_force_n[inner]) == pytest.approx(84300.0, rel=0.01)
        b1, b2 = sawp_curves(r.aba_mps2, 25600.0)
        assert b1[inner].max() < 0.01 * gamma and b2[inner].max() < 0.01 * gamma


@pytest.mark.parametrize('direction', ['facing', 'trailing'])
def test_sawp_behaviour_per_state(direction, facing):
    """Thesis 5.3.3 rules on the synthesized states, normalized by the nominal gamma (5.3.2)."""
    from crossing_detector.assess import assess_window, nominal_gamma
    runs = facing if direction == 'facing' else {
        st: synthesize_passage(st, SPEED_MPS, direction) for st in STATES}
    gamma = nominal_gamma(runs['nominal'].aba_mps2, 25600.0)
    a = {st: assess_window(r.aba_mps2, 25600.0, gamma) for st, r in runs.items()}
    for st, r in runs.items():           # the detector finds the model's impact (within 3 ms)
        assert abs(a[st].impact_index - r.impact_index) < 0.003 * 25600
    nom = a['nominal']
    assert nom.sawp_band1_at_impact == pytest.approx(1.0)
    assert (0.3 if direction == 'facing' else 0.1) <= nom.sawp_band2_at_impact < 0.6
    assert not nom.type1_detected and not nom.type2_detected
    t1 = a['type1']
    assert t1.sawp_band1_at_impact > 1.3 and t1.sawp_band2_at_impact > 3 * nom.sawp_band2_at_impact
    assert t1.type1_detected and not t1.type2_detected
    t2 = a['type2']
    # the irregularity lies beyond the transfer on the nose: after the impact when facing,
    # before it when trailing (the wheel comes from the nose)
    later = [i > t2.impact_index for i in t2.type2_indices]
    assert t2.type2_detected
    if direction == 'facing':
        assert all(later) and not t2.type1_detected
    else:
        # trailing, the wheel passes the irregularity (0.37 m) 0.12 m before it lands on the wing
        # rail; at 31-33 km/h (this speed) its band-2 ringing reaches the landing and lifts the
        # impact's SAWP[460,650] over the type-1 rule too (docs/fe-model.md, per-speed margins)
        assert not any(later)
    rep = a['repaired']
    # the thesis's verdict for the repaired crossing is type 1 (5.4.3); its weaker irregularity is
    # seen as type 2 at some speeds only (docs/fe-model.md, per-speed margins)
    assert rep.type1_detected


@pytest.mark.parametrize('kwargs, match', [
    (dict(state='worn'), 'unknown crossing state'),
    (dict(direction='sideways'), 'unknown direction'),
    (dict(speed_mps=0.0), 'speed_mps'),
    (dict(speed_mps=-3.0), 'speed_mps'),
    (dict(speed_mps=float('nan')), 'speed_mps'),
    (dict(params={'track': {'n_bays': 50.0}}), 'integer'),
    (dict(params={'track': {'pad_stiffness': 1.0}}), 'unknown model parameter'),
    (dict(params={'vehicle': {'unsprung_mass_kg': -1.0}}), 'positive'),
    (dict(state='type1', params={'states': {'type1': {'nose_loss_m': -0.001}}}), '>= 0'),
    (dict(params={'states': {'type1': {'nose_dent': 0.001}}}), 'unknown degradation'),
    (dict(params={'crossing_modes': {'modal_masses_kg': [1.0, 2.0]}}), 'equal length'),
    (dict(params=[1, 2]), 'mapping'),
    (dict(before_m=0.1), 'before_m'),
    (dict(before_m=20.0, after_m=20.0), 'does not fit'),
])
def test_bad_input_raises(kwargs, match):
    args = dict(state='nominal', speed_mps=9.0, direction='facing')
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        synthesize_passage(**args)


def test_merge_params_overrides_one_value_only():
    p = merge_params({'vehicle': {'unsprung_mass_kg': 800}})
    assert p['vehicle']['unsprung_mass_kg'] == 800.0
    assert p['vehicle']['static_load_n'] == DEFAULT_PARAMS['vehicle']['static_load_n']
    assert DEFAULT_PARAMS['vehicle']['unsprung_mass_kg'] == 750.0


def test_response_does_not_depend_on_the_window_asked_for():
    """The nose tip sits at one place on the track: a window starting 1 m earlier or later gives the
    same samples where the two windows overlap (the bridge asks for 1.5 m before / 2.5 m after),
    up to what is left of the start-up transient after the lead-in (< 0.1 %)."""
    a = synthesize_passage('type1', 10.5, 'trailing', before_m=1.5, after_m=2.5)
    b = synthesize_passage('type1', 10.5, 'trailing', before_m=2.0, after_m=2.0)
    assert a.peak_force_n == pytest.approx(b.peak_force_n, rel=1e-3)
    assert a.impact_position_m == pytest.approx(b.impact_position_m, abs=1e-9)
    shift = a.impact_index - b.impact_index           # the same impact in both windows
    lo, hi = max(0, shift), min(a.aba_mps2.size, b.aba_mps2.size + shift)
    ref = b.aba_mps2[lo - shift:hi - shift]
    core = slice(2000, ref.size - 2000)                # away from the resampling filter's edges
    assert np.max(np.abs(a.aba_mps2[lo:hi][core] - ref[core])) < 1e-2 * np.max(np.abs(ref))


def test_directions_differ_by_where_the_wheel_lands_not_by_a_factor():
    """Facing lands on the nose, trailing on the wing rail (thesis 4.3.2). With the defaults the
    facing band-1 energy at the impact is well above the trailing one; make the two bodies alike
    (same mode shapes and Hertz constant: nothing distinguishes them) and only the trajectory's own
    asymmetry (3 mrad wing side, 7 mrad nose side) is left, which favours neither much."""
    from crossing_detector.assess import sawp_curves
    alike = {'crossing_modes': {'wing_shape_ratio': [1.0, 1.0, 1.0, 1.0]},
             'contact': {'nose_patch_force_n': 74.9e3, 'nose_patch_semi_axes_m': [9.0e-3, 3.3e-3]}}
    ratio = {}
    for name, prm in (('default', None), ('alike', alike)):
        b1 = {d: sawp_curves(synthesize_passage('nominal', SPEED_MPS, d, prm, before_m=1.0, after_m=1.0).aba_mps2,
                             25600.0)[0].max() for d in ('facing', 'trailing')}
        ratio[name] = b1['facing'] / b1['trailing']
    assert 0.6 < ratio['alike'] < 1.67
    assert ratio['default'] > 1.8 * ratio['alike']    # SAWP is power: the thesis's 2.3-3.3x GWPS
    r = synthesize_passage('nominal', SPEED_MPS, 'trailing', before_m=1.0, after_m=1.0)
    assert r.truth()['impact_rail'] == 'wing_rail' and r.truth()['impact_time_s'] == r.impact_index / r.fs_hz
