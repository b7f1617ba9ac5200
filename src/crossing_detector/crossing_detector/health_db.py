"""Crossing health history: every assessment appended to a health store, an SQLite file (stdlib
`sqlite3`, the embedded default) or a PostgreSQL server (psycopg 3), selected by URL
(`parse_db_url`): a path or ``sqlite:///PATH``, or ``postgresql://USER@HOST:PORT/DB``.

Both stores hold the same schema, created and upgraded by the numbered `MIGRATIONS` (table
``schema_version`` lists the applied ones; ``meta.schema_version`` is the current one), and are
used through the same `HealthDB` methods.

Safe against power loss: SQLite runs a write-ahead log with `synchronous=FULL` (a committed
assessment is on disk), PostgreSQL its own WAL; one transaction per append (per run for
`append_run`), so a cut leaves the store consistent and loses at most what was being written.
Table ``assessments`` holds one row per (run, crossing, channel, passage time); assessing the same
passage again (a replayed bag, a newer detector) updates that row instead of duplicating it.
Table ``assessment_versions`` keeps the row of every software version, so two processings of the
same runs can be compared (`diff_versions`); table ``runs`` records which run was processed with
which software version, calibration, register and settings (`RunKey`), so reprocessing an
archive adds nothing for a run already done.

Only the scalars of an assessment are kept (the windows stay in the bags), so the store grows
by about 0.5 kB per passage and software version. The rows are what an asset engineer compares
over months (thesis 5.4.2: nominal, degraded, repaired states of one crossing).
"""
from __future__ import annotations

import json
import re
import sqlite3
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, Sequence

if TYPE_CHECKING:
    from .assess import DetectorConfig
    from .evaluation import Evaluation
    from .passage import Passage

POSTGRES_SCHEMES = ('postgresql', 'postgres')
SQLITE_PREFIX = 'sqlite:///'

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

#: (version, description, DDL); `{id}` is the dialect's auto-increment primary key, `{columns}`
#: the columns of migrations 1-2 (`_V2_COLUMNS`). Frozen once released: a schema change is a new
#: entry (existing stores are upgraded on open).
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
]
SCHEMA_VERSION = MIGRATIONS[-1][0]
_ID_DDL = {'sqlite': 'INTEGER PRIMARY KEY AUTOINCREMENT',
           'postgresql': 'BIGINT GENERATED BY DEFAULT AS IDENTITY PRIMARY KEY'}


def parse_db_url(url: str | Path) -> tuple[str, str]:
    """('sqlite', file path) or ('postgresql', conninfo URL) of a health store address: a path,
    ``sqlite:///PATH`` or ``postgresql://...`` (``postgres://`` too). The one place URLs are read."""
    text = str(url).strip()
    if not text:
        raise ValueError('empty health database address')
    scheme = re.match(r'^([A-Za-z][A-Za-z0-9+.-]*)://', text)
    if scheme is None:
        return 'sqlite', str(Path(text).expanduser())
    name = scheme.group(1).lower()
    if name in POSTGRES_SCHEMES:
        return 'postgresql', text
    if text.startswith(SQLITE_PREFIX):
        return 'sqlite', str(Path(text[len(SQLITE_PREFIX) - 1:]).expanduser())
    raise ValueError(f'health database {text!r}: unsupported scheme {name!r} '
                     f'(a file path, sqlite:///PATH or postgresql://USER@HOST:PORT/DB)')


def redact_url(url: str) -> str:
    """The address without its password, for messages and logs."""
    return re.sub(r'(://[^:/@]+):[^@/]*@', r'\1:***@', str(url))


@dataclass
class HealthRecord:
    """One assessment as stored (a row of `assessments` without its id)."""
    run_id: str
    crossing_id: str
    crossing_type: str
    stamp_ns: int
    speed_mps: float
    direction: str
    wheel: str
    channel_name: str
    complete: bool
    assessed: bool
    calibration_state: str
    band1_hz: tuple[float, float]
    band2_hz: tuple[float, float]
    dj: float
    type1_band1_threshold: float
    type1_band2_threshold: float
    type2_band2_threshold: float
    level: int
    message: str
    software_version: str
    gamma: float | None = None
    sawp_band1_at_impact: float | None = None
    sawp_band2_at_impact: float | None = None
    impact_distance_m: float | None = None
    type1_detected: bool | None = None
    type1_severity: float | None = None
    type2_detected: bool | None = None
    type2_severity: float | None = None
    type2_distances_m: list[float] = field(default_factory=list)
    flags: list[str] = field(default_factory=list)
    position_sigma_m: float | None = None       # INTEGRITY_COLUMNS (None: stored before migration 3)
    impact_where_expected: bool | None = None


_COLUMNS = [f.name for f in fields(HealthRecord) if f.name not in ('band1_hz', 'band2_hz')] + [
    'band1_lo_hz', 'band1_hi_hz', 'band2_lo_hz', 'band2_hi_hz']
_V2_COLUMNS = [c for c in _COLUMNS if c not in dict(INTEGRITY_COLUMNS)]
_BOOLS = ('complete', 'assessed', 'type1_detected', 'type2_detected', 'impact_where_expected')


def _to_row(r: HealthRecord) -> dict:
    row = asdict(r)
    row['band1_lo_hz'], row['band1_hi_hz'] = (float(v) for v in row.pop('band1_hz'))
    row['band2_lo_hz'], row['band2_hi_hz'] = (float(v) for v in row.pop('band2_hz'))
    row['flags'] = json.dumps(list(r.flags))
    row['type2_distances_m'] = json.dumps([round(float(d), 4) for d in r.type2_distances_m])
    for name in _BOOLS:
        if row[name] is not None:
            row[name] = int(bool(row[name]))
    return row


def _from_row(row: dict) -> HealthRecord:
    d = {k: v for k, v in row.items() if k != 'id'}
    d['band1_hz'] = (d.pop('band1_lo_hz'), d.pop('band1_hi_hz'))
    d['band2_hz'] = (d.pop('band2_lo_hz'), d.pop('band2_hi_hz'))
    d['flags'] = json.loads(d['flags'])
    d['type2_distances_m'] = json.loads(d['type2_distances_m'])
    for name in _BOOLS:
        if d[name] is not None:
            d[name] = bool(d[name])
    return HealthRecord(**d)


@dataclass(frozen=True)
class RunKey:
    """What makes two processings of a run the same: reprocessing with an equal key adds nothing."""
    run_id: str
    software_version: str
    calibration_hash: str
    register_hash: str
    settings_hash: str


@dataclass(frozen=True)
class VersionChange:
    """One passage whose verdict or level differs between two software versions (`diff_versions`);
    `before`/`after` is None when only one version has the passage."""
    run_id: str
    crossing_id: str
    channel_name: str
    before: HealthRecord | None
    after: HealthRecord | None


_PASSAGE_KEY = ('run_id', 'crossing_id', 'channel_name', 'stamp_ns')
_VERDICT_FIELDS = ('level', 'assessed', 'type1_detected', 'type2_detected')


class HealthDBError(ValueError):
    """The health database cannot be used (not SQLite, damaged, foreign, unwritable); one line."""


def db_error(path: Path | None, exc: BaseException) -> HealthDBError:
    """One line naming the file and the cause for an sqlite3 or OS error on the database."""
    text = (str(exc).splitlines() or [type(exc).__name__])[0]
    if isinstance(exc, sqlite3.DatabaseError) and ('not a database' in text or 'malformed' in text):
        return HealthDBError(f'{path}: not a usable SQLite health database ({text})')
    if 'readonly' in text or 'read-only' in text or getattr(exc, 'errno', None) == 30:
        return HealthDBError(f'{path}: cannot write the health database, the file or its folder is read-only ({text})')
    if 'unable to open' in text:
        return HealthDBError(f'{path}: cannot open the health database ({text}; is its folder writable?)')
    return HealthDBError(f'{path}: health database error: {text}')


def connect_sqlite(path: Path, read_only: bool) -> sqlite3.Connection:
    """An sqlite3 connection (WAL is set once the file is known to be a health store); `read_only`:
    nothing is written, not even WAL index files (URI ``mode=ro``, or ``immutable=1`` where the
    file or its folder cannot be written, e.g. a database on read-only media)."""
    if path.is_dir():
        raise HealthDBError(f'{path}: is a directory, not a health database file')
    if not read_only:
        path.parent.mkdir(parents=True, exist_ok=True)
        return sqlite3.connect(str(path), timeout=120.0, isolation_level=None)
    if not path.is_file():
        raise HealthDBError(f'{path}: health database does not exist')
    uri = path.resolve().as_uri()
    conn = sqlite3.connect(f'{uri}?mode=ro', uri=True, timeout=120.0, isolation_level=None)
    try:
        conn.execute('SELECT COUNT(*) FROM sqlite_master').fetchone()
        return conn
    except sqlite3.OperationalError:    # a WAL database whose folder we cannot write
        conn.close()
    return sqlite3.connect(f'{uri}?immutable=1', uri=True, isolation_level=None)


def refuse_foreign(conn: sqlite3.Connection, path: Path) -> None:
    """Another application's database is refused, not given the suite's tables."""
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    if tables and not {'meta', 'assessments'} <= tables:
        raise HealthDBError(f'{path}: not a health database (it has tables {", ".join(sorted(tables))})')


#: columns every schema version's `assessments` had: a table without them is another application's
_CORE_COLUMNS = ('run_id', 'crossing_id', 'channel_name', 'stamp_ns', 'level', 'message', 'software_version')


def check_columns(db, where: str, table_needed: bool = True, required: Sequence[str] | None = None) -> None:
    """The `assessments` table has the `required` columns (default: this schema's; a foreign one
    may not); without `table_needed` a store without the table yet passes."""
    if db.dialect == 'sqlite':
        have = {r['name'] for r in db.execute('PRAGMA table_info(assessments)')}
    else:
        have = {r['column_name'] for r in db.execute(
            "SELECT column_name FROM information_schema.columns WHERE table_name = 'assessments'")}
    missing = sorted(set(_COLUMNS if required is None else required) - have)
    if missing and (have or table_needed):
        raise HealthDBError(f'{where}: not a health database of this software (assessments lacks {", ".join(missing)})')


class _Sqlite:
    """The embedded store: one file, WAL, synchronous=FULL; concurrent writers wait for the lock.
    `read_only` writes nothing (`connect_sqlite`)."""
    dialect = 'sqlite'

    def __init__(self, path: str, read_only: bool = False) -> None:
        target = Path(path)
        self.conn = connect_sqlite(target, read_only)
        self.conn.row_factory = sqlite3.Row
        try:
            refuse_foreign(self.conn, target)
        except BaseException:
            self.conn.close()
            raise

    def prepare_writes(self) -> None:
        """WAL and synchronous=FULL, once the file is known to be a health store (they change it)."""
        self.conn.execute('PRAGMA journal_mode=WAL')
        self.conn.execute('PRAGMA synchronous=FULL')

    def begin(self, exclusive: bool = False) -> None:
        self.conn.execute('BEGIN IMMEDIATE')

    def commit(self) -> None:
        self.conn.execute('COMMIT')

    def rollback(self) -> None:
        if self.conn.in_transaction:
            self.conn.execute('ROLLBACK')

    def execute(self, sql: str, params: Any = ()) -> list[dict]:
        cur = self.conn.execute(sql, params)
        return [dict(r) for r in cur.fetchall()] if cur.description else []

    def executemany(self, sql: str, rows: Sequence[dict]) -> None:
        self.conn.executemany(sql, rows)

    def script(self, sql: str) -> None:
        for statement in _statements(sql):
            self.conn.execute(statement)

    def close(self) -> None:
        self.conn.close()


class _Postgres:
    """A PostgreSQL server through psycopg 3; named parameters are written ``:name`` as for SQLite."""
    dialect = 'postgresql'

    def __init__(self, url: str) -> None:
        import psycopg
        from psycopg.rows import dict_row
        try:
            self.conn = psycopg.connect(url, row_factory=dict_row, autocommit=True, connect_timeout=10)
        except psycopg.Error as exc:
            raise ConnectionError(f'health database {redact_url(url)}: '
                                  f'{str(exc).strip().splitlines()[0] if str(exc).strip() else exc}') from None

    @staticmethod
    def _sql(sql: str) -> str:
        return re.sub(r'(?<![:\w]):(\w+)', r'%(\1)s', sql.replace('%', '%%'))

    def begin(self, exclusive: bool = False) -> None:
        self.conn.execute('BEGIN')
        if exclusive:   # one migrating process at a time
            self.conn.execute('SELECT pg_advisory_xact_lock(1919)')

    def commit(self) -> None:
        self.conn.execute('COMMIT')

    def rollback(self) -> None:
        self.conn.execute('ROLLBACK')

    def execute(self, sql: str, params: Any = ()) -> list[dict]:
        cur = self.conn.execute(self._sql(sql), params or None)
        return list(cur.fetchall()) if cur.description else []

    def executemany(self, sql: str, rows: Sequence[dict]) -> None:
        with self.conn.cursor() as cur:
            cur.executemany(self._sql(sql), rows)

    def script(self, sql: str) -> None:
        for statement in _statements(sql):
            self.conn.execute(statement)

    def close(self) -> None:
        self.conn.close()


def _statements(sql: str) -> list[str]:
    """The statements of a DDL script (no ';' inside the suite's statements), comments removed."""
    text = re.sub(r'--[^\n]*', '', sql)
    return [s.strip() for s in text.split(';') if s.strip()]


def _upsert(table: str, key: Sequence[str]) -> str:
    cols = ', '.join(_COLUMNS)
    marks = ', '.join(f':{c}' for c in _COLUMNS)
    update = ', '.join(f'{c} = excluded.{c}' for c in _COLUMNS)
    return (f'INSERT INTO {table} ({cols}) VALUES ({marks}) '
            f'ON CONFLICT ({", ".join(key)}) DO UPDATE SET {update}')


_UPSERT_LATEST = _upsert('assessments', _PASSAGE_KEY)
_UPSERT_VERSION = _upsert('assessment_versions', _PASSAGE_KEY + ('software_version',))
_RUN_FIELDS = [f.name for f in fields(RunKey)] + ['bag', 'passages', 'assessed', 'processed_s', 'processed_at']


class HealthDB:
    """The health history (`parse_db_url` says which store). Use as a context manager or call
    `close()`. Opening creates the schema or upgrades it (`MIGRATIONS`)."""

    def __init__(self, path: str | Path, read_only: bool = False) -> None:
        self.dialect, target = parse_db_url(path)
        self.url = target
        self.path = Path(target) if self.dialect == 'sqlite' else None
        self.read_only = read_only
        try:
            self._db = _Sqlite(target, read_only) if self.dialect == 'sqlite' else _Postgres(target)
            self._conn = self._db.conn
            try:
                check_columns(self._db, redact_url(self.url), False, _CORE_COLUMNS)   # before any change
                if not read_only and isinstance(self._db, _Sqlite):   # i.e. dialect sqlite
                    self._db.prepare_writes()
                self._check_readable() if read_only else self._migrate()
                check_columns(self._db, redact_url(self.url), required=_CORE_COLUMNS if read_only else None)
            except BaseException:
                self._db.close()
                raise
        except sqlite3.Error as exc:
            raise db_error(self.path, exc) from None
        except OSError as exc:
            if self.dialect != 'sqlite' or isinstance(exc, ConnectionError):
                raise
            raise db_error(self.path, exc) from None

    def _check_readable(self) -> None:
        """read_only: a store of a schema this software reads (nothing is created or upgraded)."""
        where = redact_url(self.url)
        try:
            meta = self._db.execute("SELECT value FROM meta WHERE key = 'schema_version'")
        except sqlite3.Error:
            raise HealthDBError(f'{where}: empty database or not a health database (no meta table)') from None
        version = int(meta[0]['value']) if meta and str(meta[0]['value']).isdigit() else None
        if version is None or version > SCHEMA_VERSION:
            raise HealthDBError(f'{where}: health database schema {version}, '
                                f'this software reads up to {SCHEMA_VERSION}')

    def _migrate(self) -> None:
        db = self._db
        db.begin(exclusive=True)
        try:
            db.script('CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);'
                      'CREATE TABLE IF NOT EXISTS schema_version (version INTEGER PRIMARY KEY, '
                      'description TEXT NOT NULL, applied_at TEXT NOT NULL)')
            meta = db.execute("SELECT value FROM meta WHERE key = 'schema_version'")
            logged = db.execute('SELECT MAX(version) AS v FROM schema_version')[0]['v']
            version = max(int(meta[0]['value']) if meta else 0, int(logged or 0))
            if version > SCHEMA_VERSION:
                raise ValueError(f'{redact_url(self.url)}: health database schema {version}, '
                                 f'this software reads up to {SCHEMA_VERSION}')
            for number, description, ddl in MIGRATIONS:
                if number <= version:
                    continue
                db.script(ddl.replace('{id}', _ID_DDL[db.dialect]).replace('{columns}', ', '.join(_V2_COLUMNS)))
                db.execute('INSERT INTO schema_version (version, description, applied_at) VALUES (:v, :d, :t) '
                           'ON CONFLICT DO NOTHING', {'v': number, 'd': description, 't': _utc_now()})
            db.execute("INSERT INTO meta (key, value) VALUES ('schema_version', :v) "
                       'ON CONFLICT (key) DO UPDATE SET value = excluded.value', {'v': str(SCHEMA_VERSION)})
            db.commit()
        except BaseException:
            db.rollback()
            raise

    def __enter__(self) -> HealthDB:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self._db.close()

    def schema_versions(self) -> list[int]:
        """The migrations applied to this store, oldest first."""
        return [int(r['version']) for r in self._db.execute('SELECT version FROM schema_version ORDER BY version')]

    def _write(self, records: Iterable[HealthRecord], run: tuple[RunKey, dict] | None = None) -> None:
        rows = [_to_row(r) for r in records]
        db = self._db
        db.begin()
        try:
            if rows:
                db.executemany(_UPSERT_LATEST, rows)
                db.executemany(_UPSERT_VERSION, rows)
            if run is not None:
                values = {**asdict(run[0]), **run[1], 'processed_at': _utc_now()}
                cols = ', '.join(_RUN_FIELDS)
                update = ', '.join(f'{c} = excluded.{c}' for c in _RUN_FIELDS[5:])
                db.execute(f'INSERT INTO runs ({cols}) VALUES ({", ".join(":" + c for c in _RUN_FIELDS)}) '
                           f'ON CONFLICT ({", ".join(_RUN_FIELDS[:5])}) DO UPDATE SET {update}', values)
            db.commit()
        except sqlite3.Error as exc:
            db.rollback()
            raise db_error(self.path, exc) from None
        except BaseException:
            db.rollback()
            raise

    def append(self, record: HealthRecord) -> None:
        """Store one assessment in its own transaction (a re-assessed passage replaces its row)."""
        self._write([record])

    def append_run(self, key: RunKey, records: Sequence[HealthRecord], bag: str = '',
                   processed_s: float = 0.0) -> None:
        """Every assessment of one processed run and its `runs` row, in one transaction: a run is
        either stored whole or not at all (an interrupted fleet job is simply run again)."""
        self._write(records, (key, {'bag': str(bag), 'passages': len(records),
                                    'assessed': sum(bool(r.assessed) for r in records),
                                    'processed_s': float(processed_s)}))

    def processed(self, key: RunKey) -> bool:
        """Whether this run was processed already with this software version, calibration, register
        and settings."""
        return self.processed_bag(key) is not None

    def processed_bag(self, key: RunKey) -> str | None:
        """The bag this run was processed from with this key, None if it was not."""
        rows = self._db.execute(
            'SELECT bag FROM runs WHERE run_id = :run_id AND software_version = :software_version AND '
            'calibration_hash = :calibration_hash AND register_hash = :register_hash AND '
            'settings_hash = :settings_hash', asdict(key))
        return rows[0]['bag'] if rows else None

    def runs(self) -> list[dict]:
        """The `runs` rows (one per processing), oldest first."""
        return self._db.execute('SELECT * FROM runs ORDER BY processed_at, run_id')

    def history(self, crossing_id: str, since_ns: int | None = None, until_ns: int | None = None
                ) -> list[HealthRecord]:
        """Every assessment of one crossing, oldest first, optionally within [since_ns, until_ns]."""
        rows = self._db.execute(
            'SELECT * FROM assessments WHERE crossing_id = :c AND stamp_ns >= :lo AND stamp_ns <= :hi '
            'ORDER BY stamp_ns, run_id, channel_name',
            {'c': crossing_id, 'lo': -2**63 if since_ns is None else int(since_ns),
             'hi': 2**63 - 1 if until_ns is None else int(until_ns)})
        return [_from_row(r) for r in rows]

    def version_records(self, software_version: str) -> list[HealthRecord]:
        """Every assessment stored by one software version, in passage order."""
        rows = self._db.execute('SELECT * FROM assessment_versions WHERE software_version = :v '
                                'ORDER BY run_id, crossing_id, channel_name, stamp_ns', {'v': software_version})
        return [_from_row(r) for r in rows]

    def software_versions(self) -> list[str]:
        return [r['software_version'] for r in self._db.execute(
            'SELECT DISTINCT software_version FROM assessment_versions ORDER BY software_version')]

    def crossing_ids(self) -> list[str]:
        return [r['crossing_id'] for r in self._db.execute(
            'SELECT DISTINCT crossing_id FROM assessments ORDER BY crossing_id')]

    def run_ids(self) -> list[str]:
        """Runs in the order of their first passage."""
        return [r['run_id'] for r in self._db.execute(
            'SELECT run_id FROM assessments GROUP BY run_id ORDER BY MIN(stamp_ns), run_id')]

    def count(self) -> int:
        return int(self._db.execute('SELECT COUNT(*) AS n FROM assessments')[0]['n'])


def diff_versions(db: HealthDB, version_a: str, version_b: str) -> list[VersionChange]:
    """Passages of the runs both versions processed whose verdict (assessed, type 1, type 2) or
    level differs. Passages are paired by run, crossing, channel and order in the run (the k-th
    passage of a crossing in A with the k-th in B), so a localizer that places the impact a few
    samples off still pairs; a passage only one version found comes with the other side None."""
    known = db.software_versions()
    for v in (version_a, version_b):
        if v not in known:
            raise ValueError(f'no assessments of software version {v!r} (stored: {", ".join(known) or "none"})')
    groups: dict[tuple[str, str, str], list[list[HealthRecord]]] = {}
    for side, version in enumerate((version_a, version_b)):
        for r in db.version_records(version):
            groups.setdefault((r.run_id, r.crossing_id, r.channel_name), [[], []])[side].append(r)
    runs_a = {k[0] for k, (a, _) in groups.items() if a}
    runs_b = {k[0] for k, (_, b) in groups.items() if b}
    out: list[VersionChange] = []
    for key in sorted(groups):
        if key[0] not in runs_a or key[0] not in runs_b:
            continue   # a run only one version processed: nothing to compare
        a, b = groups[key]
        for i in range(max(len(a), len(b))):
            ra = a[i] if i < len(a) else None
            rb = b[i] if i < len(b) else None
            if ra is None or rb is None or any(getattr(ra, f) != getattr(rb, f) for f in _VERDICT_FIELDS):
                out.append(VersionChange(key[0], key[1], key[2], ra, rb))
    return out


def _utc_now() -> str:
    return time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())


def health_record(passage: Passage, evaluation: Evaluation, config: DetectorConfig,
                  software_version: str) -> HealthRecord:
    """The stored row of one evaluated passage; verdict columns NULL when it was not assessed."""
    a = evaluation.assessment if evaluation.assessed else None
    return HealthRecord(
        run_id=passage.run_id, crossing_id=passage.crossing_id, crossing_type=passage.crossing_type,
        stamp_ns=int(passage.stamp_ns), speed_mps=float(passage.speed_mps), direction=passage.direction,
        wheel=passage.wheel, channel_name=passage.channel_name, complete=bool(passage.complete),
        assessed=a is not None, calibration_state=evaluation.calibration_state,
        band1_hz=config.band1_hz, band2_hz=config.band2_hz, dj=config.dj,
        type1_band1_threshold=config.type1_band1_threshold, type1_band2_threshold=config.type1_band2_threshold,
        type2_band2_threshold=config.type2_band2_threshold, level=int(evaluation.level),
        message=evaluation.message, software_version=software_version,
        gamma=None if a is None else a.gamma,
        sawp_band1_at_impact=None if a is None else a.sawp_band1_at_impact,
        sawp_band2_at_impact=None if a is None else a.sawp_band2_at_impact,
        impact_distance_m=float(passage.distance_m[a.impact_index]) if a is not None else None,
        type1_detected=None if a is None else a.type1_detected,
        type1_severity=None if a is None else a.type1_severity,
        type2_detected=None if a is None else a.type2_detected,
        type2_severity=None if a is None else a.type2_severity,
        type2_distances_m=[] if a is None else [float(passage.distance_m[i]) for i in a.type2_indices],
        flags=list(passage.flags),
        position_sigma_m=float(passage.position_sigma_m),
        impact_where_expected=bool(passage.impact_where_expected))
