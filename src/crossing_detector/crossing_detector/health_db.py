"""Crossing health history: every assessment appended to an SQLite database (stdlib `sqlite3`).

Safe against power loss: write-ahead log with `synchronous=FULL` (a committed assessment is on
disk), one transaction per append, so a cut leaves the file consistent and loses at most the
assessment being written. One row per (run, crossing, channel, passage time); assessing the same
passage again (a replayed bag, a newer detector) updates that row instead of duplicating it.

Only the scalars of an assessment are kept (the windows stay in the bags), so the database grows
by about 0.5 kB per passage. The rows are what an asset engineer compares over months
(thesis 5.4.2: nominal, degraded, repaired states of one crossing).
"""
from __future__ import annotations

import json
import sqlite3
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .assess import DetectorConfig
    from .evaluation import Evaluation
    from .passage import Passage

SCHEMA_VERSION = 1
#: localization integrity of the passage (issue 16): (column, SQL type); added to an older file's
#: table on open (NULL for its rows)
INTEGRITY_COLUMNS = (('position_sigma_m', 'REAL'),        # 1-sigma along-track position at the impact [m]
                     ('impact_where_expected', 'INTEGER'))  # impact found where the position put it

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (
    key   TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS assessments (
    id                   INTEGER PRIMARY KEY AUTOINCREMENT,
    run_id               TEXT    NOT NULL,
    crossing_id          TEXT    NOT NULL,
    crossing_type        TEXT    NOT NULL,
    stamp_ns             INTEGER NOT NULL,  -- time the wheel passed the impact [ns since epoch]
    speed_mps            REAL    NOT NULL,
    direction            TEXT    NOT NULL,  -- facing | trailing
    wheel                TEXT    NOT NULL,  -- leading | rear
    channel_name         TEXT    NOT NULL,
    complete             INTEGER NOT NULL,  -- passage window complete
    flags                TEXT    NOT NULL,  -- JSON list of the passage's flags
    assessed             INTEGER NOT NULL,  -- verdicts meaningful (complete and calibrated)
    calibration_state    TEXT    NOT NULL,  -- ok | missing | out_of_range
    gamma                REAL,              -- normalization (eq. 5.3), NULL when not calibrated
    band1_lo_hz REAL NOT NULL, band1_hi_hz REAL NOT NULL,
    band2_lo_hz REAL NOT NULL, band2_hi_hz REAL NOT NULL,
    dj                   REAL    NOT NULL,  -- wavelet scale step [octaves]
    type1_band1_threshold REAL NOT NULL, type1_band2_threshold REAL NOT NULL,
    type2_band2_threshold REAL NOT NULL,
    sawp_band1_at_impact REAL,              -- normalized SAWP (eq. 5.3) at the impact [-]
    sawp_band2_at_impact REAL,
    impact_distance_m    REAL,
    type1_detected       INTEGER,
    type1_severity       REAL,
    type2_detected       INTEGER,
    type2_severity       REAL,
    type2_distances_m    TEXT    NOT NULL,  -- JSON list, along-track from the nose tip [m]
    level                INTEGER NOT NULL,  -- diagnostic_msgs/DiagnosticStatus level
    message              TEXT    NOT NULL,
    software_version     TEXT    NOT NULL,
    {integrity}
    UNIQUE (run_id, crossing_id, channel_name, stamp_ns)
);
CREATE INDEX IF NOT EXISTS assessments_by_crossing ON assessments (crossing_id, stamp_ns);
CREATE INDEX IF NOT EXISTS assessments_by_run ON assessments (run_id);
""".replace('{integrity}', ''.join(f'{name} {kind},' for name, kind in INTEGRITY_COLUMNS))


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
    position_sigma_m: float | None = None
    impact_where_expected: bool | None = None


_COLUMNS = [f.name for f in fields(HealthRecord) if f.name not in ('band1_hz', 'band2_hz')] + [
    'band1_lo_hz', 'band1_hi_hz', 'band2_lo_hz', 'band2_hi_hz']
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


def _from_row(row: sqlite3.Row) -> HealthRecord:
    d = {k: row[k] for k in row.keys() if k != 'id'}
    d['band1_hz'] = (d.pop('band1_lo_hz'), d.pop('band1_hi_hz'))
    d['band2_hz'] = (d.pop('band2_lo_hz'), d.pop('band2_hi_hz'))
    d['flags'] = json.loads(d['flags'])
    d['type2_distances_m'] = json.loads(d['type2_distances_m'])
    for name in _BOOLS:
        if d[name] is not None:
            d[name] = bool(d[name])
    return HealthRecord(**d)


class HealthDB:
    """The health history file. Use as a context manager or call `close()`."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path).expanduser()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._conn = sqlite3.connect(str(self.path), timeout=10.0)
        self._conn.row_factory = sqlite3.Row
        self._conn.execute('PRAGMA journal_mode=WAL')
        self._conn.execute('PRAGMA synchronous=FULL')
        with self._conn:
            self._conn.executescript(_SCHEMA)
            have = {r[1] for r in self._conn.execute('PRAGMA table_info(assessments)')}
            for name, kind in INTEGRITY_COLUMNS:
                if name not in have:
                    self._conn.execute(f'ALTER TABLE assessments ADD COLUMN {name} {kind}')
            self._conn.execute('INSERT OR IGNORE INTO meta (key, value) VALUES (?, ?)',
                               ('schema_version', str(SCHEMA_VERSION)))
        version = int(self._conn.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()[0])
        if version != SCHEMA_VERSION:
            self._conn.close()
            raise ValueError(f'{self.path}: health database schema {version}, this software reads {SCHEMA_VERSION}')

    def __enter__(self) -> HealthDB:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self._conn.close()

    def append(self, record: HealthRecord) -> None:
        """Store one assessment in its own transaction (a re-assessed passage replaces its row)."""
        row = _to_row(record)
        cols = ', '.join(_COLUMNS)
        marks = ', '.join(f':{c}' for c in _COLUMNS)
        update = ', '.join(f'{c} = excluded.{c}' for c in _COLUMNS)
        with self._conn:
            self._conn.execute(
                f'INSERT INTO assessments ({cols}) VALUES ({marks}) '
                f'ON CONFLICT (run_id, crossing_id, channel_name, stamp_ns) DO UPDATE SET {update}', row)

    def history(self, crossing_id: str, since_ns: int | None = None, until_ns: int | None = None
                ) -> list[HealthRecord]:
        """Every assessment of one crossing, oldest first, optionally within [since_ns, until_ns]."""
        rows = self._conn.execute(
            'SELECT * FROM assessments WHERE crossing_id = ? AND stamp_ns >= ? AND stamp_ns <= ? '
            'ORDER BY stamp_ns, id', (crossing_id, -2**63 if since_ns is None else int(since_ns),
                                      2**63 - 1 if until_ns is None else int(until_ns)))
        return [_from_row(r) for r in rows]

    def crossing_ids(self) -> list[str]:
        return [r[0] for r in self._conn.execute(
            'SELECT DISTINCT crossing_id FROM assessments ORDER BY crossing_id')]

    def run_ids(self) -> list[str]:
        """Runs in the order of their first passage."""
        return [r[0] for r in self._conn.execute(
            'SELECT run_id FROM assessments GROUP BY run_id ORDER BY MIN(stamp_ns)')]

    def count(self) -> int:
        return int(self._conn.execute('SELECT COUNT(*) FROM assessments').fetchone()[0])


def health_record(passage: 'Passage', evaluation: 'Evaluation', config: 'DetectorConfig',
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
