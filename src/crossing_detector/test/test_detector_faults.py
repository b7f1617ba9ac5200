"""Fault injection on the detector's tools: damaged bags, bad health databases, read-only media,
numbers that would come out wrong. Each fault gives a one-line error or a flagged, counted
result, never a traceback or a silent rc 0."""
import json
import os
import sqlite3
import subprocess
import warnings

import numpy as np
import pytest

from aba_acquisition import bag
from crossing_detector import cli_batch, cli_diagnose, cli_report
from crossing_detector.assess import DEFAULT_CONFIG, nominal_gamma
from crossing_detector.calibration import Calibration, ReferenceSample
from crossing_detector.health_db import HealthDB
from crossing_detector.passage_conv import passage_to_msg
from synthetic_passages import synthetic_passage

N_PASSAGES = 12


def one_error_line(capsys, rc, expected_rc=2):
    err = capsys.readouterr().err.strip()
    assert rc == expected_rc and 'Traceback' not in err, err
    return err


@pytest.fixture(scope='module')
def passage_bag(tmp_path_factory):
    """A bag of recorded passages, one chunk each (a bad chunk costs one passage)."""
    path = tmp_path_factory.mktemp('faults') / 'passages.mcap'
    with bag.BagWriter(path, chunk_size=1024) as w:
        for i in range(N_PASSAGES):
            p = synthetic_passage('nominal', crossing_id=f'X{i}', seed=i,
                                  stamp_ns=1_700_000_000_000_000_000 + i * 10**9)
            w.write('crossings/passage', 'aba_msgs/msg/CrossingPassage', passage_to_msg(p), p.stamp_ns)
    return path


def test_crossing_batch_processes_the_intact_part_of_a_damaged_bag(passage_bag, tmp_path, capsys):
    data = bytearray(passage_bag.read_bytes())
    offset = len(data) // 4
    data[offset:offset + 4096] = np.random.default_rng(3).integers(0, 256, 4096, dtype=np.uint8).tobytes()
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(bytes(data))
    out = tmp_path / 'out.json'
    rc = cli_batch.main([str(bad), '--recorded-passages', '--json', str(out), '--quiet'])
    err = capsys.readouterr().err
    assert rc == 1, err                                 # done, with losses: not a silent 0
    rows = json.loads(out.read_text())
    assert N_PASSAGES - 2 <= len(rows) < N_PASSAGES     # a 4 kB hit costs one or two passages
    assert 'damaged chunk(s) skipped' in err and f'{N_PASSAGES - len(rows)} messages' in err
    assert 'Traceback' not in err


def garbage_file(tmp_path):
    p = tmp_path / 'garbage.sqlite'
    p.write_bytes(b'this is not a database' * 100)
    return p


def malformed_db(tmp_path):
    p = tmp_path / 'malformed.sqlite'
    with HealthDB(p) as db:
        db.count()
    data = bytearray(p.read_bytes())
    data[100:len(data)] = b'\xff' * (len(data) - 100)  # header kept, pages destroyed
    p.write_bytes(bytes(data))
    return p


def foreign_db(tmp_path):
    p = tmp_path / 'foreign.sqlite'
    conn = sqlite3.connect(p)
    conn.execute('CREATE TABLE customers (id INTEGER PRIMARY KEY, name TEXT)')
    conn.commit()
    conn.close()
    return p


def foreign_assessments(tmp_path):
    p = tmp_path / 'other_assessments.sqlite'
    conn = sqlite3.connect(p)
    conn.execute('CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT)')
    conn.execute('CREATE TABLE assessments (id INTEGER PRIMARY KEY, score REAL)')
    conn.commit()
    conn.close()
    return p


@pytest.mark.parametrize('make,words', [
    (garbage_file, 'not a usable SQLite'), (malformed_db, 'health database'),
    (lambda t: t, 'is a directory'), (foreign_db, 'not a health database'),
    (foreign_assessments, 'assessments lacks')])
def test_crossing_batch_bad_db_is_one_line(passage_bag, tmp_path, capsys, make, words):
    db = make(tmp_path)
    before = db.read_bytes() if db.is_file() else None
    rc = cli_batch.main([str(passage_bag), '--recorded-passages', '--db', str(db), '--quiet'])
    err = one_error_line(capsys, rc)
    assert err.count('\n') == 0 and words in err and str(db) in err
    if before is not None and make is not malformed_db:
        assert db.read_bytes() == before                # another application's file is not touched


@pytest.fixture
def read_only_folder(tmp_path):
    """A folder whose files cannot be written: a read-only tmpfs (root) or, without the right to
    mount, file modes (which bind a user other than root)."""
    folder = tmp_path / 'media'
    folder.mkdir()
    mounted = os.geteuid() == 0 and subprocess.run(
        ['mount', '-t', 'tmpfs', '-o', 'size=8m', 'tmpfs', str(folder)], capture_output=True).returncode == 0

    def seal():
        if mounted:
            subprocess.run(['mount', '-o', 'remount,ro', str(folder)], check=True)
        else:
            for p in [*folder.iterdir(), folder]:
                p.chmod(0o555 if p.is_dir() else 0o444)
    yield folder, seal
    if mounted:
        subprocess.run(['umount', str(folder)], check=True)
    else:
        folder.chmod(0o755)


def test_crossing_report_reads_a_database_on_read_only_media(read_only_folder, tmp_path, capsys):
    folder, seal = read_only_folder
    db_path = folder / 'health.sqlite'
    from crossing_detector.evaluation import evaluate
    from crossing_detector.health_db import health_record
    samples = [ReferenceSample('54E1-1:9', 'facing', 'leading', v, nominal_gamma(
        synthetic_passage('nominal', speed_mps=v).aba, 25600.0, DEFAULT_CONFIG, 2560)) for v in (20.0, 30.0)]
    cal = Calibration.fit(samples, DEFAULT_CONFIG)
    with HealthDB(db_path) as db:
        for i in range(3):
            p = synthetic_passage('nominal', crossing_id=f'X{i}', seed=i)
            db.append(health_record(p, evaluate(p, cal, DEFAULT_CONFIG), DEFAULT_CONFIG, 'test'))
    seal()
    files_before = sorted(p.name for p in folder.iterdir())
    out = tmp_path / 'report.html'
    rc = cli_report.main(['--db', str(db_path), '--out', str(out)])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    assert '3 crossings' in captured.out and out.stat().st_size > 1000
    assert sorted(p.name for p in folder.iterdir()) == files_before       # no -wal / -shm written
    # writing there is a one-line error, not a traceback
    rc = cli_batch.main([str(db_path), '--recorded-passages', '--db', str(folder / 'new.sqlite'), '--quiet'])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and 'Traceback' not in err and err.count('\n') == 0


def test_garbage_metadata_yaml_in_crossing_batch(passage_bag, tmp_path, capsys):
    folder = tmp_path / 'run'
    folder.mkdir()
    (folder / 'run_0.mcap').write_bytes(passage_bag.read_bytes())
    (folder / 'metadata.yaml').write_text('rosbag2_bagfile_information: [1, 2')
    rc = cli_batch.main([str(folder), '--recorded-passages', '--quiet'])
    err = one_error_line(capsys, rc)
    assert 'metadata.yaml' in err and err.count('\n') == 0


# ----------------------------------------------------------------------------- crossing-diagnose

@pytest.fixture
def window(tmp_path):
    p = synthetic_passage('nominal')
    path = tmp_path / 'w.npy'
    np.save(path, p.aba)
    return path, p.aba


def test_diagnose_plot_into_a_missing_folder(window, tmp_path, capsys):
    rc = cli_diagnose.main([str(window[0]), '--gamma', '100', '--plot', str(tmp_path / 'nope' / 'w.png')])
    err = one_error_line(capsys, rc)
    assert 'does not exist' in err


@pytest.mark.parametrize('scale', [1e18, 1e30])
def test_diagnose_huge_samples_are_an_error_not_nan(window, tmp_path, capsys, scale):
    path = tmp_path / 'huge.npy'
    np.save(path, window[1].astype(np.float64) * scale)
    rc = cli_diagnose.main([str(path), '--gamma', '100', '--json'])
    captured = capsys.readouterr()
    assert rc == 2 and 'NaN' not in captured.out and 'beyond any accelerometer' in captured.err


def test_diagnose_json_is_valid_json(window, capsys):
    rc = cli_diagnose.main([str(window[0]), '--json'])           # not calibrated: nulls, not NaN
    out = capsys.readouterr().out
    assert rc == 0
    json.loads(out, parse_constant=lambda c: pytest.fail(f'bare {c} in JSON'))


def test_json_safe_replaces_non_finite_with_null_and_names_it():
    value, bad = cli_diagnose.json_safe({'a': 1.0, 'b': float('nan'), 'c': [0.0, float('inf')], 'd': 'x'})
    assert value == {'a': 1.0, 'b': None, 'c': [0.0, None], 'd': 'x'} and bad == ['b', 'c[1]']


@pytest.mark.parametrize('gamma', ['1e-300', '0', '-5', 'inf', 'nan', '1e300'])
def test_diagnose_implausible_gamma_is_rejected(window, capsys, gamma):
    rc = cli_diagnose.main([str(window[0]), '--gamma', gamma])
    err = one_error_line(capsys, rc)
    assert 'gamma' in err


def test_calibration_gamma_ref_1e_300_is_rejected(tmp_path):
    samples = [ReferenceSample('54E1-1:9', 'facing', 'leading', v, 100.0 * v) for v in (20.0, 30.0)]
    path = tmp_path / 'cal.yaml'
    Calibration.fit(samples, DEFAULT_CONFIG).save(path)
    text = path.read_text()
    import re
    path.write_text(re.sub(r'gamma_ref: [^\n]+', 'gamma_ref: 1.0e-300', text))
    with pytest.raises(ValueError, match='gamma_ref 1e-300'):
        Calibration.load(path)


def test_diagnose_complex_input_is_rejected(window, tmp_path, capsys):
    path = tmp_path / 'complex.npy'
    np.save(path, window[1].astype(np.complex128) * (1 + 1j))
    with warnings.catch_warnings():
        warnings.simplefilter('error')                  # no ComplexWarning, an error
        rc = cli_diagnose.main([str(path), '--gamma', '100'])
    err = one_error_line(capsys, rc)
    assert 'complex' in err
