"""System test: the real `detector_node` executable, fed CrossingPassage messages over DDS from this
process, answers with assessments, per-crossing diagnostics and health-database rows for the
nominal, type 1, type 2, incomplete and uncalibrated cases (thesis 5.3.3)."""
from __future__ import annotations

import math
import signal
import subprocess
import time
from pathlib import Path

import pytest
import rclpy
from aba_msgs.msg import CrossingAssessment, CrossingHealth, CrossingPassage
from diagnostic_msgs.msg import DiagnosticArray

from aba_acquisition.qos import EVENT_QOS
from crossing_detector.assess import DEFAULT_CONFIG, nominal_gamma
from crossing_detector.calibration import Calibration, ReferenceSample
from crossing_detector.health_db import HealthDB
from crossing_detector.passage_conv import passage_to_msg

from node_process import stop_node
from synthetic_passages import synthetic_passage

CONFIG_YAML = Path(__file__).resolve().parents[1] / 'config' / 'detector.yaml'
TIMEOUT_S = 60.0

CASES = {   # crossing id -> passage
    'X-nominal': dict(kind='nominal', speed_mps=27.0),
    'X-type1': dict(kind='type1', speed_mps=33.0),
    'X-type2': dict(kind='type2', speed_mps=25.0),
    'X-incomplete': dict(kind='type1', speed_mps=30.0, complete=False, flags=['missing_samples', 'clipped']),
    'X-uncalibrated': dict(kind='type1', speed_mps=30.0, crossing_type='60E1-1:12'),
}


def write_calibration(path: Path) -> None:
    samples = []
    for seed, v in enumerate((20.0, 25.0, 30.0, 35.0, 40.0)):
        p = synthetic_passage('nominal', speed_mps=v, seed=100 + seed)
        samples.append(ReferenceSample(p.crossing_type, p.direction, p.wheel, v,
                                       nominal_gamma(p.aba, p.sample_rate_hz, DEFAULT_CONFIG, p.impact_index)))
    Calibration.fit(samples, DEFAULT_CONFIG).save(path)


def spin_until(node, predicate, timeout_s: float = TIMEOUT_S) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        rclpy.spin_once(node, timeout_sec=0.1)
    return predicate()


@pytest.fixture(scope='module')
def detector(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('detector')
    cal = tmp / 'calibration.yaml'
    write_calibration(cal)
    db = tmp / 'health.sqlite'
    proc = subprocess.Popen(['detector_node', '--ros-args', '--params-file', str(CONFIG_YAML),
                             '-p', f'calibration_file:={cal}', '-p', f'db_path:={db}'],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    rclpy.init()
    node = rclpy.create_node('detector_test_client')
    got = {'assessments': [], 'statuses': [], 'health': []}
    node.create_subscription(CrossingAssessment, 'crossings/assessment',
                             lambda m: got['assessments'].append(m), EVENT_QOS)
    node.create_subscription(CrossingHealth, 'crossings/health', lambda m: got['health'].append(m), EVENT_QOS)
    node.create_subscription(DiagnosticArray, '/diagnostics', lambda m: got['statuses'].extend(m.status), 100)
    pub = node.create_publisher(CrossingPassage, 'crossings/passage', EVENT_QOS)
    try:
        assert spin_until(node, lambda: pub.get_subscription_count() > 0
                          and node.count_publishers('crossings/assessment') > 0), 'detector_node did not come up'
        yield node, pub, got, db, proc
    finally:
        node.destroy_node()
        rclpy.shutdown()
        stop_node(proc)


@pytest.fixture(scope='module')
def results(detector):
    node, pub, got, db, proc = detector
    for i, (cid, case) in enumerate(CASES.items()):
        case = dict(case)
        pub.publish(passage_to_msg(synthetic_passage(case.pop('kind'), crossing_id=cid, seed=i,
                                                     stamp_ns=1_700_000_000_000_000_000 + i, **case)))
    names = {f'{cid} leading wheel' for cid in CASES} | set(CASES)
    ok = spin_until(node, lambda: len(got['assessments']) >= len(CASES) and len(got['health']) >= len(CASES)
                    and names <= {s.name for s in got['statuses']})
    assert ok, f'got {len(got["assessments"])} assessments, {len(got["health"])} crossing verdicts, ' \
               f'statuses {sorted({s.name for s in got["statuses"]})}'
    assessments = {m.crossing_id: m for m in got['assessments']}
    statuses = {s.name.removesuffix(' leading wheel'): s for s in got['statuses'] if s.name.endswith(' leading wheel')}
    return assessments, statuses, got, db, proc


def test_one_crossing_verdict_per_crossing_drives_its_diagnostics(results):
    """Issue 15: crossings/health carries the crossing verdict (every wheel of the pass combined);
    the crossing's /diagnostics status (name = crossing id) is driven by it."""
    _, _, got, db, _ = results
    health = {m.crossing_id: m for m in got['health']}
    assert sorted(m.crossing_id for m in got['health']) == sorted(CASES)
    assert {cid: m.verdict for cid, m in health.items()} == {
        'X-nominal': 'nominal', 'X-type1': 'type1', 'X-type2': 'type2', 'X-incomplete': 'not_assessed',
        'X-uncalibrated': 'not_assessed'}
    for cid in ('X-nominal', 'X-type1', 'X-type2'):
        assert 0.5 < health[cid].confidence <= 1.0 and health[cid].passages == 1
    assert health['X-incomplete'].confidence == 0.0 and health['X-incomplete'].level == CrossingHealth.STALE
    crossing_status = {s.name: s for s in got['statuses'] if s.name in CASES}
    for cid, m in health.items():
        assert crossing_status[cid].level == bytes([m.level]) and crossing_status[cid].message == m.message
        assert values(crossing_status[cid])['verdict'] == m.verdict
    from crossing_detector.crossing_db import CrossingStore
    with CrossingStore(db) as store:
        assert sorted(r['crossing_id'] for r in store.verdicts()) == sorted(CASES)


def values(status) -> dict:
    return {kv.key: kv.value for kv in status.values}


def test_every_passage_answered_once(results):
    assessments, statuses, got, _, _ = results
    assert sorted(m.crossing_id for m in got['assessments']) == sorted(CASES)
    for cid, s in statuses.items():
        assert s.hardware_id == cid
        assert s.level == bytes([assessments[cid].level])
        assert s.message == assessments[cid].message


def test_nominal_is_ok(results):
    a, s, *_ = results
    m = a['X-nominal']
    assert m.assessed and m.level == CrossingAssessment.OK
    assert m.calibration_state == CrossingAssessment.CALIBRATION_OK
    assert not m.type1_detected and not m.type2_detected
    assert 0.8 < m.sawp_band1_at_impact < 1.25 and m.sawp_band2_at_impact < 0.6
    assert len(m.sawp_band1) == len(m.sawp_band2) == len(m.distance_m) > 0
    v = values(s['X-nominal'])
    assert v['type1_detected'] == 'False' and v['direction'] == 'facing' and v['wheel'] == 'leading'
    assert float(v['speed_mps']) == pytest.approx(27.0)
    assert float(v['sawp_band1_at_impact']) == pytest.approx(m.sawp_band1_at_impact, rel=1e-5)


def test_type1_is_error_with_severity(results):
    a, s, *_ = results
    m = a['X-type1']
    assert m.assessed and m.type1_detected and not m.type2_detected
    assert m.sawp_band1_at_impact >= 1.0 and m.sawp_band2_at_impact >= 0.6
    assert m.type1_severity >= 2.0 and m.level == CrossingAssessment.ERROR
    v = values(s['X-type1'])
    assert v['type1_detected'] == 'True' and float(v['type1_severity']) == pytest.approx(m.type1_severity, rel=1e-5)


def test_type2_is_located(results):
    a, s, *_ = results
    m = a['X-type2']
    assert m.assessed and m.type2_detected and not m.type1_detected
    assert m.level in (CrossingAssessment.WARN, CrossingAssessment.ERROR)
    assert len(m.type2_indices) == 1
    # the second 550 Hz burst is 30 ms after the impact at 25 m/s: 0.75 m further along
    assert m.type2_distances_m[0] - m.distance_m[m.impact_index] == pytest.approx(0.75, abs=0.1)
    assert values(s['X-type2'])['type2_locations_m'] == f'{m.type2_distances_m[0]:.3f}'


def test_incomplete_says_so_and_is_not_ok(results):
    a, s, *_ = results
    m = a['X-incomplete']
    assert not m.assessed and m.level != CrossingAssessment.OK
    assert m.message == 'incomplete: missing_samples, clipped'
    assert not m.type1_detected and math.isnan(m.sawp_band1_at_impact) and len(m.sawp_band1) == 0
    assert values(s['X-incomplete'])['flags'] == 'missing_samples clipped'


def test_uncalibrated_type_is_not_calibrated_never_ok(results):
    a, s, *_ = results
    m = a['X-uncalibrated']
    assert not m.assessed and m.level == CrossingAssessment.STALE
    assert m.calibration_state == CrossingAssessment.CALIBRATION_MISSING
    assert m.message.startswith('not calibrated') and not m.type1_detected
    assert values(s['X-uncalibrated'])['calibration_state'] == 'missing'


def test_own_health_and_database(results, detector):
    _, _, got, db, proc = results
    node = detector[0]
    assert spin_until(node, lambda: any(st.name == 'detector_node: detector' and
                                        values(st).get('db_rows') == str(len(CASES)) for st in got['statuses']))
    own = [st for st in got['statuses'] if st.name == 'detector_node: detector'][-1]
    assert own.level == bytes([0]) and values(own)['db_errors'] == '0'
    with HealthDB(db) as h:
        assert h.count() == len(CASES)
        t1 = h.history('X-type1')[0]
        assert t1.type1_detected is True and t1.level == CrossingAssessment.ERROR and t1.gamma > 0
        assert h.history('X-uncalibrated')[0].calibration_state == 'missing'
        assert h.history('X-incomplete')[0].assessed is False
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=15) == 0


def test_bad_parameter_stops_node_with_its_name(tmp_path):
    proc = subprocess.run(['detector_node', '--ros-args', '-p', 'band1_hz:=[350.0, 230.0]',
                           '-p', f'db_path:={tmp_path / "h.sqlite"}'],
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2
    assert 'band1_hz' in proc.stderr
    proc = subprocess.run(['detector_node', '--ros-args', '-p', f'calibration_file:={tmp_path / "none.yaml"}'],
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2 and 'none.yaml' in proc.stderr
