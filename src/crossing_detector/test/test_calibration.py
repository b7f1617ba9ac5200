"""Calibration: gamma speed models per (type, direction, wheel), file round trip, clear errors."""
import math

import numpy as np
import pytest
import yaml

from crossing_detector.assess import DetectorConfig, assess_window, nominal_gamma
from crossing_detector.calibration import Calibration, CalibrationLookup, ReferenceSample
from test_cwt_synth import FS_HZ, window

CFG = DetectorConfig()
TYPE = '54E1-1:9'


def kmh(v):
    return v / 3.6


def nominal_at(speed_mps, exponent, seed):
    """Nominal passage whose band-1 energy grows as speed^exponent (amplitude as speed^(exponent/2))."""
    amp = 50.0 * (speed_mps / kmh(30.0)) ** (exponent / 2)
    return window(n=12800, a1=amp, a2=0.5 * amp, seed=seed)


@pytest.fixture(scope='module')
def references():
    """Thesis 4.3.1-4.3.2: facing ~ +57 % band-1 energy from 28 to 36 km/h, trailing ~ +146 %."""
    exps = {'facing': math.log(1.57) / math.log(36 / 28), 'trailing': math.log(2.46) / math.log(36 / 28)}
    out = []
    for direction, p in exps.items():
        for k, v in enumerate((26.0, 28.0, 30.0, 33.0, 36.0)):
            g = nominal_gamma(nominal_at(kmh(v), p, seed=k), FS_HZ)
            out.append(ReferenceSample(TYPE, direction, 'rear', kmh(v), g))
    return exps, out


def test_fit_recovers_speed_exponent_per_direction(references):
    exps, refs = references
    cal = Calibration.fit(refs, CFG)
    for direction, p in exps.items():
        m = cal.models[(TYPE, direction, 'rear')]
        assert m.exponent == pytest.approx(p, abs=0.15)
        assert m.n_references == 5 and m.log_rms < 0.1
        assert m.speed_min_mps == pytest.approx(kmh(26.0)) and m.speed_max_mps == pytest.approx(kmh(36.0))
    assert cal.models[(TYPE, 'trailing', 'rear')].exponent > cal.models[(TYPE, 'facing', 'rear')].exponent


def test_lookup_normalizes_a_new_nominal_passage_to_one(references):
    exps, refs = references
    cal = Calibration.fit(refs, CFG)
    v = kmh(31.5)
    look = cal.lookup(TYPE, 'facing', 'rear', v)
    assert look.state == 'ok'
    a = assess_window(nominal_at(v, exps['facing'], seed=42), FS_HZ, look.gamma)
    assert a.sawp_band1_at_impact == pytest.approx(1.0, abs=0.1)
    assert not a.type1_detected
    # a constant gamma from 26 km/h would have called the same passage much more energetic
    slow = cal.lookup(TYPE, 'facing', 'rear', kmh(26.0)).gamma
    assert look.gamma > 1.2 * slow


def test_lookup_states(references):
    cal = Calibration.fit(references[1], CFG)
    assert cal.lookup('60E1-1:15', 'facing', 'rear', kmh(30)) == CalibrationLookup(None, 'missing')
    assert cal.lookup(TYPE, 'facing', 'leading', kmh(30)).state == 'missing'
    fast = cal.lookup(TYPE, 'facing', 'rear', kmh(60))
    assert fast.state == 'out_of_range' and fast.gamma > cal.lookup(TYPE, 'facing', 'rear', kmh(36)).gamma
    assert cal.lookup(TYPE, 'facing', 'rear', kmh(36) * 1.04).state == 'ok'      # inside the 5 % tolerance
    assert cal.lookup(TYPE, 'facing', 'rear', kmh(26) * 0.9).state == 'out_of_range'
    for unknown in (0.0, -3.0, float('nan')):          # no speed: no gamma, never a guess
        assert cal.lookup(TYPE, 'facing', 'rear', unknown) == CalibrationLookup(None, 'out_of_range')
    with pytest.raises(ValueError):
        cal.lookup(TYPE, 'facing', 'rear', '30')


def test_single_speed_references_give_a_flat_model_valid_near_that_speed():
    cal = Calibration.fit([ReferenceSample(TYPE, 'facing', 'leading', 8.0, 100.0),
                           ReferenceSample(TYPE, 'facing', 'leading', 8.0, 121.0)], CFG)
    m = cal.models[(TYPE, 'facing', 'leading')]
    assert m.exponent == 0.0 and m.gamma_ref == pytest.approx(110.0)      # geometric mean
    assert cal.lookup(TYPE, 'facing', 'leading', 8.2).state == 'ok'
    assert cal.lookup(TYPE, 'facing', 'leading', 9.0).state == 'out_of_range'


def test_save_load_round_trip_is_readable_yaml(tmp_path, references):
    cal = Calibration.fit(references[1], CFG)
    path = tmp_path / 'cal.yaml'
    cal.save(path)
    data = yaml.safe_load(path.read_text())
    assert data['format'] == 'crossing_detector.calibration' and data['version'] == 1
    assert len(data['entries']) == 2 and data['detector']['band1_hz'] == [230.0, 350.0]
    back = Calibration.load(path)
    assert back.config == cal.config and back.speed_tolerance == cal.speed_tolerance
    for v in (7.5, 8.5, 9.9, 20.0):
        for d in ('facing', 'trailing'):
            assert back.lookup(TYPE, d, 'rear', v) == cal.lookup(TYPE, d, 'rear', v)


def _write(tmp_path, data):
    p = tmp_path / 'c.yaml'
    p.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return p


@pytest.mark.parametrize('mutate, fragment', [
    (lambda d: d.update(version=99), 'unsupported version'),
    (lambda d: d.update(format='other'), 'not a calibration file'),
    (lambda d: d.pop('entries'), "missing 'entries'"),
    (lambda d: d['entries'][0].pop('exponent'), 'missing'),
    (lambda d: d['entries'][0].update(direction='sideways'), 'direction'),
    (lambda d: d['entries'][0].update(gamma_ref=-1.0), 'positive'),
    (lambda d: d['entries'][0].update(exponent='fast'), 'finite number'),
    (lambda d: d['entries'].append(dict(d['entries'][0])), 'duplicates'),
    (lambda d: d['detector'].update(bogus=1), 'unknown'),
])
def test_load_errors_are_clear(tmp_path, references, mutate, fragment):
    data = Calibration.fit(references[1], CFG).to_dict()
    mutate(data)
    path = _write(tmp_path, data)
    with pytest.raises(ValueError) as e:
        Calibration.load(path)
    assert fragment in str(e.value) and str(path) in str(e.value) and '\n' not in str(e.value)


def test_load_unreadable_files(tmp_path):
    with pytest.raises(ValueError, match='cannot read'):
        Calibration.load(tmp_path / 'absent.yaml')
    with pytest.raises(ValueError, match='not valid YAML'):
        Calibration.load(_write(tmp_path, 'a: [1, 2\nb: }'))


def test_fit_rejects_bad_references():
    with pytest.raises(ValueError):
        Calibration.fit([], CFG)
    for kw in (dict(direction='up'), dict(wheel='middle'), dict(speed_mps=0.0), dict(gamma=float('nan')),
               dict(crossing_type='')):
        args = dict(crossing_type=TYPE, direction='facing', wheel='rear', speed_mps=8.0, gamma=10.0) | kw
        with pytest.raises(ValueError):
            ReferenceSample(**args)


def test_config_mismatch_is_refused():
    cal = Calibration.fit([ReferenceSample(TYPE, 'facing', 'rear', 8.0, 10.0)], CFG)
    cal.check_config(DetectorConfig(type2_band2_threshold=0.4))           # thresholds may differ
    with pytest.raises(ValueError, match='band1_hz'):
        cal.check_config(DetectorConfig(band1_hz=(200.0, 400.0)))
    with pytest.raises(ValueError, match='dj'):
        cal.check_config(DetectorConfig(dj=1 / 8))


def test_gamma_is_positive_and_matches_the_curve():
    x = window(n=12800, seed=3)
    g = nominal_gamma(x, FS_HZ)
    a = assess_window(x, FS_HZ, None)
    assert g > 0 and g == pytest.approx(float(np.max(a.sawp_band1)), rel=1e-6)
    with pytest.raises(ValueError, match='no band-1 energy'):
        nominal_gamma(np.zeros(12800), FS_HZ)


def test_band2_scatter_is_measured_and_round_trips(tmp_path):
    """Issue 15: the file keeps the nominal band-2 ratio and the scatter of both bands per key
    (the crossing verdict's confidence is computed from them); files without them still load."""
    rng = np.random.default_rng(3)
    speeds = kmh(np.linspace(26.0, 40.0, 12))
    g = 300.0 * (speeds / kmh(33.0)) ** 2.0 * np.exp(rng.normal(0.0, 0.1, speeds.size))
    b2 = 0.45 * g * np.exp(rng.normal(0.0, 0.2, speeds.size))
    refs = [ReferenceSample(TYPE, 'facing', 'rear', v, gi, bi) for v, gi, bi in zip(speeds, g, b2)]
    cal = Calibration.fit(refs, CFG)
    m = cal.models[(TYPE, 'facing', 'rear')]
    assert m.band2_ratio == pytest.approx(0.45, rel=0.25)
    assert 0.1 < m.band2_log_rms < 0.35 and 0.03 < m.log_rms < 0.2
    assert m.dof == 10
    path = tmp_path / 'c.yaml'
    cal.save(path)
    back = Calibration.load(path).models[(TYPE, 'facing', 'rear')]
    assert back.band2_ratio == pytest.approx(m.band2_ratio) and back.band2_log_rms == pytest.approx(m.band2_log_rms)
    doc = yaml.safe_load(path.read_text())
    for e in doc['entries']:
        del e['band2_ratio'], e['band2_log_rms']
    path.write_text(yaml.safe_dump(doc))
    old = Calibration.load(path).models[(TYPE, 'facing', 'rear')]
    assert old.band2_ratio is None and old.exponent == pytest.approx(m.exponent)
    with pytest.raises(ValueError, match='band2'):
        ReferenceSample(TYPE, 'facing', 'rear', 8.0, 100.0, -1.0)
