"""Crossing health history: every assessment appended to a health store, an SQLite file (stdlib
`sqlite3`, the embedded default) or a PostgreSQL server (psycopg 3), selected by URL
(`parse_db_url`): a path or ``sqlite:///PATH``, or ``postgresql://USER@HOST:PORT/DB``.

Both stores hold the same schema (`health_schema.MIGRATIONS`, applied on open) and are used
through the same `HealthDB` methods; the connection layer is `health_sql`, the per-wheel rows
`health_records`, the crossing verdicts and states over runs `crossing_db.CrossingStore`.

Safe against power loss: SQLite runs a write-ahead log with `synchronous=FULL` (a committed
assessment is on disk), PostgreSQL its own WAL; one transaction per append (per run for
`append_run`), so a cut leaves the store consistent and loses at most what was being written.
Table ``assessments`` holds one row per (run, crossing, channel, passage time); assessing the same
passage again (a replayed bag, a newer detector) updates that row instead of duplicating it.
Table ``assessment_versions`` keeps the row of every software version, so two processings of the
same runs can be compared (`diff_versions`); table ``runs`` records which run was processed with
which software version, calibration, register and settings (`RunKey`), so reprocessing an
archive adds nothing for a run already done.
"""
from __future__ import annotations

import sqlite3
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Sequence, TypeVar

from .health_records import COLUMNS, PASSAGE_KEY, HealthRecord, RunKey, from_row, health_record, to_row
from .health_schema import (CORE_COLUMNS, INTEGRITY_COLUMNS, MIGRATIONS, SCHEMA_VERSION, check_columns,
                            check_readable, migrate, utc_now)
from .health_sql import (POSTGRES_SCHEMES, SQLITE_PREFIX, HealthDBError, PostgresConnection, SqliteConnection,
                         connect_sqlite, db_error, parse_db_url, redact_url, refuse_foreign, upsert_sql)

__all__ = ['COLUMNS', 'INTEGRITY_COLUMNS', 'MIGRATIONS', 'POSTGRES_SCHEMES', 'SCHEMA_VERSION', 'SQLITE_PREFIX',
           'HealthDB', 'HealthDBError', 'HealthRecord', 'RunKey', 'VersionChange', 'check_columns',
           'connect_sqlite', 'db_error', 'diff_versions', 'health_record', 'pair_in_order', 'parse_db_url',
           'redact_url', 'refuse_foreign']

_UPSERT_LATEST = upsert_sql('assessments', COLUMNS, PASSAGE_KEY)
_UPSERT_VERSION = upsert_sql('assessment_versions', COLUMNS, PASSAGE_KEY + ('software_version',))
_RUN_KEY = [f for f in RunKey.__dataclass_fields__]
_RUN_FIELDS = _RUN_KEY + ['bag', 'passages', 'assessed', 'crossings', 'damage', 'processed_s', 'processed_at']
_UPSERT_RUN = upsert_sql('runs', _RUN_FIELDS, _RUN_KEY)


class HealthDB:
    """The health history (`parse_db_url` says which store). Use as a context manager or call
    `close()`. Opening creates the schema or upgrades it (`health_schema.migrate`)."""

    def __init__(self, path: str | Path, read_only: bool = False) -> None:
        self.dialect, target = parse_db_url(path)
        self.url = target
        self.path = Path(target) if self.dialect == 'sqlite' else None
        self.read_only = read_only
        self._depth = 0           # nesting of `transaction`
        try:
            self._db = SqliteConnection(target, read_only) if self.dialect == 'sqlite' else PostgresConnection(target)
            try:
                check_columns(self._db, redact_url(self.url), False, CORE_COLUMNS)   # before any change
                if not read_only and isinstance(self._db, SqliteConnection):
                    self._db.prepare_writes()
                check_readable(self._db, self.url) if read_only else migrate(self._db, self.url)
                check_columns(self._db, redact_url(self.url), required=CORE_COLUMNS if read_only else None)
            except BaseException:
                self._db.close()
                raise
        except sqlite3.Error as exc:
            raise db_error(self.path, exc) from None
        except OSError as exc:
            if self.dialect != 'sqlite' or isinstance(exc, ConnectionError):
                raise
            raise db_error(self.path, exc) from None

    def __enter__(self) -> HealthDB:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self._db.close()

    # -- the interface other stores of the schema use (crossing_db) --------------------------------
    @contextmanager
    def transaction(self) -> Iterator[None]:
        """One transaction around the block; nested blocks join the outer one (committed or rolled
        back with it). A database failure becomes a one-line `HealthDBError`."""
        if self._depth:
            self._depth += 1
            try:
                yield
            finally:
                self._depth -= 1
            return
        self._depth = 1
        try:
            self._db.begin()
            yield
            self._db.commit()
        except self._db.errors as exc:
            self._rollback()
            raise self._db.error(exc) from None
        except BaseException:
            self._rollback()
            raise
        finally:
            self._depth = 0

    def _rollback(self) -> None:
        try:
            self._db.rollback()
        except self._db.errors:     # the connection is gone: nothing was committed
            pass

    def lock(self, key: int) -> None:
        """Inside a transaction: serialize with every other writer taking `key` until it ends."""
        self._db.lock(key)

    def execute(self, sql: str, params: Any = ()) -> list[dict]:
        """One statement (``:name`` parameters on both stores); the rows as dicts."""
        return self._db.execute(sql, params)

    def executemany(self, sql: str, rows: Sequence[dict]) -> None:
        if rows:
            self._db.executemany(sql, rows)

    def tables(self) -> set[str]:
        return self._db.tables()

    # -- per-wheel assessments and runs -------------------------------------------------------------
    def schema_versions(self) -> list[int]:
        """The migrations applied to this store, oldest first."""
        return [int(r['version']) for r in self._db.execute('SELECT version FROM schema_version ORDER BY version')]

    def _write(self, records: Iterable[HealthRecord]) -> None:
        rows = [to_row(r) for r in records]
        self.executemany(_UPSERT_LATEST, rows)
        self.executemany(_UPSERT_VERSION, rows)

    def append(self, record: HealthRecord) -> None:
        """Store one assessment in its own transaction (a re-assessed passage replaces its row)."""
        with self.transaction():
            self._write([record])

    def append_run(self, key: RunKey, records: Sequence[HealthRecord], bag: str = '', processed_s: float = 0.0,
                   crossings: int = 0, damage: str = '') -> None:
        """Every assessment of one processed run and its `runs` row (with the number of crossing
        verdicts and what a damaged bag lost), in one transaction: a run is either stored whole or
        not at all (an interrupted fleet job is simply run again). Inside an outer `transaction`,
        e.g. with the run's crossing verdicts, it joins that one."""
        run = {**asdict(key), 'bag': str(bag), 'passages': len(records),
               'assessed': sum(bool(r.assessed) for r in records), 'crossings': int(crossings),
               'damage': str(damage), 'processed_s': float(processed_s), 'processed_at': utc_now()}
        with self.transaction():
            self._write(records)
            self._db.execute(_UPSERT_RUN, run)

    def processed(self, key: RunKey) -> bool:
        """Whether this run was processed already with this software version, calibration, register
        and settings."""
        return self.processed_bag(key) is not None

    def processed_bag(self, key: RunKey) -> str | None:
        """The bag this run was processed from with this key, None if it was not."""
        rows = self._db.execute('SELECT bag FROM runs WHERE ' + ' AND '.join(f'{c} = :{c}' for c in _RUN_KEY),
                                asdict(key))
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
        return [from_row(r) for r in rows]

    def version_records(self, software_version: str) -> list[HealthRecord]:
        """Every assessment stored by one software version, in passage order."""
        rows = self._db.execute('SELECT * FROM assessment_versions WHERE software_version = :v '
                                'ORDER BY run_id, crossing_id, channel_name, stamp_ns', {'v': software_version})
        return [from_row(r) for r in rows]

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


@dataclass(frozen=True)
class VersionChange:
    """One passage whose verdict or level differs between two software versions (`diff_versions`);
    `before`/`after` is None when only one version has the passage."""
    run_id: str
    crossing_id: str
    channel_name: str
    before: HealthRecord | None
    after: HealthRecord | None


_VERDICT_FIELDS = ('level', 'assessed', 'type1_detected', 'type2_detected')
T = TypeVar('T')


def pair_in_order(side_a: Iterable[T], side_b: Iterable[T], key: Callable[[T], tuple]
                  ) -> Iterator[tuple[tuple, T | None, T | None]]:
    """(key, a, b) for the items of two processings of the same runs, paired by `key` (its first
    element is the run) and order: the k-th item of a key in A with the k-th in B, so a localizer
    that places an impact a few samples off still pairs; an item only one side has comes with
    None. Runs only one side processed are left out (nothing to compare)."""
    groups: dict[tuple, tuple[list[T], list[T]]] = {}
    for side, items in enumerate((side_a, side_b)):
        for item in items:
            groups.setdefault(key(item), ([], []))[side].append(item)
    runs = [{k[0] for k, pair in groups.items() if pair[side]} for side in (0, 1)]
    for k in sorted(groups):
        if k[0] not in runs[0] or k[0] not in runs[1]:
            continue
        a, b = groups[k]
        for i in range(max(len(a), len(b))):
            yield k, a[i] if i < len(a) else None, b[i] if i < len(b) else None


def check_versions(known: Sequence[str], *wanted: str, what: str = 'assessments') -> None:
    for v in wanted:
        if v not in known:
            raise ValueError(f'no {what} of software version {v!r} (stored: {", ".join(known) or "none"})')


def diff_versions(db: HealthDB, version_a: str, version_b: str) -> list[VersionChange]:
    """Passages of the runs both versions processed whose verdict (assessed, type 1, type 2) or
    level differs, paired by run, crossing, channel and order in the run (`pair_in_order`)."""
    check_versions(db.software_versions(), version_a, version_b)
    out: list[VersionChange] = []
    for k, ra, rb in pair_in_order(db.version_records(version_a), db.version_records(version_b),
                                   lambda r: (r.run_id, r.crossing_id, r.channel_name)):
        if ra is None or rb is None or any(getattr(ra, f) != getattr(rb, f) for f in _VERDICT_FIELDS):
            out.append(VersionChange(k[0], k[1], k[2], ra, rb))
    return out
