"""The page's model: stale inputs are STALE (never OK), GPS sigma from the covariance, newest first."""
import math

from aba_status.status_model import StatusModel, assessment_dict, horizontal_sigma_m


def test_nothing_fresh_is_stale():
    m = StatusModel(agg_timeout_s=2.0, gps_timeout_s=3.0)
    s = m.snapshot(now_s=0.0)
    assert s['coach_level'] == 'STALE' and s['gps']['level'] == 'STALE' and s['recording'] is None
    m.set_rollup([{'name': '/coach', 'level': 0, 'message': 'all OK', 'values': {}},
                  {'name': '/coach/tacho_node', 'level': 0, 'message': 'ok', 'values': {'age_s': '0.3'}}], now_s=10.0)
    m.set_fix(0, 52.1, 5.1, 40.0, 1.5, 1_700_000_000_000_000_000, now_s=10.0)
    s = m.snapshot(now_s=11.0)
    assert s['coach_level'] == 'OK' and s['gps']['level'] == 'OK' and s['sensors'][0]['level'] == 'OK'
    s = m.snapshot(now_s=13.5)   # the aggregator and the receiver went quiet
    assert s['coach_level'] == 'STALE' and s['sensors'][0]['level'] == 'STALE' and s['gps']['level'] == 'STALE'
    assert 'aba-aggregator' in s['coach_message']


def test_no_fix_is_not_ok_and_has_no_position():
    m = StatusModel()
    m.set_fix(-1, math.nan, math.nan, math.nan, None, 0, now_s=0.0)
    g = m.snapshot(now_s=0.5)['gps']
    assert g['level'] == 'WARN' and not g['fixed'] and g['latitude_deg'] is None and g['status'] == 'no fix'


def test_sigma_from_covariance():
    assert math.isclose(horizontal_sigma_m([4.0, 0, 0, 0, 2.25, 0, 0, 0, 9.0], 2), 2.0)
    assert horizontal_sigma_m([0.0] * 9, 0) is None          # COVARIANCE_TYPE_UNKNOWN


def test_assessments_newest_first_bounded_and_give_the_run_id():
    m = StatusModel(max_assessments=3)
    for i in range(5):
        m.add_assessment(assessment_dict('r9', f'D{i}', i * 10**9, 'facing', 'rear', 'a1', 10.0, True, i % 4, 'x'))
    s = m.snapshot(now_s=0.0)
    assert [a['crossing_id'] for a in s['last_assessments']] == ['D4', 'D3', 'D2']
    assert s['assessments_total'] == 5 and s['run_id'] == 'r9' and s['last_assessments'][0]['level'] == 'OK'
    assert s['last_assessments'][0]['speed_kmh'] == 36.0
