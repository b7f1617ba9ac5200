"""Health history database: round trip, per-crossing history, upsert, durability settings,
and a second independent reader (the stdlib sqlite3 CLI-equivalent: a fresh connection)."""
import sqlite3
import subprocess
import sys

import pytest

from crossing_detector.health_db import SCHEMA_VERSION, HealthDB, HealthRecord


def record(**over) -> HealthRecord:
    base = dict(run_id='run-1', crossing_id='X1', crossing_type='54E1-1:9', stamp_ns=1_000,
                speed_mps=38.0, direction='facing', wheel='leading', channel_name='a1_left_z',
                complete=True, assessed=True, calibration_state='ok', band1_hz=(230.0, 350.0),
                band2_hz=(460.0, 650.0), dj=1 / 12, type1_band1_threshold=1.0, type1_band2_threshold=0.6,
                type2_band2_threshold=0.3, level=0, message='nominal', software_version='0.1.0',
                gamma=2.5, sawp_band1_at_impact=1.02, sawp_band2_at_impact=0.41, impact_distance_m=0.3,
                type1_detected=False, type1_severity=0.0, type2_detected=False, type2_severity=0.0)
    base.update(over)
    return HealthRecord(**base)


def downgrade(path, version: int) -> None:
    """Rebuild a store of this software as the schema-`version` software left it."""
    from crossing_detector.health_db import INTEGRITY_COLUMNS
    sql = []
    if version < 4:
        sql += ['DROP TABLE crossing_verdicts', 'DROP TABLE crossing_verdict_versions', 'DROP TABLE crossing_states',
                'ALTER TABLE runs DROP COLUMN crossings', 'ALTER TABLE runs DROP COLUMN damage']
    if version < 3:
        sql += [f'ALTER TABLE {t} DROP COLUMN {name}' for t in ('assessments', 'assessment_versions')
                for name, _ in INTEGRITY_COLUMNS]
    if version < 2:
        sql += ['DROP TABLE runs', 'DROP TABLE assessment_versions', 'DROP TABLE schema_version']
    else:
        sql += [f'DELETE FROM schema_version WHERE version > {version}']
    sql += [f"UPDATE meta SET value = '{version}' WHERE key = 'schema_version'"]
    conn = sqlite3.connect(path)
    with conn:
        conn.executescript(';'.join(sql))
    conn.close()


def test_round_trip_and_history_order(tmp_path):
    path = tmp_path / 'sub' / 'health.sqlite'
    with HealthDB(path) as db:
        db.append(record(run_id='run-2', stamp_ns=5_000, type2_detected=True, type2_severity=1.7,
                         type2_distances_m=[0.61234567], level=2, flags=[]))
        db.append(record())
        db.append(record(crossing_id='X2', assessed=False, calibration_state='missing', gamma=None,
                         sawp_band1_at_impact=None, sawp_band2_at_impact=None, type1_detected=None,
                         type1_severity=None, type2_detected=None, type2_severity=None, level=3,
                         message='not calibrated'))
        hist = db.history('X1')
        assert [r.run_id for r in hist] == ['run-1', 'run-2']
        assert [r.run_id for r in db.history('X1', since_ns=2_000)] == ['run-2']
        assert [r.run_id for r in db.history('X1', until_ns=4_999)] == ['run-1']
        assert hist[0] == record()
        assert hist[1].type2_detected is True and hist[1].type2_distances_m == [0.6123]
        x2 = db.history('X2')[0]
        assert x2.gamma is None and x2.type1_detected is None and x2.assessed is False
        assert db.crossing_ids() == ['X1', 'X2']
        assert db.run_ids() == ['run-1', 'run-2']
        assert db.count() == 3


def test_same_passage_again_updates_instead_of_duplicating(tmp_path):
    path = tmp_path / 'h.sqlite'
    with HealthDB(path) as db:
        db.append(record(software_version='0.1.0'))
        db.append(record(software_version='0.2.0', level=1))
        db.append(record(channel_name='a2_left_z'))   # other wheel's channel: a new row
        assert db.count() == 2
        assert db.history('X1')[0].software_version == '0.2.0'


def test_durable_settings_and_independent_reader(tmp_path):
    path = tmp_path / 'h.sqlite'
    db = HealthDB(path)
    db.append(record())
    # a separate process reads the committed row while the writer is still open (WAL)
    out = subprocess.run([sys.executable, '-c',
                          'import sqlite3,sys; c=sqlite3.connect(sys.argv[1]);'
                          'print(c.execute("PRAGMA journal_mode").fetchone()[0]);'
                          'print(c.execute("SELECT crossing_id, sawp_band1_at_impact FROM assessments").fetchall())',
                          str(path)], capture_output=True, text=True, check=True).stdout.split('\n')
    assert out[0] == 'wal'
    assert out[1] == "[('X1', 1.02)]"
    assert db.execute('PRAGMA synchronous')[0]['synchronous'] == 2   # FULL
    indexes = {r['name'] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'index'")}
    assert 'assessments_by_crossing' in indexes
    db.close()


def test_wrong_schema_version_is_refused(tmp_path):
    path = tmp_path / 'h.sqlite'
    HealthDB(path).close()
    conn = sqlite3.connect(path)
    with conn:
        conn.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION + 1),))
    conn.close()
    with pytest.raises(ValueError, match='schema'):
        HealthDB(path)


def test_localization_integrity_is_stored_and_a_schema_2_file_upgraded(tmp_path):
    path = tmp_path / 'h.sqlite'
    with HealthDB(path) as db:
        db.append(record(position_sigma_m=0.42, impact_where_expected=False))
        r = db.history('X1')[0]
        assert (r.position_sigma_m, r.impact_where_expected) == (0.42, False)
    old = tmp_path / 'old.sqlite'                 # rebuilt as the schema-2 software left it
    with HealthDB(old) as db:
        db.append(record())
    downgrade(old, 2)
    with HealthDB(old) as db:
        assert db.schema_versions() == list(range(1, SCHEMA_VERSION + 1))
        (r,) = db.history('X1')
        assert r.position_sigma_m is None and r.impact_where_expected is None    # unknown, not "fine"
        db.append(record(stamp_ns=2_000, position_sigma_m=0.1, impact_where_expected=True))
        assert db.history('X1')[1].impact_where_expected is True
