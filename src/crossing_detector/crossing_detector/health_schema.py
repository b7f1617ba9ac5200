"""The health store's schema: the numbered `MIGRATIONS` that create and upgrade it on both
dialects (`health_sql`), applied in one transaction on open (`migrate`; PostgreSQL: under an
advisory lock, so workers opening at once migrate once), and the checks that a store is one of
this software's (`check_columns`, `check_readable`). Table ``schema_version`` lists the applied
migrations; ``meta.schema_version`` is the current one. A migration is frozen once released: a
schema change is a new entry, never an edit of an old one.
"""
from __future__ import annotations

import sqlite3
import time
from typing import Sequence

from .health_records import COLUMNS
from .health_sql import Connection, HealthDBError, redact_url

# the columns of one assessment, shared by `assessments` and `assessment_versions`
_ASSESSMENT_COLUMNS_DDL = """
    run_id               TEXT    NOT NULL,
    crossing_id          TEXT    NOT NULL,
    crossing_type        TEXT    NOT NULL,
    stamp_ns             BIGINT  NOT NULL,  -- time the wheel passed the impact [ns since epoch]
    speed_mps            DOUBLE PRECISION NOT NULL,
    direction            TEXT    NOT NULL,  -- facing | trailing
    wheel                TEXT    NOT NULL,  -- leading | rear
    channel_name         TEXT    NOT NULL,
    complete             INTEGER NOT NULL,  -- passage window complete
    flags                TEXT    NOT NULL,  -- JSON list of the passage's flags
    assessed             INTEGER NOT NULL,  -- verdicts meaningful (complete and calibrated)
    calibration_state    TEXT    NOT NULL,  -- ok | missing | out_of_range
    gamma                DOUBLE PRECISION,  -- normalization (eq. 5.3), NULL when not calibrated
    band1_lo_hz DOUBLE PRECISION NOT NULL, band1_hi_hz DOUBLE PRECISION NOT NULL,
    band2_lo_hz DOUBLE PRECISION NOT NULL, band2_hi_hz DOUBLE PRECISION NOT NULL,
    dj                   DOUBLE PRECISION NOT NULL,  -- wavelet scale step [octaves]
    type1_band1_threshold DOUBLE PRECISION NOT NULL, type1_band2_threshold DOUBLE PRECISION NOT NULL,
    type2_band2_threshold DOUBLE PRECISION NOT NULL,
    sawp_band1_at_impact DOUBLE PRECISION,  -- normalized SAWP (eq. 5.3) at the impact [-]
    sawp_band2_at_impact DOUBLE PRECISION,
    impact_distance_m    DOUBLE PRECISION,
    type1_detected       INTEGER,
    type1_severity       DOUBLE PRECISION,
    type2_detected       INTEGER,
    type2_severity       DOUBLE PRECISION,
    type2_distances_m    TEXT    NOT NULL,  -- JSON list, along-track from the nose tip [m]
    level                INTEGER NOT NULL,  -- diagnostic_msgs/DiagnosticStatus level
    message              TEXT    NOT NULL,
    software_version     TEXT    NOT NULL,"""

#: localization integrity of the passage (issue 16), added by migration 3: (column, SQL type)
INTEGRITY_COLUMNS = (('position_sigma_m', 'DOUBLE PRECISION'),   # 1-sigma along-track position at the impact [m]
                     ('impact_where_expected', 'INTEGER'))       # impact found where the position put it

_DOUBLE = 'DOUBLE PRECISION'
#: the columns of one crossing verdict (`crossing_verdict.CrossingVerdict`) as the SQLite-only
#: crossing tables of issue 15 had them: (column, SQL type)
_CROSSING_VERDICT_COLUMNS = (
    ('run_id', 'TEXT NOT NULL'), ('crossing_id', 'TEXT NOT NULL'), ('crossing_type', 'TEXT NOT NULL'),
    ('direction', 'TEXT NOT NULL'),
    ('stamp_ns', 'BIGINT NOT NULL'),                 # impact time of the first wheel [ns since epoch]
    ('speed_mps', f'{_DOUBLE} NOT NULL'), ('latitude_deg', _DOUBLE), ('longitude_deg', _DOUBLE),
    ('verdict', 'TEXT NOT NULL'),                    # crossing_verdict.VERDICTS
    ('confidence', f'{_DOUBLE} NOT NULL'),           # probability that the verdict is right (0: not assessed)
    ('p_type1', _DOUBLE), ('p_type2', _DOUBLE),
    ('passages', 'INTEGER NOT NULL'),                # wheel passages used
    ('wheels', 'INTEGER NOT NULL'),                  # wheel passages seen
    ('sawp_band1', _DOUBLE), ('sawp_band2', _DOUBLE), ('type2_candidate', _DOUBLE),
    *((f'log_{q}_{k}', _DOUBLE) for q in ('mean', 'stderr') for k in (1, 2, 3)),   # crossing_verdict.Combined
    ('level', 'INTEGER NOT NULL'), ('message', 'TEXT NOT NULL'))
#: added to the crossing verdicts by migration 4; the thresholds make a crossing's state over
#: runs computable from the store alone (`crossing_db.verdict_config`)
CROSSING_VERSION_COLUMNS = (('software_version', "TEXT NOT NULL DEFAULT ''"),
                            ('type1_band1_threshold', _DOUBLE), ('type1_band2_threshold', _DOUBLE),
                            ('type2_band2_threshold', _DOUBLE))
#: the columns of a crossing verdict row (both crossing verdict tables, without the id)
CROSSING_VERDICT_COLUMNS = [c for c, _ in _CROSSING_VERDICT_COLUMNS + CROSSING_VERSION_COLUMNS]
#: the state of every crossing over its runs (`crossing_db.CrossingState`)
_CROSSING_STATE_COLUMNS = (
    ('crossing_id', 'TEXT PRIMARY KEY'),
    ('verdict', 'TEXT NOT NULL'),                    # state since the last change
    ('confidence', f'{_DOUBLE} NOT NULL'), ('runs', 'INTEGER NOT NULL'), ('runs_in_state', 'INTEGER NOT NULL'),
    ('since_ns', 'BIGINT'),                          # first run of the current state
    ('change_ns', 'BIGINT'),                         # date of the last detected change
    ('change', 'TEXT NOT NULL'),                     # '' or 'previous -> current'
    ('trend_pct_per_30d', _DOUBLE),                  # SAWP[band1] at the impact
    ('latitude_deg', _DOUBLE), ('longitude_deg', _DOUBLE), ('latest_run', 'TEXT NOT NULL'))


def _ddl(columns: Sequence[tuple[str, str]]) -> str:
    return ''.join(f'\n    {name} {kind},' for name, kind in columns)


#: fills the version and thresholds of crossing verdicts stored before migration 4 from the
#: assessments of the same run and crossing
_SAME_PASS = ('(SELECT MAX(a.{0}) FROM assessments a WHERE a.run_id = crossing_verdicts.run_id '
              'AND a.crossing_id = crossing_verdicts.crossing_id)')
_FROM_ASSESSMENTS = ', '.join(
    f"{col} = COALESCE({_SAME_PASS.format(col)}, '')" if col == 'software_version' else
    f'{col} = {_SAME_PASS.format(col)}' for col, _ in CROSSING_VERSION_COLUMNS)

#: (version, description, DDL); `{id}` is the dialect's auto-increment primary key, `{columns}`
#: the assessment columns of migrations 1-2 (`V2_COLUMNS`), `{verdict_columns}` the crossing
#: verdict columns. Frozen once released: a schema change is a new entry (stores are upgraded on open).
MIGRATIONS: list[tuple[int, str, str]] = [
    (1, 'assessments', f"""
CREATE TABLE IF NOT EXISTS meta (
    key   TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS assessments (
    id {{id}},{_ASSESSMENT_COLUMNS_DDL}
    UNIQUE (run_id, crossing_id, channel_name, stamp_ns)
);
CREATE INDEX IF NOT EXISTS assessments_by_crossing ON assessments (crossing_id, stamp_ns);
CREATE INDEX IF NOT EXISTS assessments_by_run ON assessments (run_id);
"""),
    (2, 'runs processed and assessments per software version', f"""
CREATE TABLE IF NOT EXISTS runs (
    run_id            TEXT NOT NULL,
    software_version  TEXT NOT NULL,
    calibration_hash  TEXT NOT NULL,   -- sha256 of the calibration file ('' without one)
    register_hash     TEXT NOT NULL,   -- sha256 of the register file
    settings_hash     TEXT NOT NULL,   -- sha256 of the localizer and detector settings
    bag               TEXT NOT NULL,
    passages          INTEGER NOT NULL,
    assessed          INTEGER NOT NULL,
    processed_s       DOUBLE PRECISION NOT NULL,   -- wall time of the processing [s]
    processed_at      TEXT NOT NULL,   -- ISO 8601 UTC
    PRIMARY KEY (run_id, software_version, calibration_hash, register_hash, settings_hash)
);
CREATE TABLE IF NOT EXISTS assessment_versions (
    id {{id}},{_ASSESSMENT_COLUMNS_DDL}
    UNIQUE (run_id, crossing_id, channel_name, stamp_ns, software_version)
);
CREATE INDEX IF NOT EXISTS assessment_versions_by_version ON assessment_versions (software_version, run_id);
INSERT INTO assessment_versions ({{columns}}) SELECT {{columns}} FROM assessments WHERE 1 = 1
    ON CONFLICT DO NOTHING;
"""),
    (3, 'localization integrity of each passage', ''.join(
        f'ALTER TABLE {table} ADD COLUMN {name} {kind};\n'
        for table in ('assessments', 'assessment_versions') for name, kind in INTEGRITY_COLUMNS)),
    (4, 'crossing verdicts per run and version, crossing states, damage of a run', f"""
CREATE TABLE IF NOT EXISTS crossing_verdicts (
    id {{id}},{_ddl(_CROSSING_VERDICT_COLUMNS)}
    UNIQUE (run_id, crossing_id, stamp_ns)
);
CREATE INDEX IF NOT EXISTS crossing_verdicts_by_crossing ON crossing_verdicts (crossing_id, stamp_ns);
CREATE TABLE IF NOT EXISTS crossing_states ({_ddl(_CROSSING_STATE_COLUMNS)[:-1]}
);
""" + ''.join(f'ALTER TABLE crossing_verdicts ADD COLUMN {name} {kind};\n' for name, kind in CROSSING_VERSION_COLUMNS)
        + f"""UPDATE crossing_verdicts SET {_FROM_ASSESSMENTS} WHERE software_version = '';
CREATE TABLE IF NOT EXISTS crossing_verdict_versions (
    id {{id}},{_ddl(_CROSSING_VERDICT_COLUMNS + CROSSING_VERSION_COLUMNS)}
    UNIQUE (run_id, crossing_id, stamp_ns, software_version)
);
CREATE INDEX IF NOT EXISTS crossing_verdict_versions_by_version ON crossing_verdict_versions (software_version, run_id);
INSERT INTO crossing_verdict_versions ({{verdict_columns}}) SELECT {{verdict_columns}} FROM crossing_verdicts
    WHERE 1 = 1 ON CONFLICT DO NOTHING;
ALTER TABLE runs ADD COLUMN crossings INTEGER NOT NULL DEFAULT 0;   -- crossing verdicts of the run
ALTER TABLE runs ADD COLUMN damage TEXT NOT NULL DEFAULT '';       -- what a damaged bag lost ('' intact)
"""),
]
SCHEMA_VERSION = MIGRATIONS[-1][0]
#: the assessment columns the migrations 1-2 created
V2_COLUMNS = [c for c in COLUMNS if c not in dict(INTEGRITY_COLUMNS)]
_ID_DDL = {'sqlite': 'INTEGER PRIMARY KEY AUTOINCREMENT',
           'postgresql': 'BIGINT GENERATED BY DEFAULT AS IDENTITY PRIMARY KEY'}
#: columns every schema version's `assessments` had: a table without them is another application's
CORE_COLUMNS = ('run_id', 'crossing_id', 'channel_name', 'stamp_ns', 'level', 'message', 'software_version')
MIGRATION_LOCK = 1919     # advisory lock key of a migrating process (PostgreSQL)


def utc_now() -> str:
    return time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())


def check_columns(db: Connection, where: str, table_needed: bool = True, required: Sequence[str] | None = None
                  ) -> None:
    """The `assessments` table has the `required` columns (default: this schema's; a foreign one
    may not); without `table_needed` a store without the table yet passes."""
    have = db.columns('assessments')
    missing = sorted(set(COLUMNS if required is None else required) - have)
    if missing and (have or table_needed):
        raise HealthDBError(f'{where}: not a health database of this software (assessments lacks {", ".join(missing)})')


def check_readable(db: Connection, url: str) -> None:
    """A store of a schema this software reads (read-only use: nothing is created or upgraded)."""
    where = redact_url(url)
    try:
        meta = db.execute("SELECT value FROM meta WHERE key = 'schema_version'")
    except sqlite3.Error:
        raise HealthDBError(f'{where}: empty database or not a health database (no meta table)') from None
    version = int(meta[0]['value']) if meta and str(meta[0]['value']).isdigit() else None
    if version is None or version > SCHEMA_VERSION:
        raise HealthDBError(f'{where}: health database schema {version}, this software reads up to {SCHEMA_VERSION}')


def migrate(db: Connection, url: str) -> None:
    """Create the schema or apply the missing migrations, in one transaction."""
    db.begin()
    try:
        db.lock(MIGRATION_LOCK)
        db.script('CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);'
                  'CREATE TABLE IF NOT EXISTS schema_version (version INTEGER PRIMARY KEY, '
                  'description TEXT NOT NULL, applied_at TEXT NOT NULL)')
        meta = db.execute("SELECT value FROM meta WHERE key = 'schema_version'")
        logged = db.execute('SELECT MAX(version) AS v FROM schema_version')[0]['v']
        version = max(int(meta[0]['value']) if meta else 0, int(logged or 0))
        if version > SCHEMA_VERSION:
            raise ValueError(f'{redact_url(url)}: health database schema {version}, '
                             f'this software reads up to {SCHEMA_VERSION}')
        for number, description, ddl in MIGRATIONS:
            if number <= version:
                continue
            db.script(ddl.replace('{id}', _ID_DDL[db.dialect]).replace('{columns}', ', '.join(V2_COLUMNS))
                      .replace('{verdict_columns}', ', '.join(CROSSING_VERDICT_COLUMNS)))
            db.execute('INSERT INTO schema_version (version, description, applied_at) VALUES (:v, :d, :t) '
                       'ON CONFLICT DO NOTHING', {'v': number, 'd': description, 't': utc_now()})
        db.execute("INSERT INTO meta (key, value) VALUES ('schema_version', :v) "
                   'ON CONFLICT (key) DO UPDATE SET value = excluded.value', {'v': str(SCHEMA_VERSION)})
        db.commit()
    except BaseException:
        db.rollback()
        raise
