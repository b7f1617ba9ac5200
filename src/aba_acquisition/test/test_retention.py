"""Issue 17 disk retention: the raw data of the oldest finished runs goes first, within a small
quota; the run being recorded and every run's passages and assessments stay."""
import os
import subprocess
import time
from pathlib import Path

import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray

from acq_ros import Collector, stop_node
from aba_acquisition import bag
from aba_acquisition.msg_conv import block_to_msg
from aba_acquisition.retention import Retention
from test_bag import make_block

T0 = 1_767_000_000 * 1_000_000_000


def write_run(folder: Path, name: str, blocks: int, passages: int, age_days: float = 0.0,
              recorder: str = 'aba-record') -> Path:
    """A finished run as aba-record writes it: raw blocks plus a few passages and assessments."""
    from aba_msgs.msg import CrossingAssessment, CrossingPassage
    from rclpy.serialization import serialize_message
    path = folder / name
    with bag.BagWriter(path, bag.run_metadata(coach='c', run_id=name, recorder=recorder), chunk_size=1 << 16) as w:
        for i in range(blocks):
            w.write_cdr('/aba/raw', 'aba_msgs/msg/AbaBlock', serialize_message(block_to_msg(make_block(i))),
                        T0 + i * 50_000_000)
        for i in range(passages):
            for topic, cls in (('/crossings/passage', CrossingPassage), ('/crossings/assessment', CrossingAssessment)):
                msg = cls(run_id=name)
                msg.header.stamp.sec = i
                w.write_cdr(topic, f'aba_msgs/msg/{cls.__name__}', serialize_message(msg), T0 + i * 1_000_000_000)
    stamp = time.time() - age_days * 86400
    for f in path.iterdir():
        os.utime(f, (stamp, stamp))
    return path


def sizes(folder: Path) -> int:
    return sum(f.stat().st_size for f in folder.rglob('*') if f.is_file())


def topics(path: Path) -> dict[str, int]:
    counts: dict[str, int] = {}
    for m in bag.read_messages(path):
        counts[m.topic] = counts.get(m.topic, 0) + 1
    return counts


@pytest.fixture()
def runs(tmp_path):
    folder = tmp_path / 'runs'
    folder.mkdir()
    paths = [write_run(folder, f'aba_2026010{i}', blocks=40, passages=3, age_days=10 - i) for i in range(1, 5)]
    current = folder / 'aba_current'
    current.mkdir()
    (current / 'aba_current_0.mcap').write_bytes(os.urandom(200_000))   # being written: no metadata.yaml
    return folder, paths, current


def test_quota_deletes_the_oldest_raw_data_first_and_keeps_passages(runs):
    folder, paths, current = runs
    run_bytes = sizes(paths[0])
    quota = sizes(folder) - int(1.5 * run_bytes)           # two runs have to go
    log: list[str] = []
    r = Retention(folder, current, max_bytes=quota, log=log.append)
    done = r.enforce()
    assert [d.run for d in done] == ['aba_20260101', 'aba_20260102'] and all(d.reason == 'quota' for d in done)
    assert sizes(folder) <= quota and r.status()[0] == 0
    for p in paths[:2]:   # raw gone, passages and assessments kept in a valid bag with the run's metadata
        assert topics(p) == {'/crossings/passage': 3, '/crossings/assessment': 3}
        custom = yaml.safe_load((p / 'metadata.yaml').read_text())['rosbag2_bagfile_information']['custom_data']
        assert custom['run_id'] == p.name and 'retention' in custom
    for p in paths[2:]:
        assert topics(p)['/aba/raw'] == 40
    assert (current / 'aba_current_0.mcap').stat().st_size == 200_000
    assert len(log) == 2 and 'aba_20260101' in log[0] and 'kept its 6 passages and assessments' in log[0]
    level, message, values = r.status()
    assert values['deleted_runs'] == 2 and float(values['deleted_gb']) > 0
    assert r.enforce() == []           # within the quota now: nothing more


def test_age_limit_and_what_is_never_touched(runs, tmp_path):
    folder, paths, current = runs
    foreign = write_run(folder, 'other_tool_bag', blocks=5, passages=0, age_days=30, recorder='crossing-sim')
    killed = folder / 'aba_killed'
    killed.mkdir()
    (killed / 'aba_killed_0.mcap').write_bytes(b'x' * 1000)
    old = time.time() - 40 * 86400
    os.utime(killed / 'aba_killed_0.mcap', (old, old))
    (folder / 'notes').mkdir()              # not a bag at all
    (folder / 'notes' / 'todo.txt').write_text('x' * 10_000)
    r = Retention(folder, current, max_age_s=7.5 * 86400)
    done = r.enforce()
    assert sorted(d.run for d in done) == ['aba_20260101', 'aba_20260102'] and {d.reason for d in done} == {'age'}
    assert topics(foreign)['/aba/raw'] == 5 and (killed / 'aba_killed_0.mcap').exists()
    assert (folder / 'notes' / 'todo.txt').exists()
    # the killed recording is counted (it takes disk space) and named, never deleted
    r = Retention(folder, current, max_bytes=1000)
    r.enforce()
    level, message, values = r.status()
    assert level == 1 and '1 killed recordings without metadata.yaml are kept' in message
    assert values['unfinished_runs'] == 'aba_killed' and (killed / 'aba_killed_0.mcap').exists()


def test_quota_smaller_than_the_current_run_warns(runs):
    folder, paths, current = runs
    r = Retention(folder, current, max_bytes=1000)
    r.enforce()
    level, message, _ = r.status()
    assert level == 1 and 'only the current run is left' in message
    assert all(set(topics(p)) == {'/crossings/passage', '/crossings/assessment'} for p in paths)


def test_negative_quota_is_refused(tmp_path):
    with pytest.raises(ValueError):
        Retention(tmp_path, tmp_path / 'x', max_bytes=-1)
    params = tmp_path / 'p.yaml'
    params.write_text('aba_record:\n  ros__parameters:\n    retention_max_gb: -1.0\n')
    r = subprocess.run(['aba-record', '-o', str(tmp_path / 'x'), '--params-file', str(params)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and 'retention_max_gb' in r.stderr and r.stderr.strip().count('\n') == 0, r.stderr


def test_recorder_enforces_a_small_quota_and_counts_it_on_diagnostics(runs):
    folder, paths, current = runs
    quota_gb = (sizes(folder) - sizes(current) - 2.5 * sizes(paths[0])) / 1e9   # three runs have to go
    col = Collector({'/diagnostics': DiagnosticArray})
    rec = subprocess.Popen(['aba-record', '-o', str(folder / 'aba_new'), '--topics', 'tacho',
                            '--retention-max-gb', repr(quota_gb)], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)

    def retention_status():
        for arr in reversed(col.get('/diagnostics')):
            for s in arr.status:
                if s.name == 'aba_record: retention':
                    return {kv.key: kv.value for kv in s.values}
        return None
    try:
        assert col.wait_for(lambda: (retention_status() or {}).get('deleted_runs') == '3', 60.0, rec), \
            retention_status()
    finally:
        rc, err = stop_node(rec, 30.0)
        col.close()
    assert rc == 0, err
    assert [set(topics(p)) == {'/crossings/passage', '/crossings/assessment'} for p in paths] == [True] * 3 + [False]
    assert err.count('retention (quota): deleted the raw data of run') == 3, err
    assert (folder / 'aba_new' / 'metadata.yaml').exists()


@pytest.mark.parametrize('kept_complete', [True, False])
def test_a_rewrite_interrupted_between_its_renames_loses_nothing(runs, kept_complete):
    """Power cut after the run was moved aside: the next start puts the kept bag (complete) or the
    original run (kept bag incomplete) back in place."""
    folder, paths, current = runs
    work = folder / '.aba_retention'
    work.mkdir()
    victim = paths[0]
    if kept_complete:
        write_run(work, victim.name, blocks=0, passages=2)
    else:
        (work / victim.name).mkdir()
        (work / victim.name / f'{victim.name}_0.mcap').write_bytes(b'half')
    victim.rename(work / f'{victim.name}.deleting')
    Retention(folder, current, max_bytes=10**12).enforce()
    assert not work.exists()
    assert topics(victim) == ({'/crossings/passage': 2, '/crossings/assessment': 2} if kept_complete else
                              {'/aba/raw': 40, '/crossings/passage': 3, '/crossings/assessment': 3})


@pytest.fixture
def tmpfs(tmp_path):
    """A real 24 MB file system (tmpfs) for the runs; mounting one needs root."""
    disk = tmp_path / 'disk'
    disk.mkdir()
    r = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=24m', 'tmpfs', str(disk)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f'cannot mount a tmpfs here (needs root): {r.stderr.strip()}')
    yield disk
    subprocess.run(['umount', '-l', str(disk)], check=True)


def test_a_full_disk_is_made_room_for_before_the_guard_refuses_to_record(tmpfs):
    """The free-space guard used to run before retention: a disk filled by old runs refused to
    record although their raw data could go. Now retention runs first (and every minute) and
    deletes the oldest finished runs' raw data until `retention_min_free_mb` is free."""
    runs = [write_run(tmpfs, f'aba_2026010{i}', blocks=50, passages=2, age_days=10 - i) for i in range(1, 5)]
    run_bytes = sizes(runs[0])
    (tmpfs / 'filler').write_bytes(b'\0' * (bag.free_disk_bytes(tmpfs) - int(0.5 * run_bytes)))
    free = bag.free_disk_bytes(tmpfs)
    guard_mb = (free + 0.25 * run_bytes) / 1e6             # not enough to start ...
    target_mb = (free + 1.5 * run_bytes) / 1e6            # ... and retention must free two runs' worth
    cmd = ['aba-record', '--topics', 'tacho', '--min-free-disk-mb', repr(guard_mb)]
    refused = subprocess.run(cmd + ['-o', str(tmpfs / 'aba_a')], capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2 and 'free disk space' in refused.stderr, refused.stderr
    assert all('/aba/raw' in topics(p) for p in runs)                       # no retention: nothing deleted
    bad = subprocess.run(cmd + ['-o', str(tmpfs / 'aba_b'), '--retention-min-free-mb', repr(guard_mb / 2)],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and 'retention_min_free_mb' in bad.stderr, bad.stderr
    assert all('/aba/raw' in topics(p) for p in runs)
    rec = subprocess.Popen(cmd + ['-o', str(tmpfs / 'aba_new'), '--retention-min-free-mb', repr(target_mb)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    col = Collector({'/diagnostics': DiagnosticArray})
    try:
        assert col.wait_for(lambda: any(s.name == 'aba_record: recording' for a in col.get('/diagnostics')
                                        for s in a.status), 60.0, rec)
    finally:
        rc, err = stop_node(rec, 30.0)
        col.close()
    assert rc == 0, err
    assert err.count('retention (free_space): deleted the raw data of run') == 2, err
    assert [set(topics(p)) == {'/crossings/passage', '/crossings/assessment'} for p in runs] == [True] * 2 + [False] * 2
    assert bag.free_disk_bytes(tmpfs) >= target_mb * 1e6 - sizes(tmpfs / 'aba_new')
    assert (tmpfs / 'aba_new' / 'metadata.yaml').exists()
