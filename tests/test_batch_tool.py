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
    assert {r['crossing_id'] for r in rows if r['type2_detected']} == {'S3'}


def test_missing_register_is_a_clear_error(tmp_path):
    proc = subprocess.run(['crossing-batch', str(BAGS / 'sample_short_assessed')], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2
    assert 'no register' in proc.stderr
