"""crossing-fleet over an archive of simulated runs (the shipped short scenario with other seeds):
the batch input path gives the passages of the per-message path; SQLite with 1 worker and a real
PostgreSQL server (started here) with 2 workers give the same crossing histories; reprocessing
adds nothing; a corrupt bag, a register that does not match and unreachable services are
one-line errors while the rest of the archive is processed; `diff` lists what a version changed."""
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / 'src' / 'crossing_sim_bridge' / 'config' / 'scenario_short.yaml'
CALIBRATION = ROOT / 'bags' / 'sample_short_calibration.yaml'
RUNS = 3


@pytest.fixture(scope='module')
def archive(tmp_path_factory):
    """coachA/short-1 (rosbag2 dir), coachA/short-2.mcap, coachB/short-3 and the register."""
    tmp = tmp_path_factory.mktemp('fleet')
    bags = []
    for i in range(1, RUNS + 1):
        scenario = tmp / f'run{i}.yaml'
        scenario.write_text(f'base: {SCENARIO}\nname: short-{i}\nseed: {100 + i}\n'
                            f'start_time: "2026-03-0{i}T10:00:00Z"\n')
        bag = tmp / 'archive' / ('coachA' if i < 3 else 'coachB') / (f'short-{i}.mcap' if i == 2 else f'short-{i}')
        bag.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run(['crossing-sim', 'route', str(scenario), '--bag', str(bag), '--register', str(tmp / 'reg.csv'),
                        '--cache-dir', str(tmp / 'cache')], check=True, capture_output=True, timeout=600)
        bags.append(bag)
    return tmp, bags


def fleet(*args, timeout=600):
    return subprocess.run(['crossing-fleet', *map(str, args)], capture_output=True, text=True, timeout=timeout)


def histories(url):
    from crossing_detector.health_db import HealthDB
    with HealthDB(url) as db:
        return {c: [(r.run_id, r.channel_name, r.stamp_ns, r.level, r.type1_detected, r.type2_detected,
                     r.sawp_band1_at_impact, r.sawp_band2_at_impact) for r in db.history(c)]
                for c in db.crossing_ids()}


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


def test_sqlite_one_worker_and_postgres_two_workers_agree(archive, tmp_path):
    from crossing_detector.pg_local import LocalPostgres
    tmp, bags = archive
    common = ['--register', tmp / 'reg.csv', '--calibration', CALIBRATION]
    sqlite = tmp_path / 'fleet.sqlite'
    one = fleet(tmp / 'archive', *common, '--db', sqlite, '--workers', 1)
    assert one.returncode == 0, one.stderr
    assert one.stderr.count('6 passages (') == RUNS and f'{RUNS} done, 0 skipped, 0 failed' in one.stderr
    again = fleet(tmp / 'archive', *common, '--db', sqlite, '--workers', 2)   # idempotent
    assert again.returncode == 0 and f'0 done, {RUNS} skipped' in again.stderr
    with LocalPostgres() as pg:
        url = pg.create_database('fleet')
        two = fleet(tmp / 'archive', *common, '--db', url, '--workers', 2)
        assert two.returncode == 0, two.stderr
        h_pg = histories(url)
        report = subprocess.run(['crossing-report', '--db', url, '--out', str(tmp_path / 'r.html')],
                                capture_output=True, text=True, timeout=300)   # the report reads the server too
        assert report.returncode == 0 and report.stdout.startswith('3 crossings ('), report.stderr
    h_sqlite = histories(sqlite)
    assert h_sqlite == h_pg
    assert sum(len(v) for v in h_sqlite.values()) == 6 * RUNS
    assert {r[0] for v in h_sqlite.values() for r in v} == {f'short-{i}' for i in range(1, RUNS + 1)}
    assert any(r[5] for r in h_sqlite['S3'])                     # the type-2 crossing found in the runs


def test_an_existing_dask_cluster_by_address(archive, tmp_path):
    from distributed import LocalCluster
    tmp, bags = archive
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        proc = fleet(bags[2], '--register', tmp / 'reg.csv', '--db', tmp_path / 'h.sqlite',
                     '--scheduler', cluster.scheduler_address)
    assert proc.returncode == 0, proc.stderr
    assert f'1 runs on 1 Dask workers ({cluster.scheduler_address})' in proc.stderr
    assert '1 done, 0 skipped, 0 failed; 6 passages' in proc.stderr


def test_bad_inputs_are_reported_and_the_rest_processed(archive, tmp_path):
    tmp, bags = archive
    arch = tmp_path / 'arch'
    shutil.copytree(bags[0], arch / 'good')
    (arch / 'corrupt.mcap').write_bytes(b'not a bag at all' * 100)
    shutil.copy(bags[1], arch / 'copy-of-short-2.mcap')         # two bags, one run id: both named
    shutil.copy(bags[1], arch / 'short-2.mcap')
    db = tmp_path / 'h.sqlite'
    proc = fleet(arch, '--register', tmp / 'reg.csv', '--db', db, '--workers', 1)
    assert proc.returncode == 1
    assert '2 done, 1 skipped, 1 failed' in proc.stderr       # 1 worker: the second short-2 comes later
    assert "skipped, warning: run id 'short-2' was processed from another bag" in proc.stderr
    (line,) = [ln for ln in proc.stderr.splitlines() if 'FAILED' in ln]
    assert 'corrupt.mcap' in line and 'not an MCAP file' in line
    far = tmp_path / 'far.csv'                                   # the register of another line, 100 km off
    rows = (tmp / 'reg.csv').read_text().splitlines()
    header = rows[0].split(',')
    lat = header.index('lat')
    far.write_text('\n'.join([rows[0]] + [','.join(str(float(v) + 1.0) if k == lat else v
                                                      for k, v in enumerate(r.split(','))) for r in rows[1:]]) + '\n')
    proc = fleet(arch / 'good', '--register', far, '--db', db, '--workers', 1)
    assert proc.returncode == 1 and 'register does not match the run' in proc.stderr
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
    assert fleet(bags[0], '--register', tmp / 'reg.csv', '--calibration', CALIBRATION, '--db', db,
                 '--workers', 1).returncode == 0
    # the same run without calibration: nothing assessed, every level changes
    assert fleet(bags[0], '--register', tmp / 'reg.csv', '--calibration', '', '--db', db, '--workers', 1,
                 '--version-tag', 'uncalibrated').returncode == 0
    from crossing_detector import SOFTWARE_VERSION
    proc = fleet('diff', '--db', db, '--from', SOFTWARE_VERSION, '--to', SOFTWARE_VERSION + '+uncalibrated')
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].startswith('6 passages changed') and len(lines) == 2 + 6
    assert all('short-1' in ln and '-> absent' not in ln for ln in lines[2:])
    assert all('-> STALE' in ln for ln in lines[2:])             # not assessed without calibration
    assert any('ERROR -> STALE\tyes -> -' in ln for ln in lines[2:])   # S2's type 1 verdict is gone
    proc = fleet('diff', '--db', db, '--from', 'nope', '--to', SOFTWARE_VERSION)
    assert proc.returncode == 2 and "no assessments of software version 'nope'" in proc.stderr
