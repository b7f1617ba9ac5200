"""The crossing tables of the health store (migration 4) on SQLite and a real PostgreSQL server:
the same verdicts and states on both, concurrent writers whose states keep every run, a run's
wheel rows and crossing verdicts stored whole or not at all, the SQLite-only tables of issue 15
upgraded in place, and `diff_crossing_versions`."""
import math
import multiprocessing
import sqlite3

import pytest

from crossing_detector.assess import DetectorConfig
from crossing_detector.crossing_db import CrossingStore, crossing_state, diff_crossing_versions
from crossing_detector.crossing_verdict import CrossingVerdict
from crossing_detector.health_db import HealthDB, HealthDBError, RunKey
from test_health_db import downgrade, record

DAY_NS = 86400 * 10**9
CONFIG = DetectorConfig()


@pytest.fixture(params=['sqlite', 'postgresql'])
def store_url(request, tmp_path):
    if request.param == 'sqlite':
        return str(tmp_path / 'h.sqlite')
    return request.getfixturevalue('pg_url')


def verdict(run: int, crossing_id: str = 'X1', b1: float = 0.5, b2: float = 0.2, **over) -> CrossingVerdict:
    """A nominal-looking verdict of pass `run` (one per day), SAWP bands 1 and 2 at the impact `b1`, `b2`."""
    logs = (math.log(b1), math.log(b2), math.log(0.05))
    base = dict(run_id=f'run-{run}', crossing_id=crossing_id, crossing_type='54E1-1:9', direction='facing',
                stamp_ns=run * DAY_NS + 123_456_789, speed_mps=38.0 + 0.123456789 * run, latitude_deg=52.1,
                longitude_deg=5.2, verdict='nominal', confidence=0.9, p_type1=0.01, p_type2=0.02, passages=2,
                wheels=2, sawp_band1=b1, sawp_band2=b2, type2_candidate=0.05, level=0, message='nominal',
                log_mean=logs, log_stderr=(0.1, 0.1, 0.1))
    base.update(over)
    return CrossingVerdict(**base)


def history(url):
    with CrossingStore(url) as store:
        return store.verdicts(), store.states(), store.version_verdicts('0.1.0')


def test_same_crossing_history_on_both_stores(tmp_path, pg_url):
    vs = [verdict(k) for k in range(3)] + [verdict(3, b1=2.5, b2=1.5, verdict='type1', confidence=0.97, level=2)]
    vs.append(verdict(1, 'X2', verdict='not_assessed', confidence=0.0, p_type1=math.nan, p_type2=math.nan,
                      passages=0, sawp_band1=None, sawp_band2=None, type2_candidate=None, log_mean=None,
                      log_stderr=None, level=3))
    stored = []
    for url in (str(tmp_path / 'h.sqlite'), pg_url):
        with CrossingStore(url, CONFIG, software_version='0.1.0') as store:
            store.append_verdicts(vs[:2])
            store.append_verdicts(vs[2:])
            store.append(vs[0])                               # a replayed pass replaces its row
        stored.append(history(url))
    assert stored[0] == stored[1]
    rows, states, versions = stored[0]
    assert len(rows) == len(versions) == 5 and rows[0]['speed_mps'] == vs[0].speed_mps     # doubles exact
    assert rows[0]['stamp_ns'] == vs[0].stamp_ns and rows[-1]['p_type1'] is None           # NaN stored as NULL
    assert rows[0]['type2_band2_threshold'] == CONFIG.type2_band2_threshold
    by_id = {s['crossing_id']: s for s in states}
    x1 = crossing_state([r for r in rows if r['crossing_id'] == 'X1'], CONFIG)
    assert by_id['X1']['runs'] == 4 and by_id['X1']['verdict'] == x1.verdict == 'type1'
    assert by_id['X1']['change_ns'] == x1.change_ns == vs[3].stamp_ns
    assert by_id['X1']['change'] == 'nominal -> type1' and by_id['X1']['trend_pct_per_30d'] > 0
    assert by_id['X2']['verdict'] == 'not_assessed' and by_id['X2']['trend_pct_per_30d'] is None


def _writer(url: str, worker: int, runs: int, barrier) -> None:
    with CrossingStore(url, CONFIG) as store:
        for k in range(runs):
            run = worker * runs + k
            barrier.wait(timeout=120)          # every worker writes the same crossings at the same moment
            store.append_verdicts([verdict(run, b1=0.5 + 0.01 * run), verdict(run, 'X2')])


def test_concurrent_writers_keep_every_run_in_the_state(store_url):
    HealthDB(store_url).close()
    workers, runs = 4, 8
    ctx = multiprocessing.get_context('spawn')
    barrier = ctx.Barrier(workers)
    procs = [ctx.Process(target=_writer, args=(store_url, w, runs, barrier)) for w in range(workers)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(timeout=300)
        assert p.exitcode == 0
    with CrossingStore(store_url) as store:
        rows, states = store.verdicts(), store.states()
    assert len(rows) == 2 * workers * runs
    assert [s['runs'] for s in states] == [workers * runs] * 2        # whatever order the commits came in
    expected = crossing_state([r for r in rows if r['crossing_id'] == 'X1'], CONFIG)
    assert states[0]['confidence'] == pytest.approx(expected.confidence, rel=1e-12)
    assert states[0]['latest_run'] == f'run-{workers * runs - 1}'


def test_a_run_is_stored_whole_or_not_at_all(store_url):
    with HealthDB(store_url) as db:
        store = CrossingStore(db, CONFIG)
        with pytest.raises(HealthDBError, match='health database'):     # NOT NULL: the second verdict fails
            with db.transaction():
                db.append_run(RunKey('run-1', 'v', '', '', ''), [record()])
                store.append_verdicts([verdict(1), verdict(1, 'X2', direction=None)])
        assert db.count() == 0 and db.runs() == [] and store.verdicts() == [] and store.states() == []
        with db.transaction():
            db.append_run(RunKey('run-1', 'v', '', '', ''), [record()], crossings=1)
            store.append_verdicts([verdict(1)])
        assert db.count() == 1 and db.runs()[0]['crossings'] == 1 and len(store.verdicts()) == 1


#: the crossing tables as issue 15's SQLite-only CrossingStore created them (crossing_db.CROSSING_SCHEMA)
LEGACY_CROSSING_SCHEMA = """
CREATE TABLE crossing_verdicts (id INTEGER PRIMARY KEY AUTOINCREMENT, run_id TEXT NOT NULL,
    crossing_id TEXT NOT NULL, crossing_type TEXT NOT NULL, direction TEXT NOT NULL, stamp_ns INTEGER NOT NULL,
    speed_mps REAL NOT NULL, latitude_deg REAL, longitude_deg REAL, verdict TEXT NOT NULL, confidence REAL NOT NULL,
    p_type1 REAL, p_type2 REAL, passages INTEGER NOT NULL, wheels INTEGER NOT NULL, sawp_band1 REAL,
    sawp_band2 REAL, type2_candidate REAL, log_mean_1 REAL, log_mean_2 REAL, log_mean_3 REAL, log_stderr_1 REAL,
    log_stderr_2 REAL, log_stderr_3 REAL, level INTEGER NOT NULL, message TEXT NOT NULL,
    UNIQUE (run_id, crossing_id, stamp_ns));
CREATE TABLE crossing_states (crossing_id TEXT PRIMARY KEY, verdict TEXT NOT NULL, confidence REAL NOT NULL,
    runs INTEGER NOT NULL, runs_in_state INTEGER NOT NULL, since_ns INTEGER, change_ns INTEGER,
    change TEXT NOT NULL, trend_pct_per_30d REAL, latitude_deg REAL, longitude_deg REAL, latest_run TEXT NOT NULL);
INSERT INTO crossing_verdicts (run_id, crossing_id, crossing_type, direction, stamp_ns, speed_mps, verdict,
    confidence, passages, wheels, log_mean_1, log_mean_2, log_mean_3, log_stderr_1, log_stderr_2, log_stderr_3,
    level, message) VALUES ('run-1', 'X1', '54E1-1:9', 'facing', 1000, 38.0, 'nominal', 0.9, 2, 2,
    -0.7, -1.6, -3.0, 0.1, 0.1, 0.1, 0, 'nominal');
INSERT INTO crossing_states VALUES ('X1', 'nominal', 0.9, 1, 1, 1000, NULL, '', NULL, NULL, NULL, 'run-1');
"""


def test_sqlite_only_crossing_tables_of_schema_3_are_upgraded(tmp_path):
    path = tmp_path / 'old.sqlite'
    with HealthDB(path) as db:
        db.append(record(software_version='0.0.9', type2_band2_threshold=0.35))   # run-1, X1
    downgrade(path, 3)
    conn = sqlite3.connect(path)
    with conn:
        conn.executescript(LEGACY_CROSSING_SCHEMA)
    conn.close()
    with CrossingStore(path, CONFIG) as store:
        assert store.db.schema_versions()[-1] == 4
        (row,) = store.verdicts()
        assert row['software_version'] == '0.0.9' and row['type2_band2_threshold'] == 0.35   # from its assessments
        assert store.version_verdicts('0.0.9') == [row] and store.states()[0]['runs'] == 1
        store.append(verdict(2))
        assert store.states()[0]['runs'] == 2


def test_diff_crossing_versions(store_url):
    with HealthDB(store_url) as db:
        for version, conf, kind in (('A', 0.90, 'nominal'), ('B', 0.95, 'type1')):
            store = CrossingStore(db, CONFIG, software_version=version)
            store.append_verdicts([verdict(1), verdict(1, 'X2', confidence=0.905 if version == 'B' else 0.9),
                                   verdict(2, confidence=conf),
                                   verdict(2, 'X2', verdict=kind, level=2 * (kind != 'nominal'),
                                           b1=0.5 if kind == 'nominal' else 3.0, b2=0.2 if kind == 'nominal' else 2.0,
                                           stamp_ns=2 * DAY_NS + (version == 'B'))])
        CrossingStore(db, CONFIG, software_version='B').append_verdicts([verdict(2, 'X3'), verdict(9)])
        passes, states = diff_crossing_versions(CrossingStore(db), 'A', 'B')
        assert [(c.run_id, c.crossing_id, c.before is None, c.after is None) for c in passes] == [
            ('run-2', 'X1', False, False), ('run-2', 'X2', False, False), ('run-2', 'X3', True, False)]
        assert passes[1].before['verdict'] == 'nominal' and passes[1].after['verdict'] == 'type1'   # 1 ns off: paired
        assert [c.crossing_id for c in states] == ['X2', 'X3'] and states[1].before is None
        assert states[0].before.verdict == 'nominal' and states[0].after.change == 'nominal -> type1'
        wide = diff_crossing_versions(CrossingStore(db), 'A', 'B', confidence_tol=1.0)[1]
        assert wide[0].crossing_id == 'X2' and wide[0].after.runs == 2   # run-9, which A never processed, left out
        passes, _ = diff_crossing_versions(CrossingStore(db), 'A', 'B', confidence_tol=0.1)
        assert [c.crossing_id for c in passes] == ['X2', 'X3']
        with pytest.raises(ValueError, match="no crossing verdicts of software version 'C'"):
            diff_crossing_versions(CrossingStore(db), 'A', 'C')


def test_running_combination_is_combine():
    import numpy as np

    from crossing_detector.crossing_verdict import RunningCombination, combine
    rng = np.random.default_rng(5)
    xs, sigmas = rng.normal(-0.7, 0.3, (40, 3)), rng.uniform(0.05, 0.3, (40, 3))
    running = RunningCombination()
    for n, (x, s) in enumerate(zip(xs, sigmas), start=1):
        running.add(x, s)
        got, want = running.combined(), combine(xs[:n], sigmas[:n])
        assert got.n == want.n == n
        np.testing.assert_allclose(got.mean, want.mean, rtol=1e-12)
        np.testing.assert_allclose(got.stderr, want.stderr, rtol=1e-9)    # Birge widening included
