"""crossing-batch over the shipped sample bag: the re-assessment of its recorded passages equals
the assessments stored beside them, read back by an independent library (rosbags)."""
import json
import subprocess
from pathlib import Path

from rosbags.highlevel import AnyReader

from aba_acquisition.bag import typestore

BAGS = Path(__file__).resolve().parents[1] / 'bags'


def stored_assessments() -> dict:
    out = {}
    with AnyReader([BAGS / 'sample_short_assessed'], default_typestore=typestore()) as reader:
        conns = [c for c in reader.connections if c.topic == '/crossings/assessment']
        for conn, _, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, conn.msgtype)
            out[(m.crossing_id, m.channel_name)] = m
    return out


def test_recorded_passages_reassessed_equal_the_stored_assessments(tmp_path):
    out = tmp_path / 'a.json'
    proc = subprocess.run(['crossing-batch', str(BAGS / 'sample_short_assessed'), '--recorded-passages',
                           '--calibration', str(BAGS / 'sample_short_calibration.yaml'), '--json', str(out),
                           '--db', str(tmp_path / 'h.sqlite')], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    rows = json.loads(out.read_text())
    stored = stored_assessments()
    assert len(rows) == len(stored) == 6
    for r in rows:
        m = stored[(r['crossing_id'], r['channel_name'])]
        assert r['level'] == m.level and r['type1_detected'] == m.type1_detected
        assert r['type2_detected'] == m.type2_detected
        assert abs(r['sawp_band1_at_impact'] - m.sawp_band1_at_impact) < 1e-9
    assert 'S2' in proc.stdout and 'YES' in proc.stdout          # the printed health table
    assert {r['crossing_id'] for r in rows if r['type1_detected']} >= {'S2'}
    # S2 (type 1, trailing, 38 km/h): its leading wheel also shows a second band-2 position in the
    # FE model of issue 21 (docs/fe-model.md); the crossing verdict stays type 1 (next test)
    assert {r['crossing_id'] for r in rows if r['type2_detected']} in ({'S3'}, {'S2', 'S3'})
    assert not any(r['type1_detected'] or r['type2_detected'] for r in rows if r['crossing_id'] == 'S1')


def test_missing_register_is_a_clear_error(tmp_path):
    proc = subprocess.run(['crossing-batch', str(BAGS / 'sample_short_assessed')], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2
    assert 'no register' in proc.stderr


def test_crossing_verdicts_one_per_crossing_with_confidence(tmp_path):
    """Issue 15: --crossings-json, one object per (run, crossing) passed, both wheels combined."""
    out = tmp_path / 'c.json'
    proc = subprocess.run(['crossing-batch', str(BAGS / 'sample_short_assessed'), '--recorded-passages',
                           '--calibration', str(BAGS / 'sample_short_calibration.yaml'), '--crossings-json', str(out),
                           '--quiet'], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    verdicts = json.loads(out.read_text())
    assert sorted(v['crossing_id'] for v in verdicts) == ['S1', 'S2', 'S3']
    for v in verdicts:
        assert {'run_id', 'crossing_id', 'verdict', 'confidence', 'passages'} <= set(v)
        assert v['passages'] == 2 and 0.5 < v['confidence'] <= 1.0
    by_id = {v['crossing_id']: v['verdict'] for v in verdicts}
    assert by_id['S1'] == 'nominal' and 'type1' in by_id['S2'] and 'type2' in by_id['S3']


def test_an_empty_run_is_an_error_not_an_empty_result(tmp_path):
    proc = subprocess.run(['crossing-batch', str(BAGS / 'sample_synthetic'), '--recorded-passages', '--quiet',
                           '--crossings-json', str(tmp_path / 'c.json')], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    assert 'no crossing passage in the input' in proc.stderr
    assert not (tmp_path / 'c.json').exists()
