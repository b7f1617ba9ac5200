"""The health store behind one interface: SQLite and a real PostgreSQL server (started by the
`postgres` fixture, never a mock) give the same rows; migrations upgrade a schema-1 file;
concurrent writers in several processes lose nothing; `diff_versions` pairs two processings."""
import multiprocessing

import pytest

from crossing_detector.health_db import (MIGRATIONS, SCHEMA_VERSION, HealthDB, RunKey,
                                         diff_versions, parse_db_url, redact_url)
from test_health_db import downgrade, record


@pytest.fixture(params=['sqlite', 'postgresql'])
def store_url(request, tmp_path):
    if request.param == 'sqlite':
        return str(tmp_path / 'h.sqlite')
    return request.getfixturevalue('pg_url')


def test_parse_db_url():
    assert parse_db_url('/tmp/h.sqlite') == ('sqlite', '/tmp/h.sqlite')
    assert parse_db_url('sqlite:///tmp/h.sqlite') == ('sqlite', '/tmp/h.sqlite')
    assert parse_db_url('postgresql://u@h:5432/db') == ('postgresql', 'postgresql://u@h:5432/db')
    assert parse_db_url('postgres://u@h/db')[0] == 'postgresql'
    with pytest.raises(ValueError, match="unsupported scheme 'mysql'"):
        parse_db_url('mysql://u@h/db')
    assert redact_url('postgresql://u:secret@h/db') == 'postgresql://u:***@h/db'


def test_same_rows_on_both_stores(store_url):
    rows = [record(run_id='run-2', stamp_ns=5_000, type2_detected=True, type2_severity=1.7,
                   type2_distances_m=[0.61234567], level=2, speed_mps=38.123456789012345),
            record(),
            record(crossing_id='X2', assessed=False, calibration_state='missing', gamma=None,
                   sawp_band1_at_impact=None, type1_detected=None, level=3, stamp_ns=2**62)]
    with HealthDB(store_url) as db:
        assert db.dialect == parse_db_url(store_url)[0]
        assert db.schema_versions() == [m[0] for m in MIGRATIONS]
        for r in rows:
            db.append(r)
        db.append(record(level=1, message='re-assessed'))      # same passage: updated, not added
        assert db.count() == 3
        hist = db.history('X1')
        assert [r.run_id for r in hist] == ['run-1', 'run-2']
        assert hist[0] == record(level=1, message='re-assessed')
        assert hist[1].speed_mps == 38.123456789012345          # double precision on both stores
        assert db.history('X2')[0].stamp_ns == 2**62 and db.history('X2')[0].type1_detected is None
        assert db.crossing_ids() == ['X1', 'X2'] and db.run_ids() == ['run-1', 'run-2']
    with HealthDB(store_url) as db:                             # reopened: no migration runs again
        assert db.count() == 3 and db.schema_versions() == [m[0] for m in MIGRATIONS]


def test_run_is_stored_whole_and_recorded(store_url):
    key = RunKey('run-1', 'v1', 'cal', 'reg', 'set')
    with HealthDB(store_url) as db:
        assert not db.processed(key)
        db.append_run(key, [record(), record(channel_name='a2_left_z')], bag='/a/run-1', processed_s=1.5)
        assert db.processed(key) and not db.processed(RunKey('run-1', 'v2', 'cal', 'reg', 'set'))
        assert db.processed_bag(key) == '/a/run-1'
        (run,) = db.runs()
        assert run['passages'] == 2 and run['assessed'] == 2 and run['bag'] == '/a/run-1'
        with pytest.raises(AttributeError):   # the None record has no `assessed`
            db.append_run(RunKey('run-2', 'v1', 'cal', 'reg', 'set'), [record(run_id='run-2'), None])
        assert db.count() == 2 and len(db.runs()) == 1           # the failed run left nothing


def _writer(url: str, worker: int, n: int) -> None:
    with HealthDB(url) as db:
        for i in range(n):
            if i % 2:
                db.append(record(run_id=f'w{worker}', stamp_ns=i))
            else:
                db.append_run(RunKey(f'w{worker}-{i}', 'v1', '', 'r', 's'),
                              [record(run_id=f'w{worker}-{i}', stamp_ns=i, channel_name=c) for c in 'abc'])


def _run_writers(url: str, workers: int, n: int) -> None:
    ctx = multiprocessing.get_context('spawn')
    procs = [ctx.Process(target=_writer, args=(url, w, n)) for w in range(workers)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(timeout=300)
        assert p.exitcode == 0


def test_concurrent_writers_lose_nothing(store_url):
    HealthDB(store_url).close()
    workers, n = 4, 30
    _run_writers(store_url, workers, n)
    with HealthDB(store_url) as db:
        assert db.count() == workers * (n // 2 + 3 * (n // 2))
        assert len(db.runs()) == workers * n // 2


def test_concurrent_first_opens_migrate_once(store_url):
    _run_writers(store_url, 4, 1)
    with HealthDB(store_url) as db:
        assert db.schema_versions() == [m[0] for m in MIGRATIONS] and db.count() == 12


def test_schema_1_file_is_upgraded_keeping_its_rows(tmp_path):
    path = tmp_path / 'old.sqlite'
    with HealthDB(path) as db:
        db.append(record())
    downgrade(path, 1)
    with HealthDB(path) as db:
        assert db.schema_versions() == [2, 3, 4] and SCHEMA_VERSION == 4
        assert db.count() == 1 and db.version_records('0.1.0') == [record()]


def test_unreachable_server_is_one_line_error():
    from crossing_detector.pg_local import free_port
    with pytest.raises(ConnectionError) as exc:
        HealthDB(f'postgresql://fleet:pw@127.0.0.1:{free_port()}/x')
    assert '\n' not in str(exc.value) and 'pw' not in str(exc.value) and '127.0.0.1' in str(exc.value)


def test_diff_versions(store_url):
    with HealthDB(store_url) as db:
        for v, lvl in (('A', 0), ('B', 2)):
            db.append(record(software_version=v))                                    # unchanged
            db.append(record(software_version=v, crossing_id='X2', level=lvl,
                             type2_detected=lvl > 0, stamp_ns=2_000 + (v == 'B')))    # 1 ns off: paired
        db.append(record(software_version='B', crossing_id='X3'))                    # only B found it
        db.append(record(software_version='B', run_id='run-9'))                      # a run A never did
        changes = diff_versions(db, 'A', 'B')
        assert [(c.crossing_id, c.before is None, c.after is None) for c in changes] == \
            [('X2', False, False), ('X3', True, False)]
        assert changes[0].before.level == 0 and changes[0].after.level == 2
        with pytest.raises(ValueError, match="no assessments of software version 'C'"):
            diff_versions(db, 'A', 'C')
