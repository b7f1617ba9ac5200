"""Thesis 5.3.3 rules on synthetic passages: type 1, type 2, severities, "not calibrated"."""
import json

import numpy as np
import pytest

from crossing_detector import rules
from crossing_detector.assess import (Assessment, DetectorConfig, assess_window, crest_lag_bound_samples,
                                      find_impact, nominal_gamma, sawp_crest, sawp_curves)
from test_cwt_synth import FS_HZ, window

N = 25600
IMPACT_S = 0.5
NOMINAL = dict(n=N, impact_s=IMPACT_S, a1=50.0, a2=26.0)   # band 2: one position >= 0.3 (thesis 5.4.2)


@pytest.fixture(scope='module')
def gamma():
    return nominal_gamma(window(**NOMINAL, seed=1), FS_HZ)


def test_nominal_window_is_one_at_its_impact_and_healthy(gamma):
    a = assess_window(window(**NOMINAL, seed=1), FS_HZ, gamma)
    assert a.calibrated and a.gamma == gamma
    assert a.sawp_band1_at_impact == pytest.approx(1.0, rel=1e-6)
    assert 0.3 <= a.sawp_band2_at_impact < 0.6         # one band-2 position, as the nominal of Fig. 5.12
    assert not a.type1_detected and a.type1_severity == 0.0
    assert not a.type2_detected and a.type2_indices == [] and a.type2_severity == 0.0
    assert a.sawp_band1.dtype == np.float32 and a.sawp_band1.shape == (N,) == a.sawp_band2.shape


def test_another_nominal_passage_is_healthy_too(gamma):
    a = assess_window(window(**NOMINAL, seed=7), FS_HZ, gamma)
    assert a.sawp_band1_at_impact == pytest.approx(1.0, abs=0.1)
    assert not a.type1_detected and not a.type2_detected


def test_impact_is_found_at_the_burst():
    x = window(**NOMINAL, seed=2)
    i = find_impact(x, FS_HZ)
    assert abs(i / FS_HZ - IMPACT_S) < 0.005
    # restricted search: the response whose SAWP[band1] crest is the maximum inside the range
    j = find_impact(x, FS_HZ, search=(0, N // 4))
    crest = int(np.argmax(sawp_curves(x, FS_HZ)[0][:N // 4]))
    assert crest - crest_lag_bound_samples(FS_HZ) <= j <= crest < N // 4
    with pytest.raises(ValueError):
        find_impact(x, FS_HZ, search=(100, 100))


def impact_response(tau_s: float, pulse_s: float = 0.001, f_hz: float = 290.0, n: int = 12800,
                    t0_s: float = 0.25, seed: int = 0) -> tuple[np.ndarray, int]:
    """An axle box hit by a contact-force pulse (half sine of `pulse_s`, peaking at the returned
    index): it follows the pulse as a rigid mass and rings at `f_hz` with amplitude decay time
    `tau_s` afterwards (the track resonance of band 1); plain-track noise before and after."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / FS_HZ - t0_s
    pulse = np.where(np.abs(t) <= pulse_s / 2, np.cos(np.pi * t / pulse_s), 0.0)
    after = t >= -pulse_s / 2
    ring = np.where(after, np.exp(-np.clip(t + pulse_s / 2, 0, None) / tau_s)
                    * np.sin(2 * np.pi * f_hz * (t + pulse_s / 2)), 0.0)
    return (100.0 * pulse + 60.0 * ring + rng.normal(0.0, 3.0, n)).astype(np.float32), int(round(t0_s * FS_HZ))


@pytest.mark.parametrize('tau_s', [0.003, 0.008, 0.02])
def test_impact_is_the_force_peak_whatever_the_ringing(tau_s):
    """The SAWP[band1] crest lags the impact by more the longer the band rings; the impact found
    stays within 0.3 ms of the force peak (0.008 m at 25 m/s) for any damping."""
    x, truth = impact_response(tau_s)
    b1 = sawp_curves(x, FS_HZ)[0]
    crest = int(np.argmax(b1))
    i = find_impact(x, FS_HZ)
    assert abs(i - truth) <= 0.0003 * FS_HZ, (i - truth, crest - truth)
    assert crest > i and sawp_crest(b1, i, FS_HZ) == crest       # the values are read at the crest


def test_crest_lag_grows_with_the_ringing():
    lags = [int(np.argmax(sawp_curves(x, FS_HZ)[0])) - t for x, t in (impact_response(tau) for tau in (0.003, 0.02))]
    assert lags[1] > lags[0] + 0.0005 * FS_HZ      # why the crest is not the impact


def test_verdicts_read_at_the_crest_whether_given_the_impact_or_the_crest(gamma):
    x = window(n=N, impact_s=IMPACT_S, a1=90.0, a2=60.0, extra_delay_s=0.012, extra_amplitude=50.0, seed=2)
    found = assess_window(x, FS_HZ, gamma)
    at_crest = assess_window(x, FS_HZ, gamma, impact_index=found.crest_index)
    at_impact = assess_window(x, FS_HZ, gamma, impact_index=found.impact_index)
    assert found.impact_index <= found.crest_index
    for a in (at_crest, at_impact):
        assert a.crest_index == found.crest_index
        assert (a.sawp_band1_at_impact, a.sawp_band2_at_impact, a.type1_detected, a.type2_detected,
                a.type2_indices) == (found.sawp_band1_at_impact, found.sawp_band2_at_impact, found.type1_detected,
                                     found.type2_detected, found.type2_indices)


def test_type1_needs_both_bands_and_severity_grows(gamma):
    only_band1 = assess_window(window(n=N, impact_s=IMPACT_S, a1=90.0, a2=26.0, seed=1), FS_HZ, gamma)
    assert only_band1.sawp_band1_at_impact >= 1.0 and only_band1.sawp_band2_at_impact < 0.6
    assert not only_band1.type1_detected
    severities = []
    for k in (1.4, 1.8, 2.5):
        a = assess_window(window(n=N, impact_s=IMPACT_S, a1=50.0 * k, a2=26.0 * k * 1.5, seed=1), FS_HZ, gamma)
        assert a.sawp_band1_at_impact >= 1.0 and a.sawp_band2_at_impact >= 0.6
        assert a.type1_detected and a.type1_severity >= 1.0
        severities.append(a.type1_severity)
    assert severities == sorted(severities) and severities[0] < severities[-1]


def test_type2_second_band2_peak_is_located_and_graded(gamma):
    delay = 0.012                               # ~0.1 m after the impact at 30 km/h (Fig. 5.10 arrow B)
    sev = []
    for amp in (35.0, 50.0, 70.0):
        a = assess_window(window(**NOMINAL, extra_delay_s=delay, extra_amplitude=amp, seed=1), FS_HZ, gamma)
        assert a.type2_detected and len(a.type2_indices) == 1
        where = a.type2_indices[0] / FS_HZ
        assert IMPACT_S + delay - 0.001 < where < IMPACT_S + delay + 0.01
        assert a.sawp_band2[a.type2_indices[0]] >= 0.3
        assert a.type2_severity >= 1.0
        sev.append(a.type2_severity)
    assert sev == sorted(sev) and sev[0] < sev[-1]


def test_type2_below_threshold_or_too_close_is_not_a_second_position(gamma):
    weak = assess_window(window(**NOMINAL, extra_delay_s=0.012, extra_amplitude=5.0, seed=1), FS_HZ, gamma)
    assert not weak.type2_detected
    close = assess_window(window(**NOMINAL, extra_delay_s=0.002, extra_amplitude=30.0, seed=1), FS_HZ, gamma)
    assert not close.type2_detected
    # a minimum separation longer than the 12 ms spacing merges the two positions
    far = window(**NOMINAL, extra_delay_s=0.012, extra_amplitude=30.0, seed=1)
    assert not assess_window(far, FS_HZ, gamma, DetectorConfig(type2_min_separation_s=0.02)).type2_detected


def test_not_calibrated_gives_raw_curves_and_no_verdict():
    x = window(n=N, impact_s=IMPACT_S, a1=150.0, a2=90.0, extra_delay_s=0.012, extra_amplitude=60.0)
    a = assess_window(x, FS_HZ, None)
    b1, b2 = sawp_curves(x, FS_HZ)
    assert not a.calibrated and a.gamma is None
    np.testing.assert_allclose(a.sawp_band1, b1, rtol=1e-6)
    np.testing.assert_allclose(a.sawp_band2, b2, rtol=1e-6)
    assert not a.type1_detected and not a.type2_detected
    assert a.type1_severity == 0 and a.type2_severity == 0 and a.type2_indices == []
    d = a.to_dict()
    assert d['calibrated'] is False and d['sawp_230_350_at_impact'] is None
    assert d['raw_sawp_230_350_at_impact'] == pytest.approx(float(b1[a.crest_index]), rel=1e-6)


def test_normalized_result_is_invariant_to_scaling_window_and_gamma(gamma):
    x = window(**NOMINAL, extra_delay_s=0.012, extra_amplitude=30.0, seed=1)
    a = assess_window(x, FS_HZ, gamma)
    b = assess_window(x * 3.0, FS_HZ, gamma * 9.0)
    assert b.impact_index == a.impact_index
    assert b.sawp_band2_at_impact == pytest.approx(a.sawp_band2_at_impact, rel=1e-4)
    assert b.type2_indices == a.type2_indices


def test_given_impact_index_is_used(gamma):
    x = window(**NOMINAL, seed=1)
    a = assess_window(x, FS_HZ, gamma, impact_index=1000)
    assert a.impact_index == 1000 and a.sawp_band1_at_impact < 0.01
    for bad in (-1, N, 2.5):
        with pytest.raises(ValueError):
            assess_window(x, FS_HZ, gamma, impact_index=bad)


@pytest.mark.parametrize('g', [0.0, -1.0, float('nan'), float('inf'), True, 'x'])
def test_bad_gamma_raises(g):
    with pytest.raises(ValueError):
        assess_window(window(**NOMINAL), FS_HZ, g)


def test_to_dict_is_json_with_the_issue_fields(gamma):
    a = assess_window(window(**NOMINAL, extra_delay_s=0.012, extra_amplitude=40.0, seed=1), FS_HZ, gamma)
    d = json.loads(json.dumps(a.to_dict()))
    for key in ('impact_index', 'sawp_230_350_at_impact', 'sawp_460_650_at_impact', 'type1', 'type2',
                'calibrated', 'parameters'):
        assert key in d
    assert set(d['type1']) == {'detected', 'severity'}
    assert set(d['type2']) == {'detected', 'positions', 'severity'}
    assert d['type2']['positions'] == a.type2_indices and d['parameters']['fs_hz'] == FS_HZ
    assert DetectorConfig.from_dict({k: v for k, v in d['parameters'].items()
                                     if k not in ('fs_hz', 'window_samples')}) == DetectorConfig()
    assert isinstance(a, Assessment)


def test_type1_rule_boundaries():
    assert rules.type1(1.0, 0.6, 1.0, 0.6).detected                  # ">=" in thesis 5.3.3
    assert not rules.type1(0.999, 5.0, 1.0, 0.6).detected
    assert not rules.type1(5.0, 0.599, 1.0, 0.6).detected
    assert rules.type1(2.0, 1.2, 1.0, 0.6).severity > rules.type1(2.0, 0.9, 1.0, 0.6).severity


def test_distinct_peaks_ignores_ripple_on_one_hump():
    t = np.arange(4000)
    hump = np.exp(-((t - 2000) / 400.0) ** 2)
    ripple = hump * (1 + 0.05 * np.sin(2 * np.pi * t / 300))
    assert rules.distinct_peaks(ripple, 0.3, 150, 0.5).size == 1
    two = hump + 0.8 * np.exp(-((t - 3200) / 100.0) ** 2)
    assert rules.distinct_peaks(two, 0.3, 150, 0.5).size == 2


@pytest.mark.parametrize('kw', [
    dict(band1_hz=(350.0, 230.0)), dict(band1_hz=(0.0, 10.0)), dict(dj=0.0), dict(dj=2.0),
    dict(type1_band1_threshold=-1.0), dict(type2_min_separation_s=float('nan')),
    dict(type2_min_prominence_ratio=1.5), dict(band2_hz=(460.0, 461.0)), dict(dj=True),
])
def test_config_rejects_nonsense(kw):
    with pytest.raises(ValueError):
        DetectorConfig(**kw)


def test_config_from_dict():
    c = DetectorConfig.from_dict({'band2_hz': [450.0, 700.0], 'type2_band2_threshold': 0.4})
    assert c.band2_hz == (450.0, 700.0) and c.type2_band2_threshold == 0.4
    assert DetectorConfig.from_dict(c.to_dict()) == c
    with pytest.raises(ValueError, match='unknown'):
        DetectorConfig.from_dict({'band3_hz': [1.0, 2.0]})
