"""Crossing geometry: transfer position, wheel envelope, states, measured profiles (thesis 5.2.2)."""
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from crossing_sim_bridge.geometry import (CrossingProfile, Degradation, body_surfaces, load_profile_csv,
                                          state_geometry, transfer_position_m, wheel_trajectories)
from crossing_sim_bridge.synthesis import DEFAULT_PARAMS, synthesize_passage

DATA = Path(__file__).parent / 'data'


def _running_surface(g: CrossingProfile, s: np.ndarray) -> np.ndarray:
    """Upper envelope of W1 and N1: the surface the wheel can touch."""
    return np.maximum(*body_surfaces(g, s))


def _wheel_on_surface(g: CrossingProfile, s: np.ndarray) -> np.ndarray:
    """The wheel's trajectory over the running surface: it rolls on the higher body."""
    hw, hn = wheel_trajectories(g, s)
    return np.maximum(hw, hn)


def test_nominal_transfer_is_a_quarter_metre_after_the_tip():
    assert transfer_position_m(CrossingProfile()) == pytest.approx(0.25, abs=0.005)


def test_wheel_envelope_never_penetrates_and_touches_the_surface():
    g = CrossingProfile()
    s = np.arange(-1.0, 1.0, 2.5e-4)
    surf = _running_surface(g, s)
    h = _wheel_on_surface(g, s)
    assert np.all(h >= surf - 1e-12)
    assert np.median(h - surf) < 1e-9                    # rolls on the surface almost everywhere
    i = np.argmin(np.abs(s - 0.25))                      # bridges the kink at the transfer
    assert h[i] - surf[i] > 1e-6


def test_type1_moves_the_transfer_forward_and_deepens_the_dip():
    base = CrossingProfile()
    t1 = state_geometry('type1', base, DEFAULT_PARAMS['states'])
    assert transfer_position_m(t1) > transfer_position_m(base) + 0.02
    s = np.arange(-0.5, 1.0, 2.5e-4)
    assert _wheel_on_surface(t1, s).min() < _wheel_on_surface(base, s).min() - 3e-4


def test_type2_irregularity_is_local_beyond_a_third_of_a_metre():
    base = CrossingProfile()
    t2 = state_geometry('type2', base, DEFAULT_PARAMS['states'])
    s = np.arange(0.0, 1.0, 2.5e-4)
    diff = np.abs(_running_surface(t2, s) - _running_surface(base, s))
    changed = s[diff > 1e-9]
    assert changed.min() > 0.33 and changed.max() - changed.min() < 0.05


def test_unknown_state_and_bad_degradation():
    with pytest.raises(ValueError, match='unknown crossing state'):
        state_geometry('rusty', CrossingProfile(), {})
    bad = replace(CrossingProfile(), degradation=replace(Degradation(), nose_loss_at_m=0.9))
    with pytest.raises(ValueError, match='nose_loss_start_m'):
        bad.validate()


def test_measured_profile_csv(tmp_path):
    prof = load_profile_csv(DATA / 'profile_measured.csv')
    dw, dn = prof.losses_at(np.array([0.1, 0.2, 0.4]))
    assert dw[0] == pytest.approx(-0.0008) and dn[1] == pytest.approx(-0.0012)
    assert dw[2] == 0.0                                  # wing not measured beyond 0.2 m
    r = synthesize_passage('nominal', 9.0, 'facing', {'profile_csv': str(DATA / 'profile_measured.csv')},
                           before_m=1.0, after_m=1.0)
    ref = synthesize_passage('nominal', 9.0, 'facing', before_m=1.0, after_m=1.0)
    # the lowered nose moves the transfer later, and the passage follows the measured profile
    assert transfer_position_m(CrossingProfile(), prof) > transfer_position_m(CrossingProfile()) + 0.02
    assert r.peak_force_n != ref.peak_force_n
    bad = tmp_path / 'bad.csv'
    bad.write_text('s,w,n\n0,0,0\n')
    with pytest.raises(ValueError, match='header'):
        load_profile_csv(bad)
    mm = tmp_path / 'mm.csv'
    mm.write_text('s_m,wing_height_m,nose_height_m\n0,0,-3.1\n0.3,0,-2\n')
    with pytest.raises(ValueError, match='metres'):
        load_profile_csv(mm)


def test_body_trajectories_lie_on_their_bodies_and_cross_at_the_transfer():
    g = CrossingProfile()
    s = np.arange(-0.5, 1.0, 2.5e-4)
    hw, hn = wheel_trajectories(g, s)
    wing, nose = g.profiles(s)
    assert np.all(hw >= wing - 1e-12)                     # never inside the body it rolls on
    on = s > 0.05
    assert np.all(hn[on] >= nose[on] - 1e-12)
    # and touches it: on a slope theta the lowest point of the circle lies R theta^2 / 2 above it
    assert np.median(hw - wing) < 0.46 * 3e-3 ** 2
    assert np.all(np.isneginf(hn[s < -0.07]))            # no nose under the wheel before the tip
    cross = s[np.nonzero(np.diff(np.sign(hn - hw)) > 0)[0][0]]
    assert cross == pytest.approx(transfer_position_m(g), abs=0.01)   # wing rail -> nose
