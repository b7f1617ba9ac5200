"""Issue 10: the live chain (bridge -> localizer -> detector, recorder) as separate processes over
real DDS on the short route, scored against the scenario's truth, and the recorded bag replayed
through the batch path giving the live assessments. Runs the main job itself (`tools/demo.py
--scenario short`), so what the demo shows is what is tested."""
import json
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXPECTED = {   # thesis 5.3.3 verdicts per synthesized state: (type 1, type 2)
    'nominal': (False, False), 'type1': (True, None), 'type2': (None, True), 'repaired': (True, None)}


@pytest.fixture(scope='module')
def demo_run(tmp_path_factory):
    out = tmp_path_factory.mktemp('demo_short')
    proc = subprocess.run([sys.executable, str(ROOT / 'tools' / 'demo.py'), '--scenario', 'short',
                           '--out', str(out), '--rate', '0'], capture_output=True, text=True, timeout=900)
    return out, proc


def test_demo_on_the_short_route_succeeds_and_reports(demo_run):
    out, proc = demo_run
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['assessments_live'] == summary['db_rows_live'] > 0
    assert (out / 'report.html').stat().st_size > 10_000
    assert (out / 'live_bag' / 'metadata.yaml').exists()


def live_rows(out: Path) -> list[dict]:
    con = sqlite3.connect(out / 'crossing_health.sqlite')
    con.row_factory = sqlite3.Row
    return [dict(r) for r in con.execute("SELECT * FROM assessments WHERE run_id = 'live'")]


def test_every_impact_of_the_truth_is_assessed_with_the_right_verdict(demo_run):
    out, _ = demo_run
    truth = json.loads((out / 'live_truth.json').read_text())
    rows = live_rows(out)
    vertical = {c['name'] for c in truth['channels'] if c['axis'] == 'vertical'}
    for impact in truth['impacts']:
        channel = next(c for c in impact['channels'] if c in vertical)
        found = [r for r in rows if r['crossing_id'] == impact['crossing_id'] and r['channel_name'] == channel]
        assert len(found) == 1, (impact['crossing_id'], channel, len(found))
        r = found[0]
        assert r['direction'] == impact['direction'] and r['wheel'] == impact['wheel']
        assert r['assessed'] == 1 and r['calibration_state'] == 'ok', r['message']
        assert abs(r['speed_mps'] - impact['speed_mps']) < 0.3
        want1, want2 = EXPECTED[impact['state']]
        what = f"{impact['crossing_id']} {impact['state']} {impact['wheel']}: {r['message']}"
        if want1 is not None:
            assert bool(r['type1_detected']) == want1, what
        if want2 is not None:
            assert bool(r['type2_detected']) == want2, what
        assert (r['level'] == 0) == (impact['state'] == 'nominal'), what
    assert len(rows) == len(truth['impacts'])     # nothing invented (welds are not crossings)


def test_offline_replay_gives_the_live_assessments(demo_run):
    out, _ = demo_run
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['replay_total'] == len(live_rows(out))
    assert summary['replay_matched'] == summary['replay_total']


def test_live_crossing_verdicts_equal_the_batch_path(demo_run):
    """Issue 15: the detector node's crossing verdicts (crossings/health, stored per crossing) are
    those the batch path gives for the recorded bag, and each crossing's is right."""
    out, _ = demo_run
    con = sqlite3.connect(out / 'crossing_health.sqlite')
    con.row_factory = sqlite3.Row
    live = {r['crossing_id']: dict(r) for r in con.execute("SELECT * FROM crossing_verdicts WHERE run_id = 'live'")}
    replay = {v['crossing_id']: v for v in json.loads((out / 'replay_crossings.json').read_text())}
    truth = json.loads((out / 'live_truth.json').read_text())
    assert sorted(live) == sorted(replay) == sorted(c['id'] for c in truth['crossings'])
    for cid, v in replay.items():
        assert live[cid]['verdict'] == v['verdict'] and live[cid]['passages'] == v['passages'] == 2, cid
        # live and replay agree on SAWP to the demo's 0.1 %; near P = 0.5 that moves the confidence
        # by up to about 0.5 % (dP = phi(z) dz, dz = 0.001 / sigma with sigma ~ 0.15)
        assert abs(live[cid]['confidence'] - v['confidence']) < 0.01, cid
    state = {c['id']: c['state'] for c in truth['crossings']}
    for cid, v in replay.items():
        want = {'nominal': 'nominal', 'type1': 'type1', 'type2': 'type2', 'repaired': 'type1'}[state[cid]]
        assert want in v['verdict'].split('+') if want != 'nominal' else v['verdict'] == 'nominal', (cid, v['message'])
