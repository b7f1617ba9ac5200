"""Crossing verdicts (issue 15): wheels combined with the calibration's scatter, the confidence,
grouping of a stream of passages, the state over runs and `crossing-score`'s checks."""
import json
import math

import pytest

from crossing_detector.assess import DEFAULT_CONFIG, nominal_reference
from crossing_detector.calibration import Calibration, ReferenceSample
from crossing_detector.cli_score import main as score_main, score
from crossing_detector.crossing_db import CrossingStore, crossing_states
from crossing_detector.crossing_verdict import (REPEATABILITY_LOG_SIGMA, CrossingCollector, combine, probabilities,
                                                verdict_of, verdicts_of)
from crossing_detector.evaluation import evaluate
from synthetic_passages import synthetic_passage


@pytest.fixture(scope='module')
def calibration():
    refs = []
    for wheel in ('leading', 'rear'):
        for seed, v in enumerate((20.0, 24.0, 28.0, 32.0, 36.0, 40.0)):
            p = synthetic_passage('nominal', speed_mps=v, seed=200 + seed, wheel=wheel)
            g, b2 = nominal_reference(p.aba, p.sample_rate_hz, DEFAULT_CONFIG, p.impact_index)
            refs.append(ReferenceSample(p.crossing_type, p.direction, wheel, v, g, b2))
    return Calibration.fit(refs, DEFAULT_CONFIG)


def _pass(kind, cid, calibration, seed, run_id='r1', stamp_ns=0, **kw):
    out = []
    for k, wheel in enumerate(('leading', 'rear')):
        p = synthetic_passage(kind, crossing_id=cid, seed=seed + k, wheel=wheel, channel_name=f'a{k + 1}_left_z',
                              run_id=run_id, stamp_ns=stamp_ns + k, speed_mps=30.0, **kw)
        out.append((p, evaluate(p, calibration, DEFAULT_CONFIG)))
    return out


def test_combination_is_inverse_variance_and_widens_on_disagreement():
    c = combine([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]], [[0.1, 0.1, 0.1], [0.2, 0.2, 0.2]])
    assert c.mean[0] == pytest.approx(0.2)                  # weights 100 and 25
    assert c.stderr[0] > 1 / math.sqrt(125)                 # 4.5 sigma apart: Birge widening
    agree = combine([[0.0] * 3, [0.01] * 3], [[0.1] * 3, [0.1] * 3])
    assert agree.stderr[0] == pytest.approx(0.1 / math.sqrt(2))


def test_probabilities_follow_the_margins():
    far = combine([[math.log(2.0), math.log(1.5), math.log(0.05)]], [[0.1, 0.1, 0.1]])
    p1, p2 = probabilities(far, DEFAULT_CONFIG)
    assert p1 > 0.99 and p2 < 0.01
    assert verdict_of(p1, p2)[0] == 'type1'
    edge = combine([[math.log(1.5), math.log(0.6), math.log(0.05)]], [[0.1, 0.1, 0.1]])
    assert probabilities(edge, DEFAULT_CONFIG)[0] == pytest.approx(0.5, abs=0.01)
    name, conf = verdict_of(0.2, 0.1)
    assert name == 'nominal' and conf == pytest.approx(0.8 * 0.9)


def test_collector_groups_wheels_and_gives_verdicts(calibration):
    items = (_pass('nominal', 'N1', calibration, 10) + _pass('type1', 'T1', calibration, 20, stamp_ns=10**9)
             + _pass('type2', 'T2', calibration, 30, stamp_ns=2 * 10**9))
    vs = verdicts_of(items, calibration, DEFAULT_CONFIG, 2.0)
    assert [(v.crossing_id, v.verdict, v.passages, v.wheels) for v in vs] == [
        ('N1', 'nominal', 2, 2), ('T1', 'type1', 2, 2), ('T2', 'type2', 2, 2)]
    assert all(0.5 < v.confidence <= 1.0 for v in vs)
    # the same stream with the number of wheels known gives the same verdicts, each at once
    col = CrossingCollector(calibration, DEFAULT_CONFIG, 2.0, wheels=2)
    at_once = [col.add(p, ev) for p, ev in items]
    assert [len(x) for x in at_once] == [0, 1, 0, 1, 0, 1]
    assert [x[0].confidence for x in at_once if x] == [v.confidence for v in vs]


def test_one_wheel_gives_less_confidence_than_two(calibration):
    both = verdicts_of(_pass('nominal', 'N1', calibration, 40), calibration, DEFAULT_CONFIG, 2.0)[0]
    one = verdicts_of(_pass('nominal', 'N1', calibration, 40)[:1], calibration, DEFAULT_CONFIG, 2.0)[0]
    assert one.verdict == both.verdict == 'nominal'
    assert one.passages == 1 and one.confidence <= both.confidence


def test_not_assessed_when_no_wheel_is(calibration):
    items = _pass('nominal', 'N1', calibration, 50, complete=False, flags=['missing_samples'])
    v = verdicts_of(items, calibration, DEFAULT_CONFIG, 2.0)[0]
    assert v.verdict == 'not_assessed' and v.confidence == 0.0 and v.level == 3 and v.passages == 0
    v = verdicts_of(_pass('nominal', 'N1', None, 50), None, DEFAULT_CONFIG, 2.0)[0]
    assert v.verdict == 'not_assessed'


def test_without_measured_scatter_the_thesis_repeatability_is_used(calibration):
    import dataclasses
    one_ref = Calibration({k: dataclasses.replace(m, n_references=2, band2_log_rms=None)
                           for k, m in calibration.models.items()}, DEFAULT_CONFIG)
    p, _ = _pass('nominal', 'N1', one_ref, 60)[0]
    from crossing_detector.crossing_verdict import wheel_sigmas
    assert wheel_sigmas(one_ref, p)[0] == pytest.approx(REPEATABILITY_LOG_SIGMA)


def test_state_over_runs_accumulates_and_dates_a_change(calibration, tmp_path):
    vs = []
    day = 86400 * 10**9
    for run in range(3):
        vs += verdicts_of(_pass('nominal', 'X', calibration, 70 + 2 * run, run_id=f'r{run}', stamp_ns=run * day),
                          calibration, DEFAULT_CONFIG, 2.0)
    for run in range(3, 5):
        vs += verdicts_of(_pass('type1', 'X', calibration, 70 + 2 * run, run_id=f'r{run}', stamp_ns=run * day),
                          calibration, DEFAULT_CONFIG, 2.0)
    db = tmp_path / 'h.sqlite'
    with CrossingStore(db, DEFAULT_CONFIG) as store:
        store.append_verdicts(vs)
        store.append_verdicts(vs[-1:])                      # a replayed run updates its row
        rows = store.verdicts()
        stored = store.states()
    assert len(rows) == 5
    (state,) = crossing_states(rows, DEFAULT_CONFIG)
    assert len(stored) == 1 and stored[0]['verdict'] == state.verdict and stored[0]['change_ns'] == state.change_ns
    assert stored[0]['confidence'] == pytest.approx(state.confidence) and stored[0]['runs'] == 5
    assert state.verdict == 'type1' and state.runs == 5 and state.runs_in_state == 2
    assert state.change_ns == 3 * day and state.change == 'nominal -> type1'
    assert state.trend_pct_per_30d > 0
    assert state.confidence > max(v.confidence for v in vs[3:]) - 1e-9


def _truth_and_assessments(calibration, tmp_path):
    items = _pass('nominal', 'N1', calibration, 80) + _pass('type1', 'T1', calibration, 90, stamp_ns=10**9)
    truth = {'scenario': 's', 'crossings': [{'id': 'N1', 'state': 'nominal'}, {'id': 'T1', 'state': 'type1'}],
             'impacts': [{'crossing_id': p.crossing_id, 'wheel': p.wheel, 'time_ns': p.stamp_ns,
                          'distance_from_nose_m': 0.25} for p, _ in items]}
    ass = [{'run_id': 'r1', 'crossing_id': p.crossing_id, 'wheel': p.wheel, 'stamp_ns': p.stamp_ns,
            'assessed': ev.assessed, 'type1_detected': ev.assessment.type1_detected,
            'type2_detected': ev.assessment.type2_detected, 'impact_distance_m': 0.26} for p, ev in items]
    cross = [v.to_json() for v in verdicts_of(items, calibration, DEFAULT_CONFIG, 2.0)]
    return truth, ass, cross


def test_score_counts_and_rejects_bad_input(calibration, tmp_path, capsys):
    truth, ass, cross = _truth_and_assessments(calibration, tmp_path)
    s = score(truth, ass, cross)
    assert s['passages_found'] == s['passages_expected'] == 4
    assert s['false_alarms'] == 0 and s['degraded_typed_right'] == 1 and s['nominal_crossings'] == 1
    assert s['per_wheel']['rear']['false_alarm_pct'] == 0.0
    assert s['impact_error_m']['mean'] == pytest.approx(0.01)
    with pytest.raises(ValueError, match='empty run'):
        score(truth, [], cross)
    with pytest.raises(ValueError, match='does not know'):
        score(truth, [dict(ass[0], crossing_id='ZZ')], None)
    shifted = [dict(a, stamp_ns=a['stamp_ns'] + 5 * 10**9) for a in ass]
    with pytest.raises(ValueError, match='truth does not match'):
        score(truth, shifted, None)
    paths = {}
    for name, obj in (('t', truth), ('a', []), ('c', cross)):
        paths[name] = tmp_path / f'{name}.json'
        paths[name].write_text(json.dumps(obj))
    assert score_main(['--truth', str(paths['t']), '--assessments', str(paths['a'])]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('crossing-score: error: assessments: empty run')


def test_report_leads_with_states_ranked_and_a_route_map(calibration, tmp_path):
    from crossing_detector.health_db import HealthDB, health_record
    from crossing_detector.report import build_report
    items = []
    for k, (kind, cid) in enumerate((('nominal', 'N1'), ('type1', 'T1'), ('nominal', 'N2'))):
        items += _pass(kind, cid, calibration, 100 + 3 * k, stamp_ns=k * 10**9, latitude_deg=52.0 + 0.001 * k,
                       longitude_deg=5.0)
    db = tmp_path / 'h.sqlite'
    with HealthDB(db) as h:
        for p, ev in items:
            h.append(health_record(p, ev, DEFAULT_CONFIG, 'test'))
    with CrossingStore(db) as store:
        store.append_verdicts(verdicts_of(items, calibration, DEFAULT_CONFIG, 2.0))
    text, stats = build_report(str(db), [])
    lead = text.index('Crossings by state and confidence')
    assert lead < text.index('Per-wheel passages')
    table = text[lead:text.index('route map')]
    assert table.index('T1') < table.index('N1') and table.index('T1') < table.index('N2')
    assert 'alt="route map of the crossings by state" src="data:image/png;base64,' in text
    assert text.count('alt="trend of') == 3
