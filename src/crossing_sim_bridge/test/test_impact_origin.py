"""The impact origin the localizer's search finds (`assess.locate_impact` with the window's
distances, issue 16) against the FE model's landing, for every state and direction from 2 to
25 m/s: at a few m/s a type-2 or repaired nose-slope irregularity out-ranks the landing in band 1,
and the origin must stay on the landing (thesis 5.3.1: arrow A before arrow B). The standalone
path (`assess_window` without an impact, as `crossing-diagnose` runs it) follows the same rule."""
import numpy as np
import pytest

from aba_acquisition.track_vibration import TrackVibration
from crossing_detector.assess import assess_window, locate_impact, sawp_band1
from crossing_detector.impact_search import ImpactPrior, LandingAxis
from crossing_sim_bridge.synthesis import DEFAULT_PARAMS, STATES, synthesize_passage

FS_HZ = 25600.0
#: type 1 with the type-2 irregularity: the landing (0.29 m) and the irregularity only 0.08 m apart
COMBINED = {'states': {'type1': {**DEFAULT_PARAMS['states']['type1'], **DEFAULT_PARAMS['states']['type2']}}}
SPEEDS_MPS = (2.0, 3.0, 4.0, 10.0, 16.0, 18.0, 25.0)   # 1 m/s too in docs/localizer.md (slow to synthesize)


@pytest.mark.parametrize('direction', ['facing', 'trailing'])
@pytest.mark.parametrize('state', STATES + ('combined',))
def test_origin_within_5_cm_at_every_speed(state, direction):
    expected = 0.25 if direction == 'facing' else -0.25
    errors = []
    for k, v in enumerate(SPEEDS_MPS):
        r = synthesize_passage('type1', v, direction, COMBINED, before_m=0.6, after_m=0.6) if state == 'combined' \
            else synthesize_passage(state, v, direction, before_m=0.6, after_m=0.6)
        rng = np.random.default_rng(k)
        aba = r.aba_mps2 + rng.normal(0.0, 0.03 * float(np.std(r.aba_mps2)), r.aba_mps2.size)
        x = r.wheel_position_m + rng.normal(0.0, 0.05)        # the position estimate's error
        search = np.flatnonzero(np.abs(x - expected) <= 0.4)
        j, rival = locate_impact(aba, FS_HZ, search=(int(search[0]), int(search[-1]) + 1),
                                 prior=ImpactPrior(x, expected, 0.1))
        errors.append((j - r.impact_index) / FS_HZ * v)
        assert not rival
    assert np.max(np.abs(errors)) <= 0.05, dict(zip(SPEEDS_MPS, np.round(errors, 3)))


@pytest.mark.parametrize('direction', ['facing', 'trailing'])
@pytest.mark.parametrize('state', ['type2', 'repaired'])
def test_standalone_assessment_finds_the_landing_the_localizer_finds(state, direction):
    """A bare window assessed without a prior, on its own distance axis (a Passage's) or on the
    constant-speed axis `crossing-diagnose` builds from --speed-kmh and --direction, is placed on
    the landing, at the sample the localizer's search places it."""
    facing = direction == 'facing'
    expected = 0.25 if facing else -0.25
    for k, v in enumerate((2.0, 4.0, 10.0, 25.0)):
        r = synthesize_passage(state, v, direction, before_m=0.6, after_m=0.6)
        rng = np.random.default_rng(k)
        aba = r.aba_mps2 + rng.normal(0.0, 0.03 * float(np.std(r.aba_mps2)), r.aba_mps2.size)
        x = r.wheel_position_m + rng.normal(0.0, 0.05)
        search = np.flatnonzero(np.abs(x - expected) <= 0.4)
        located = locate_impact(aba, FS_HZ, search=(int(search[0]), int(search[-1]) + 1),
                                prior=ImpactPrior(x, expected, 0.1))[0]
        for axis in (LandingAxis(x, facing), LandingAxis.constant_speed(aba.size, FS_HZ, v, facing)):
            found = assess_window(aba, FS_HZ, None, axis=axis).impact_index
            assert abs(found - r.impact_index) / FS_HZ * v <= 0.05, (v, found, r.impact_index)
            assert found == located, (v, found, located)


def test_the_landing_is_the_truth_not_a_larger_irregularity():
    """At 2 m/s facing the type-2 irregularity's contact force beats the landing's; the truth is
    the landing, just past the wheel transfer (0.25 m), as at every other speed."""
    r = synthesize_passage('type2', 2.0, 'facing', before_m=0.6, after_m=0.6)
    near = np.abs(r.wheel_position_m - 0.37) <= 0.02
    assert r.contact_force_n[near].max() > r.peak_force_n               # the irregularity is larger
    assert 0.24 <= r.impact_position_m <= 0.27


def _localizer_search(aba: np.ndarray, x: np.ndarray, sigma_m: float) -> tuple[int, bool]:
    """`locate_impact` as the localizer runs it on a window 1 m before to 2 m after the nose tip:
    the search +-1 m around the expected trailing landing, an impact from 4 times the window's
    median SAWP[band1] (`min_impact_contrast`)."""
    search = np.flatnonzero(np.abs(x + 0.25) <= 1.0)
    b1 = sawp_band1(aba, FS_HZ)
    prior = ImpactPrior(x, -0.25, sigma_m, 4.0 * float(np.median(b1)))
    return locate_impact(aba, FS_HZ, search=(int(search[0]), int(search[-1]) + 1), band1=b1, prior=prior)


@pytest.mark.parametrize('speed_mps', [15.5, 16.5, 17.5, 19.0])
def test_the_trailing_after_response_is_not_taken_for_the_landing(speed_mps):
    """Trailing, the FE model's band-1 response has a second crest 12-15 ms past the landing; for
    the repaired state at 15.5-19 m/s the valley before it falls to 0.40-0.44 of it ("distinct",
    nearer the tip), but it has no pulse of its own: the landing stays the origin, unflagged, on a
    window as the localizer cuts it (1 m before to 2 m after the tip) and standalone on its axis."""
    r = synthesize_passage('repaired', speed_mps, 'trailing', before_m=1.0, after_m=2.0)
    rng = np.random.default_rng(int(speed_mps * 2))
    aba = r.aba_mps2 + rng.normal(0.0, 0.03 * float(np.std(r.aba_mps2)), r.aba_mps2.size)
    x = r.wheel_position_m + rng.normal(0.0, 0.05)
    j, rival = _localizer_search(aba, x, 0.5)
    found = assess_window(aba, FS_HZ, None, axis=LandingAxis(x, False)).impact_index
    for i in (j, found):
        assert abs(i - r.impact_index) / FS_HZ * speed_mps <= 0.05, (i, r.impact_index)
    assert not rival


@pytest.mark.parametrize('speed_mps, seed', [(12.0, 20), (13.0, 13), (14.0, 29)])
def test_a_type1_trailing_landing_in_the_route_background_stays_the_origin(speed_mps, seed):
    """Type 1 trailing at 12-14 m/s with a route's plain-track vibration (`TrackVibration`, the
    simulated coach's background): in these draws the background deepens the valley before the
    after-response crest below DISTINCT_VALLEY (docs/localizer.md "Probe routes", routes Q and U,
    0.14-0.18 m late before); its pulse is the ringing's, so the landing is the origin, unflagged."""
    r = synthesize_passage('type1', speed_mps, 'trailing', before_m=1.0, after_m=2.0)
    aba = r.aba_mps2 + TrackVibration(1, FS_HZ, seed=seed).next_block(r.aba_mps2.size, speed_mps)[0]
    x = r.wheel_position_m + np.random.default_rng(seed).normal(0.0, 0.05)
    j, rival = _localizer_search(aba, x, 0.5)
    assert abs(j - r.impact_index) / FS_HZ * speed_mps <= 0.05 and not rival, (j, r.impact_index)
