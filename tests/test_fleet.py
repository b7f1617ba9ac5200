"""crossing-fleet over an archive of simulated runs (the shipped short scenario with other seeds):
the batch input path gives the passages of the per-message path; SQLite with 1 and 2 workers and
a real PostgreSQL server (started here) with 2 workers give the same wheel and crossing histories
(verdicts per run, states over runs); reprocessing adds nothing; a bag that is not one, a damaged
bag, a register that does not match and unreachable services are reported per run or as one-line
errors while the rest of the archive is processed; `diff` lists what a version changed. The
archive mixes the bag layouts: short-2.mcap is rewritten as the recorder wrote bags before ABA
blocks had chunks of their own."""
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'src' / 'crossing_detector' / 'test'))
from sim_bag import write_old_layout  # noqa: E402  (the detector tests' old-layout writer)
SCENARIO = ROOT / 'src' / 'crossing_sim_bridge' / 'config' / 'scenario_short.yaml'
CALIBRATION = ROOT / 'bags' / 'sample_short_calibration.yaml'
RUNS = 3


@pytest.fixture(scope='module')
def archive(tmp_path_factory):
    """coachA/short-1 (rosbag2 dir), coachA/short-2.mcap (old layout), coachB/short-3 and the register."""
    tmp = tmp_path_factory.mktemp('fleet')
    bags = []
    for i in range(1, RUNS + 1):
        scenario = tmp / f'run{i}.yaml'
        scenario.write_text(f'base: {SCENARIO}\nname: short-{i}\nseed: {100 + i}\n'
                            f'start_time: "2026-03-0{i}T10:00:00Z"\n')
        bag = tmp / 'archive' / ('coachA' if i < 3 else 'coachB') / (f'short-{i}.mcap' if i == 2 else f'short-{i}')
        bag.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run(['crossing-sim', 'route', str(scenario), '--bag', str(bag), '--register', str(tmp / 'reg.csv'),
                        '--truth', str(tmp / f'truth-{i}.json'), '--cache-dir', str(tmp / 'cache')],
                       check=True, capture_output=True, timeout=600)
        if i == 2:
            write_old_layout(bag, bag.with_suffix('.old'))
            bag.with_suffix('.old').replace(bag)
        bags.append(bag)
    return tmp, bags


def test_the_archive_mixes_both_bag_layouts(archive):
    """What the agreement tests below run over: short-2 without ABA index records (older bags),
    the others with them."""
    from mcap.reader import make_reader
    from aba_acquisition.bag.block_index import BLOCK_INDEX_NAME
    _, bags = archive

    def indexed(bag):
        files = [bag] if bag.suffix == '.mcap' else sorted(bag.glob('*.mcap'))
        with open(files[0], 'rb') as f:
            return any(m.name == BLOCK_INDEX_NAME for m in make_reader(f).iter_metadata())
    assert [indexed(b) for b in bags] == [True, False, True]


def fleet(*args, timeout=600):
    return subprocess.run(['crossing-fleet', *map(str, args)], capture_output=True, text=True, timeout=timeout)


def histories(url):
    """Every stored row of the archive's wheel passages, crossing verdicts and crossing states."""
    from crossing_detector.crossing_db import CrossingStore
    from crossing_detector.health_db import HealthDB
    with HealthDB(url) as db:
        store = CrossingStore(db)
        return ({c: db.history(c) for c in db.crossing_ids()}, store.verdicts(), store.states())


def test_batch_input_path_gives_the_per_message_passages(archive):
    from aba_acquisition.bag import decode, normalize_topic, read_messages
    from crossing_detector.batch import localize_bag
    from crossing_detector.localizer import Localizer
    from crossing_detector.localizer_input import TOPICS, handle
    from crossing_detector.register import load_register
    tmp, bags = archive
    register = load_register(tmp / 'reg.csv')
    kind_of = {normalize_topic(topic): kind for kind, (topic, _) in TOPICS.items()}
    core = Localizer(register)
    reference = []
    for m in read_messages(bags[0], topics=list(kind_of)):          # today's path: every message decoded
        reference += handle(core, kind_of[m.topic], decode(m.msgtype, m.cdr))
    reference += core.flush()
    fast = localize_bag(bags[0], register)
    assert len(fast) == len(reference) == 6
    for p, q in zip(reference, fast):
        for name in p.__dataclass_fields__:
            a, b = getattr(p, name), getattr(q, name)
            assert (np.array_equal(a, b) if isinstance(a, np.ndarray) else a == b), name


def test_sqlite_and_postgres_with_one_and_two_workers_agree(archive, tmp_path):
    from crossing_detector.pg_local import LocalPostgres
    tmp, bags = archive
    common = ['--register', tmp / 'reg.csv', '--calibration', CALIBRATION]
    stored = {}
    for name, workers in (('sqlite1', 1), ('sqlite2', 2)):
        url = tmp_path / f'{name}.sqlite'
        proc = fleet(tmp / 'archive', *common, '--db', url, '--workers', workers)
        assert proc.returncode == 0, proc.stderr
        assert proc.stderr.count('6 passages (') == RUNS and proc.stderr.count('3 crossing verdicts (') == RUNS
        assert f'{RUNS} done (0 from damaged bags), 0 skipped, 0 failed' in proc.stderr
        assert proc.stderr.endswith('crossing states in the store: 3 crossings (1 nominal, 1 type1, 1 type2)\n')
        stored[name] = histories(url)
    with LocalPostgres() as pg:
        url = pg.create_database('fleet')
        two = fleet(tmp / 'archive', *common, '--db', url, '--workers', 2)
        assert two.returncode == 0, two.stderr
        stored['postgresql2'] = histories(url)
        report = subprocess.run(['crossing-report', '--db', url, '--out', str(tmp_path / 'r.html')],
                                capture_output=True, text=True, timeout=300)   # the report reads the server too
        assert report.returncode == 0 and report.stdout.startswith('3 crossings ('), report.stderr
        assert 'Crossings by state and confidence' in (tmp_path / 'r.html').read_text()
    assert stored['sqlite1'] == stored['sqlite2'] == stored['postgresql2']
    wheels, verdicts, states = stored['sqlite1']
    assert sum(len(v) for v in wheels.values()) == 6 * RUNS
    assert {r.run_id for v in wheels.values() for r in v} == {f'short-{i}' for i in range(1, RUNS + 1)}
    assert any(r.type2_detected for r in wheels['S3'])              # the type-2 crossing found in the runs
    assert len(verdicts) == 3 * RUNS and {v['crossing_id'] for v in verdicts} == {'S1', 'S2', 'S3'}
    assert all(v['passages'] == v['wheels'] == 2 for v in verdicts)   # both wheels of each pass combined
    by_id = {s['crossing_id']: s for s in states}
    assert sorted(by_id) == ['S1', 'S2', 'S3'] and all(s['runs'] == RUNS for s in states)
    assert by_id['S1']['verdict'] == 'nominal' and 'type1' in by_id['S2']['verdict']
    assert 'type2' in by_id['S3']['verdict']
    assert all(s['trend_pct_per_30d'] is not None and s['latest_run'] == f'short-{RUNS}' for s in states)


def test_an_existing_dask_cluster_by_address_and_reprocessing_adds_nothing(archive, tmp_path):
    from distributed import LocalCluster
    tmp, bags = archive
    db = tmp_path / 'h.sqlite'
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        proc = fleet(bags[2], '--register', tmp / 'reg.csv', '--db', db, '--scheduler', cluster.scheduler_address)
        before = histories(db)
        again = fleet(bags[2], '--register', tmp / 'reg.csv', '--db', db, '--scheduler', cluster.scheduler_address)
    assert proc.returncode == 0, proc.stderr
    assert f'1 runs on 1 Dask workers ({cluster.scheduler_address})' in proc.stderr
    assert '1 done (0 from damaged bags), 0 skipped, 0 failed; 6 passages, 3 crossing verdicts' in proc.stderr
    assert again.returncode == 0 and '0 done (0 from damaged bags), 1 skipped' in again.stderr
    assert 'crossing states in the store: 3 crossings (3 not_assessed)' in again.stderr   # no calibration given
    assert histories(db) == before and len(before[1]) == 3 and len(before[2]) == 3


def damage_at(bag: Path, time_ns: int) -> None:
    """Overwrite 4 kB in the middle of the ABA chunk holding `time_ns` (found with the mcap library):
    a chunk a crossing window reads (one that no window opens is not reported by the batch tools,
    docs/recording.md, so the middle of the file would test the layout, not the reporting)."""
    from mcap.reader import make_reader
    file = max(bag.glob('*.mcap'), key=lambda f: f.stat().st_size) if bag.is_dir() else bag
    with open(file, 'rb') as f:
        summary = make_reader(f).get_summary()
    (chunk,) = [c for c in summary.chunk_indexes if c.message_start_time <= time_ns <= c.message_end_time
                and any(summary.channels[i].topic == '/aba/raw' for i in c.message_index_offsets)]
    data = bytearray(file.read_bytes())
    offset = chunk.chunk_start_offset + chunk.chunk_length // 2
    data[offset:offset + 4096] = np.random.default_rng(7).integers(0, 256, 4096, dtype=np.uint8).tobytes()
    file.write_bytes(bytes(data))


def test_bad_inputs_are_reported_and_the_rest_processed(archive, tmp_path):
    from crossing_detector.health_db import HealthDB
    tmp, bags = archive
    arch = tmp_path / 'arch'
    shutil.copytree(bags[0], arch / 'good')
    (arch / 'corrupt.mcap').write_bytes(b'not a bag at all' * 100)
    shutil.copy(bags[1], arch / 'copy-of-short-2.mcap')         # two bags, one run id: both named
    shutil.copy(bags[1], arch / 'short-2.mcap')
    shutil.copytree(bags[2], arch / 'damaged')                   # short-3 with a chunk destroyed
    first_impact = json.loads((tmp / 'truth-3.json').read_text())['impacts'][0]['time_ns']
    damage_at(arch / 'damaged', first_impact)
    db = tmp_path / 'h.sqlite'
    proc = fleet(arch, '--register', tmp / 'reg.csv', '--db', db, '--workers', 1)
    assert proc.returncode == 1
    assert '3 done (1 from damaged bags), 1 skipped, 1 failed' in proc.stderr   # 1 worker: 2nd short-2 comes later
    assert "skipped, warning: run id 'short-2' was processed from another bag" in proc.stderr
    (line,) = [ln for ln in proc.stderr.splitlines() if 'FAILED' in ln]
    assert 'corrupt.mcap' in line and 'not an MCAP file' in line
    (line,) = [ln for ln in proc.stderr.splitlines() if 'DAMAGED' in ln]     # which run, what was lost
    assert line.startswith('[') and ' short-3: ' in line and 'damaged chunk(s) skipped' in line
    assert re.search(r'\(\d+ bytes, (at least )?\d+ messages\)', line) and str(arch / 'damaged') in line
    with HealthDB(db) as h:
        runs = {r['run_id']: r for r in h.runs()}
        assert runs['short-3']['damage'] and 'damaged chunk(s) skipped' in runs['short-3']['damage']
        assert runs['short-1']['damage'] == runs['short-2']['damage'] == ''
        assert runs['short-3']['crossings'] >= 1 and runs['short-1']['crossings'] == 3
    far = tmp_path / 'far.csv'                                   # the register of another line, 100 km off
    rows = (tmp / 'reg.csv').read_text().splitlines()
    header = rows[0].split(',')
    lat = header.index('lat')
    far.write_text('\n'.join([rows[0]] + [','.join(str(float(v) + 1.0) if k == lat else v
                                                      for k, v in enumerate(r.split(','))) for r in rows[1:]]) + '\n')
    proc = fleet(arch / 'good', bags[1], '--register', far, '--db', db, '--workers', 1)
    assert proc.returncode == 1 and proc.stderr.count('register does not match the run') == 2   # per run
    assert 'short-1: FAILED: register does not match' in proc.stderr and '0 done' in proc.stderr
    km = float(re.search(r'stays ([\d.]+) km from every crossing', proc.stderr).group(1))
    assert 105 < km < 118                                      # 1 degree of latitude: 111 km
    proc = fleet(arch, '--register', tmp / 'reg.csv', '--db', db, '--scheduler', 'tcp://127.0.0.1:9',
                 '--connect-timeout-s', 2)
    assert proc.returncode == 2 and proc.stderr.count('\n') == 1 and 'unreachable' in proc.stderr
    proc = fleet(arch, '--register', tmp / 'reg.csv', '--db', 'postgresql://fleet@127.0.0.1:9/x', '--workers', 1)
    assert proc.returncode == 2 and proc.stderr.count('\n') == 1 and '127.0.0.1' in proc.stderr


def test_diff_lists_what_another_version_changed(archive, tmp_path):
    tmp, bags = archive
    db = tmp_path / 'h.sqlite'
    common = ['--register', tmp / 'reg.csv', '--calibration', CALIBRATION, '--db', db, '--workers', 1]
    assert fleet(bags[0], *common).returncode == 0
    # the same run with a type 2 threshold (thesis 0.3) no band-2 candidate reaches: S3's passages and
    # S2's leading one (type 1 + a second band-2 position in this model) change, S3's verdict only
    params = tmp_path / 'thresholds.yaml'
    params.write_text('detector_node:\n  ros__parameters:\n    type2_band2_threshold: 30.0\n')
    assert fleet(bags[0], *common, '--params', params, '--version-tag', 'type2-30').returncode == 0
    from crossing_detector import SOFTWARE_VERSION
    proc = fleet('diff', '--db', db, '--from', SOFTWARE_VERSION, '--to', SOFTWARE_VERSION + '+type2-30')
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].startswith('3 passages changed') and lines[1].startswith('run\tcrossing\tchannel')
    assert sorted(ln.split('\t')[1] for ln in lines[2:5]) == ['S2', 'S3', 'S3']
    assert all(ln.startswith('short-1\t') and '\tyes -> no\t' in ln for ln in lines[2:5])
    # S2's verdict stays type 1 (only its confidence rises without the type-2 candidate); S3 changes
    assert lines[5].startswith('2 crossing verdicts changed') and lines[6].startswith('run\tcrossing\ttime_ns')
    assert lines[7].startswith('short-1\tS2\t') and '\ttype1 -> type1\t' in lines[7]
    assert lines[8].startswith('short-1\tS3\t') and '\ttype2 -> nominal\t' in lines[8]   # S1 unchanged
    assert lines[9].startswith('2 crossing states changed') and lines[11].startswith('S2\ttype1 -> type1\t')
    assert lines[12].startswith('S3\ttype2 -> nominal\t') and len(lines) == 13
    proc = fleet('diff', '--db', db, '--from', 'nope', '--to', SOFTWARE_VERSION)
    assert proc.returncode == 2 and "no assessments of software version 'nope'" in proc.stderr


def test_process_run_reports_what_it_could_not_assess(archive, tmp_path):
    """In-process (the Dask task itself): a run without GPS fixes and passages is a per-run error
    that stores nothing; a truncated bag (killed recording) is processed and says what was lost."""
    from aba_acquisition.bag import BagWriter, read_messages
    from crossing_detector.cli_batch import load_settings
    from crossing_detector.fleet import make_job, process_run
    from crossing_detector.health_db import HealthDB
    from crossing_detector.register import load_register
    tmp, bags = archive
    st = load_settings(None, str(tmp / 'reg.csv'), str(CALIBRATION))
    job = make_job(st, load_register(st.register_path), str(tmp_path / 'h.sqlite'))
    nofix = tmp_path / 'nofix.mcap'
    with BagWriter(nofix) as w:
        for m in read_messages(bags[1]):
            if not m.topic.endswith('/fix'):
                w.write_cdr(m.topic, m.msgtype, m.cdr, m.log_time_ns)
    r = process_run(nofix, job)
    assert r.status == 'failed' and r.error.startswith('no passage and no valid GPS fix in the run')
    cut = tmp_path / 'cut.mcap'
    data = bags[1].read_bytes()
    cut.write_bytes(data[:int(len(data) * 0.6)])
    r = process_run(cut, job)
    assert r.status == 'done' and 'cut.mcap: truncated at byte' in r.damage and 0 < r.passages < 6
    with HealthDB(job.db_url) as db:
        (run,) = db.runs()
        assert run['bag'] == str(cut) and run['damage'] == r.damage and run['passages'] == r.passages
