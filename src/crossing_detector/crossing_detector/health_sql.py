"""The connection layer of the health store: which store an address names (`parse_db_url`), an
SQLite file (stdlib `sqlite3`) or a PostgreSQL server (psycopg 3), and one small connection
interface over both (`SqliteConnection`, `PostgresConnection`: begin/commit/rollback, `execute`
with ``:name`` parameters returning dict rows, `executemany`, `script`, `lock`, `tables`), so the
schema (`health_schema`) and the stores (`health_db.HealthDB`, `crossing_db.CrossingStore`) hold
no dialect-specific code beyond the auto-increment key.
"""
from __future__ import annotations

import re
import sqlite3
from pathlib import Path
from typing import Any, Sequence

POSTGRES_SCHEMES = ('postgresql', 'postgres')
SQLITE_PREFIX = 'sqlite:///'
#: every table of the suite's schema (a file holding only some of them is still a health store)
SUITE_TABLES = frozenset({'meta', 'schema_version', 'assessments', 'assessment_versions', 'runs',
                          'crossing_verdicts', 'crossing_verdict_versions', 'crossing_states'})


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
    tables.discard('sqlite_sequence')
    if tables and not tables <= SUITE_TABLES and not {'meta', 'assessments'} <= tables:
        raise HealthDBError(f'{path}: not a health database (it has tables {", ".join(sorted(tables))})')


def statements(sql: str) -> list[str]:
    """The statements of a DDL script (no ';' inside the suite's statements), comments removed."""
    text = re.sub(r'--[^\n]*', '', sql)
    return [s.strip() for s in text.split(';') if s.strip()]


class SqliteConnection:
    """The embedded store: one file, WAL, synchronous=FULL; concurrent writers wait for the lock
    (``BEGIN IMMEDIATE``: one writing transaction at a time, so `lock` has nothing to add).
    `read_only` writes nothing (`connect_sqlite`)."""
    dialect = 'sqlite'
    errors: type[Exception] = sqlite3.Error    # what its calls raise on a database failure

    def __init__(self, path: str, read_only: bool = False) -> None:
        target = Path(path)
        self.path = target
        self.conn = connect_sqlite(target, read_only)
        self.conn.row_factory = sqlite3.Row
        try:
            refuse_foreign(self.conn, target)
        except BaseException:
            self.conn.close()
            raise

    def error(self, exc: BaseException) -> HealthDBError:
        """One line for a failure of this store."""
        return db_error(self.path, exc)

    def prepare_writes(self) -> None:
        """WAL and synchronous=FULL, once the file is known to be a health store (they change it)."""
        self.conn.execute('PRAGMA journal_mode=WAL')
        self.conn.execute('PRAGMA synchronous=FULL')

    def begin(self) -> None:
        self.conn.execute('BEGIN IMMEDIATE')

    def lock(self, key: int) -> None:
        """Serialize with other writers holding `key` until the end of the transaction."""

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
        for statement in statements(sql):
            self.conn.execute(statement)

    def tables(self) -> set[str]:
        return {r['name'] for r in self.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}

    def columns(self, table: str) -> set[str]:
        return {r['name'] for r in self.execute(f'PRAGMA table_info({table})')}

    def close(self) -> None:
        self.conn.close()


class PostgresConnection:
    """A PostgreSQL server through psycopg 3; named parameters are written ``:name`` as for SQLite."""
    dialect = 'postgresql'

    def __init__(self, url: str) -> None:
        import psycopg
        from psycopg.rows import dict_row
        self.url = url
        self.errors: type[Exception] = psycopg.Error
        try:
            self.conn = psycopg.connect(url, row_factory=dict_row, autocommit=True, connect_timeout=10)
        except psycopg.Error as exc:
            raise ConnectionError(f'health database {redact_url(url)}: '
                                  f'{str(exc).strip().splitlines()[0] if str(exc).strip() else exc}') from None

    def error(self, exc: BaseException) -> HealthDBError:
        """One line for a failure of this store (a lost server, a constraint), without the password."""
        text = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        return HealthDBError(f'{redact_url(self.url)}: health database error: {text}')

    @staticmethod
    def _sql(sql: str) -> str:
        return re.sub(r'(?<![:\w]):(\w+)', r'%(\1)s', sql.replace('%', '%%'))

    def begin(self) -> None:
        self.conn.execute('BEGIN')

    def lock(self, key: int) -> None:
        """Serialize with other sessions holding `key` until the end of the transaction (an
        advisory lock: e.g. one migrating process, one crossing-state update at a time)."""
        self.conn.execute('SELECT pg_advisory_xact_lock(%s)', (int(key),))

    def commit(self) -> None:
        self.conn.execute('COMMIT')

    def rollback(self) -> None:
        if not self.conn.closed:
            self.conn.execute('ROLLBACK')

    def execute(self, sql: str, params: Any = ()) -> list[dict]:
        cur = self.conn.execute(self._sql(sql), params or None)
        return list(cur.fetchall()) if cur.description else []

    def executemany(self, sql: str, rows: Sequence[dict]) -> None:
        with self.conn.cursor() as cur:
            cur.executemany(self._sql(sql), rows)

    def script(self, sql: str) -> None:
        for statement in statements(sql):
            self.conn.execute(statement)

    def tables(self) -> set[str]:
        return {r['table_name'] for r in self.execute(
            'SELECT table_name FROM information_schema.tables WHERE table_schema = current_schema()')}

    def columns(self, table: str) -> set[str]:
        return {r['column_name'] for r in self.execute(
            'SELECT column_name FROM information_schema.columns WHERE table_schema = current_schema() '
            'AND table_name = :t', {'t': table})}

    def close(self) -> None:
        self.conn.close()


Connection = SqliteConnection | PostgresConnection


def upsert_sql(table: str, columns: Sequence[str], key: Sequence[str]) -> str:
    """INSERT of one row of `columns` (``:name`` parameters) that replaces the row of the same `key`."""
    update = ', '.join(f'{c} = excluded.{c}' for c in columns if c not in key)
    return (f'INSERT INTO {table} ({", ".join(columns)}) VALUES ({", ".join(":" + c for c in columns)}) '
            f'ON CONFLICT ({", ".join(key)}) DO UPDATE SET {update}')
