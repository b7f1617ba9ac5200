"""The ROS-free core behind detector_node: `evaluate` levels and messages, the message and the
stored row built from it."""
import math

import numpy as np
import pytest

from crossing_detector.assess import DEFAULT_CONFIG, DetectorConfig, nominal_gamma
from crossing_detector.assessment_conv import assessment_to_msg, diagnostic_values
from crossing_detector.calibration import Calibration, ReferenceSample
from crossing_detector.evaluation import ERROR, OK, STALE, WARN, evaluate
from crossing_detector.health_db import health_record

from synthetic_passages import synthetic_passage


@pytest.fixture(scope='module')
def calibration():
    samples = []
    for seed, v in enumerate((20.0, 30.0, 40.0)):
        p = synthetic_passage('nominal', speed_mps=v, seed=seed)
        samples.append(ReferenceSample(p.crossing_type, p.direction, p.wheel, v,
                                       nominal_gamma(p.aba, p.sample_rate_hz, DEFAULT_CONFIG, p.impact_index)))
    return Calibration.fit(samples, DEFAULT_CONFIG)


def test_nominal_ok_type1_error_type2_warn(calibration):
    ev = evaluate(synthetic_passage('nominal', speed_mps=24.0, seed=7), calibration, DEFAULT_CONFIG)
    assert ev.level == OK and ev.assessed and ev.calibration_state == 'ok' and ev.message.startswith('nominal')
    ev = evaluate(synthetic_passage('type1', seed=7), calibration, DEFAULT_CONFIG)
    assert ev.level == ERROR and ev.assessment.type1_detected and 'type 1' in ev.message
    ev = evaluate(synthetic_passage('type2', seed=7), calibration, DEFAULT_CONFIG)
    assert ev.assessment.type2_detected and 1.0 <= ev.assessment.type2_severity < 2.0
    assert ev.level == WARN and 'type 2' in ev.message and ' m severity' in ev.message
    # the ERROR boundary is a parameter
    ev = evaluate(synthetic_passage('type2', seed=7), calibration, DEFAULT_CONFIG, error_severity=1.0)
    assert ev.level == ERROR


def test_incomplete_never_ok_and_not_assessed(calibration):
    p = synthetic_passage('nominal', complete=False, flags=['truncated'])
    ev = evaluate(p, calibration, DEFAULT_CONFIG)
    assert (ev.assessment, ev.level, ev.message) == (None, WARN, 'incomplete: truncated')
    assert not ev.assessed
    p = synthetic_passage('nominal', complete=False)
    assert evaluate(p, None, DEFAULT_CONFIG).message == 'incomplete: no reason given'


def test_not_calibrated_is_stale_with_raw_curves(calibration):
    for cal, p in ((calibration, synthetic_passage('type1', crossing_type='49E1-1:9')),
                   (calibration, synthetic_passage('type1', direction='trailing')),
                   (None, synthetic_passage('type1'))):
        ev = evaluate(p, cal, DEFAULT_CONFIG)
        assert ev.level == STALE and ev.calibration_state == 'missing' and not ev.assessed
        assert ev.message.startswith('not calibrated')
        assert not ev.assessment.type1_detected and ev.assessment.sawp_band1.size == p.aba.size


def test_out_of_range_speed_assessed_but_flagged(calibration):
    ev = evaluate(synthetic_passage('nominal', speed_mps=55.0), calibration, DEFAULT_CONFIG)
    assert ev.calibration_state == 'out_of_range' and ev.assessed
    assert ev.level == WARN and 'outside the calibrated 20.0-40.0 m/s' in ev.message
    assert ev.assessment.sawp_band1_at_impact == pytest.approx(1.0, abs=0.15)   # speed model extrapolates
    ev = evaluate(synthetic_passage('type1', speed_mps=55.0), calibration, DEFAULT_CONFIG)
    assert ev.level == ERROR


def test_bad_window_is_error_not_crash(calibration):
    p = synthetic_passage('nominal')
    p.aba[10] = np.nan
    ev = evaluate(p, calibration, DEFAULT_CONFIG)
    assert ev.level == ERROR and ev.assessment is None and 'NaN' in ev.message


def test_calibration_made_with_other_bands_is_refused(calibration):
    with pytest.raises(ValueError, match='band1_hz'):
        evaluate(synthetic_passage('nominal'), calibration, DetectorConfig(band1_hz=(200.0, 400.0)))


def test_message_and_record_of_assessed_and_unassessed(calibration):
    p = synthetic_passage('type2', seed=3)
    ev = evaluate(p, calibration, DEFAULT_CONFIG)
    msg = assessment_to_msg(p, ev.assessment, ev.calibration_state, ev.level, ev.message, DEFAULT_CONFIG, 'v9')
    assert msg.assessed and msg.type2_detected and list(msg.type2_indices) == ev.assessment.type2_indices
    assert np.array_equal(np.asarray(msg.sawp_band2, dtype=np.float32), ev.assessment.sawp_band2)
    assert tuple(msg.band2_hz) == (460.0, 650.0) and msg.software_version == 'v9'
    rec = health_record(p, ev, DEFAULT_CONFIG, 'v9')
    assert rec.type2_distances_m == pytest.approx([float(d) for d in msg.type2_distances_m])
    assert rec.gamma == pytest.approx(msg.gamma) and rec.level == msg.level == WARN

    p = synthetic_passage('type1', crossing_type='49E1-1:9')
    ev = evaluate(p, calibration, DEFAULT_CONFIG)
    msg = assessment_to_msg(p, ev.assessment, ev.calibration_state, ev.level, ev.message, DEFAULT_CONFIG, 'v9')
    assert not msg.assessed and msg.calibration_state == msg.CALIBRATION_MISSING
    assert math.isnan(msg.gamma) and len(msg.sawp_band1) == 0 and not msg.type1_detected
    v = diagnostic_values(msg, p.flags)
    assert v['gamma'] == 'nan' and v['level'] == 'STALE' and v['calibration_state'] == 'missing'
    rec = health_record(p, ev, DEFAULT_CONFIG, 'v9')
    assert rec.gamma is None and rec.type1_detected is None and not rec.assessed
