"""aba-export on a recorded run (a bag laid out as aba-record writes it, the health database, the
profile it names): the bundle holds the run's passages, assessments and rows, the report and a
manifest with the files' hashes, and crossing-batch --recorded-passages on the bundle gives the
same assessments. Bad input: one line, exit code 2, nothing written or overwritten."""
import hashlib
import json
import sqlite3
import subprocess
import tarfile

import pytest
import yaml

from aba_acquisition.bag import BagWriter, bag_info, run_metadata
from crossing_detector.assess import DEFAULT_CONFIG
from crossing_detector.assessment_conv import assessment_to_msg
from crossing_detector.evaluation import evaluate
from crossing_detector.health_db import HealthDB, health_record
from crossing_detector.passage_conv import passage_to_msg
from synthetic_passages import nominal_calibration, synthetic_passage

T0_NS = 1_735_700_000_000_000_000
RUN = {'D1': 'nominal', 'D2': 'type1', 'D3': 'type2', 'D4': 'degraded'}
COMPARED = ('crossing_id', 'channel_name', 'stamp_ns', 'direction', 'wheel', 'assessed', 'level', 'message',
            'type1_detected', 'type2_detected', 'gamma', 'sawp_band1_at_impact', 'sawp_band2_at_impact')


def run_tool(*args) -> subprocess.CompletedProcess:
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=300)


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    """A run folder as aba-record leaves it, and the files of its profile."""
    tmp = tmp_path_factory.mktemp('run')
    cal = nominal_calibration()
    cal.save(tmp / 'calibration.yaml')
    (tmp / 'register.csv').write_text('id,type,lat,lon,heading_deg,nose_side,track\n' + ''.join(
        f'{c},54E1-1:9,52.10{i},5.10{i},45.0,left,1\n' for i, c in enumerate(RUN)))
    profile = tmp / 'profile.yaml'
    profile.write_text(yaml.safe_dump({
        'localizer_node': {'ros__parameters': {'register_path': str(tmp / 'register.csv'), 'run_id': 'r1'}},
        'detector_node': {'ros__parameters': {'calibration_file': str(tmp / 'calibration.yaml'),
                                              'db_path': str(tmp / 'health.sqlite')}},
        'aba_record': {'ros__parameters': {'output': str(tmp / 'run'), 'coach': 'coach-7', 'run_id': 'r1'}}}))
    with HealthDB(tmp / 'health.sqlite') as db:
        old = synthetic_passage('nominal', crossing_id='D1', run_id='r0', stamp_ns=T0_NS - 10**12)
        db.append(health_record(old, evaluate(old, cal, DEFAULT_CONFIG), DEFAULT_CONFIG, 'test'))   # another run
        with BagWriter(tmp / 'run', run_metadata(coach='coach-7', run_id='r1', params_files=[str(profile)])) as w:
            for j, (cid, kind) in enumerate(RUN.items()):
                p = synthetic_passage(kind, crossing_id=cid, run_id='r1', speed_mps=25.0 + j, seed=j,
                                      stamp_ns=T0_NS + j * 10**9)
                ev = evaluate(p, cal, DEFAULT_CONFIG)
                db.append(health_record(p, ev, DEFAULT_CONFIG, 'test'))
                w.write_cdr('/tacho', 'aba_msgs/msg/Tacho', b'\x00' * 64, p.stamp_ns - 1)   # a raw topic, left out
                w.write('crossings/passage', 'aba_msgs/msg/CrossingPassage', passage_to_msg(p), p.stamp_ns)
                w.write('crossings/assessment', 'aba_msgs/msg/CrossingAssessment',
                        assessment_to_msg(p, ev.assessment, ev.calibration_state, ev.level, ev.message,
                                          DEFAULT_CONFIG, 'test'), p.stamp_ns)
    return tmp


def rows(db) -> list[dict]:
    con = sqlite3.connect(db)
    con.row_factory = sqlite3.Row
    try:
        return [dict(r) for r in con.execute('SELECT * FROM assessments ORDER BY stamp_ns')]
    finally:
        con.close()


@pytest.fixture(scope='module')
def bundle(recorded):
    proc = run_tool('aba-export', recorded / 'run')
    assert proc.returncode == 0, proc.stderr
    assert 'of the raw bag' in proc.stdout
    return recorded / 'run_bundle'


def test_bundle_holds_the_run_and_a_manifest_with_hashes(recorded, bundle):
    m = json.loads((bundle / 'manifest.json').read_text())
    assert (m['run_id'], m['coach'], m['passages'], m['assessments'], m['health_rows']) == ('r1', 'coach-7', 4, 4, 4)
    assert not list(bundle.glob('health.sqlite-*'))             # no WAL files left by the report's reading
    for key, name in (('parameters', 'profile.yaml'), ('calibration', 'calibration.yaml'),
                      ('register', 'register.csv')):
        assert m[key]['sha256'] == hashlib.sha256((recorded / name).read_bytes()).hexdigest()
        assert (bundle / m[key]['file']).read_bytes() == (recorded / name).read_bytes()
    assert m['start_time_utc'] < m['end_time_utc'] and m['software_version']['detector'].startswith('crossing_detector')
    assert set(bag_info(bundle / 'passages').topics) == {'/crossings/passage', '/crossings/assessment'}
    stored = rows(bundle / 'health.sqlite')
    assert {r['run_id'] for r in stored} == {'r1'}             # the run's rows, not the previous run's
    original = [r for r in rows(recorded / 'health.sqlite') if r['run_id'] == 'r1']
    assert [{k: r[k] for k in COMPARED} for r in stored] == [{k: r[k] for k in COMPARED} for r in original]
    html = (bundle / 'report.html').read_text()
    assert all(c in html for c in RUN) and 'data:image/png;base64' in html
    assert not list(bundle.parent.glob('.run_bundle.partial-*'))


def test_reprocessing_the_bundle_gives_the_same_assessments(bundle, tmp_path):
    m = json.loads((bundle / 'manifest.json').read_text())
    out = tmp_path / 'again.json'
    proc = subprocess.run(m['reprocess'].split() + ['--json', str(out), '--quiet'], cwd=bundle,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    again = sorted(json.loads(out.read_text()), key=lambda r: r['stamp_ns'])
    stored = rows(bundle / 'health.sqlite')
    assert len(again) == len(stored) == 4
    for a, s in zip(again, stored):
        for k in COMPARED:
            assert a[k] == s[k] or (isinstance(s[k], float) and a[k] == pytest.approx(s[k], rel=1e-9)), (k, a[k], s[k])


def test_bad_input_one_line_nothing_overwritten(recorded, bundle, tmp_path):
    empty = tmp_path / 'no_bag'
    empty.mkdir()
    proc = run_tool('aba-export', empty)
    assert proc.returncode == 2 and 'no bag' in proc.stderr and proc.stderr.count('\n') == 1, proc.stderr
    assert not (tmp_path / 'no_bag_bundle').exists()
    before = {p: p.read_bytes() for p in bundle.rglob('*') if p.is_file()}
    proc = run_tool('aba-export', recorded / 'run', '--out', bundle)
    assert proc.returncode == 2 and 'exists: not overwritten' in proc.stderr and proc.stderr.count('\n') == 1
    assert {p: p.read_bytes() for p in bundle.rglob('*') if p.is_file()} == before
    proc = run_tool('aba-export', recorded / 'run', '--out', tmp_path / 'b2', '--db', tmp_path / 'nope.sqlite')
    assert proc.returncode == 2 and 'health database' in proc.stderr and not (tmp_path / 'b2').exists()


def test_archive_holds_the_same_bundle(recorded, bundle, tmp_path):
    target = tmp_path / 'r1.tar.gz'
    proc = run_tool('aba-export', recorded / 'run', '--out', target)
    assert proc.returncode == 0, proc.stderr
    with tarfile.open(target) as tar:
        names = set(tar.getnames())
        manifest = json.load(tar.extractfile('r1/manifest.json'))
    assert {'r1/health.sqlite', 'r1/report.html', 'r1/parameters.yaml', 'r1/passages'} <= names
    assert manifest['health_rows'] == 4 and manifest['run_id'] == 'r1'
    assert sorted(p.name for p in tmp_path.iterdir()) == ['r1.tar.gz']   # no temporary left
    before = target.read_bytes()
    proc = run_tool('aba-export', recorded / 'run', '--out', target)
    assert proc.returncode == 2 and 'exists: not overwritten' in proc.stderr and target.read_bytes() == before


def test_export_from_a_postgresql_store(recorded, tmp_path):
    """The health store by URL (issue 19): the run's rows come from PostgreSQL into the bundle."""
    from crossing_detector.pg_local import LocalPostgres
    with LocalPostgres() as pg:
        url = pg.create_database('export_source')
        with HealthDB(recorded / 'health.sqlite') as source, HealthDB(url) as target:
            for cid in source.crossing_ids():
                for record in source.history(cid):
                    target.append(record)
        proc = run_tool('aba-export', recorded / 'run', '--out', tmp_path / 'pg_bundle', '--db', url)
        assert proc.returncode == 0, proc.stderr
    m = json.loads((tmp_path / 'pg_bundle' / 'manifest.json').read_text())
    assert m['health_rows'] == 4 and m['health_db'].startswith('postgresql://')
    assert {r['run_id'] for r in rows(tmp_path / 'pg_bundle' / 'health.sqlite')} == {'r1'}
