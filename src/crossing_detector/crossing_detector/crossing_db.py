"""Crossing verdicts in the health database, and the crossing health state over runs (issue 15).

Self-contained on purpose: `CROSSING_SCHEMA` is the one place defining the new table, so it can
become a schema migration of `health_db` (the per-wheel `assessments` table stays as it is). The
table lives in the same SQLite file; this module opens its own connection (WAL allows both).

State over runs (`crossing_states`): the runs of a crossing, oldest first, are combined with the
same inverse-variance rule as the wheels of one run (`crossing_verdict.combine`), so evidence
accumulates over passes. A run whose log levels differ from the accumulated ones by more than
`CHANGE_SIGMAS` combined standard errors in any quantity (ln SAWP band 1, band 2 at the impact, the
type-2 candidate) is a change (degradation or repair, thesis 5.4): it is dated at that run and the
accumulation restarts from it. The trend is the least-squares slope of ln SAWP[band1] at the
impact against time over every assessed run, reported as % per 30 days.
"""
from __future__ import annotations

import math
import sqlite3
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Iterable

import numpy as np

from .assess import DetectorConfig
from .crossing_verdict import Combined, CrossingVerdict, combine, probabilities, verdict_of

CROSSING_SCHEMA = """
CREATE TABLE IF NOT EXISTS crossing_verdicts (
    id            INTEGER PRIMARY KEY AUTOINCREMENT,
    run_id        TEXT    NOT NULL,
    crossing_id   TEXT    NOT NULL,
    crossing_type TEXT    NOT NULL,
    direction     TEXT    NOT NULL,
    stamp_ns      INTEGER NOT NULL,   -- impact time of the first wheel [ns since epoch]
    speed_mps     REAL    NOT NULL,
    latitude_deg  REAL, longitude_deg REAL,
    verdict       TEXT    NOT NULL,   -- nominal | type1 | type2 | type1+type2 | not_assessed
    confidence    REAL    NOT NULL,   -- probability that the verdict is right (0 not assessed)
    p_type1 REAL, p_type2 REAL,
    passages      INTEGER NOT NULL,   -- wheel passages used
    wheels        INTEGER NOT NULL,   -- wheel passages seen
    sawp_band1 REAL, sawp_band2 REAL, type2_candidate REAL,
    log_mean_1 REAL, log_mean_2 REAL, log_mean_3 REAL,
    log_stderr_1 REAL, log_stderr_2 REAL, log_stderr_3 REAL,
    level         INTEGER NOT NULL,
    message       TEXT    NOT NULL,
    UNIQUE (run_id, crossing_id, stamp_ns)
);
CREATE INDEX IF NOT EXISTS crossing_verdicts_by_crossing ON crossing_verdicts (crossing_id, stamp_ns);
CREATE TABLE IF NOT EXISTS crossing_states (   -- crossing_state() of every crossing, kept up to date
    crossing_id       TEXT PRIMARY KEY,
    verdict           TEXT    NOT NULL,   -- state since the last change
    confidence        REAL    NOT NULL,
    runs              INTEGER NOT NULL,
    runs_in_state     INTEGER NOT NULL,
    since_ns          INTEGER,            -- first run of the current state
    change_ns         INTEGER,            -- date of the last detected change
    change            TEXT    NOT NULL,   -- '' or 'previous -> current'
    trend_pct_per_30d REAL,               -- SAWP[band1] at the impact
    latitude_deg REAL, longitude_deg REAL,
    latest_run        TEXT    NOT NULL
);
"""
#: a run this many combined standard errors away from the accumulated state is a change
CHANGE_SIGMAS = 3.0
_FIELDS = ('run_id', 'crossing_id', 'crossing_type', 'direction', 'stamp_ns', 'speed_mps', 'latitude_deg',
           'longitude_deg', 'verdict', 'confidence', 'p_type1', 'p_type2', 'passages', 'wheels', 'sawp_band1',
           'sawp_band2', 'type2_candidate', 'level', 'message')


def _nan_none(v):
    return None if isinstance(v, float) and math.isnan(v) else v


def sqlite_path(url: str | Path) -> str | None:
    """The SQLite file of a health store address (`health_db.parse_db_url`), None for PostgreSQL:
    the crossing tables are SQLite-only until they become a migration of the health store."""
    from .health_db import parse_db_url
    kind, target = parse_db_url(url)
    return target if kind == 'sqlite' else None


NOT_ON_POSTGRES = 'crossing verdicts are kept in SQLite health stores only (PostgreSQL: not stored)'


class CrossingStore:
    """The `crossing_verdicts` and `crossing_states` tables of a health database file. With a
    detector configuration (its thresholds), every append also brings the crossing's state up to date."""

    def __init__(self, path: str | Path, config: DetectorConfig | None = None, read_only: bool = False) -> None:
        self.config = config
        file = sqlite_path(path)
        if file is None:
            raise ValueError(f'{NOT_ON_POSTGRES}: {path}')
        self.read_only = read_only
        if read_only:       # a report: nothing written, also on read-only media (health_db.connect_sqlite)
            from .health_db import connect_sqlite
            self._conn = connect_sqlite(Path(file), read_only=True)
            self._conn.row_factory = sqlite3.Row
            return
        self._conn = sqlite3.connect(file, timeout=10.0)
        self._conn.row_factory = sqlite3.Row
        self._conn.execute('PRAGMA journal_mode=WAL')
        self._conn.execute('PRAGMA synchronous=FULL')
        with self._conn:
            self._conn.executescript(CROSSING_SCHEMA)

    def close(self) -> None:
        self._conn.close()

    def __enter__(self) -> CrossingStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def append(self, v: CrossingVerdict) -> None:
        """One verdict in its own transaction (a re-assessed pass replaces its row)."""
        row = {f: _nan_none(getattr(v, f)) for f in _FIELDS}
        for k in range(3):
            row[f'log_mean_{k + 1}'] = None if v.log_mean is None else v.log_mean[k]
            row[f'log_stderr_{k + 1}'] = None if v.log_stderr is None else v.log_stderr[k]
        with self._conn:
            self._upsert('crossing_verdicts', row, 'run_id, crossing_id, stamp_ns')
            if self.config is not None:
                state = crossing_state(self.verdicts(v.crossing_id), self.config)
                self._upsert('crossing_states', {k: _nan_none(x) for k, x in asdict(state).items()}, 'crossing_id')

    def _upsert(self, table: str, row: dict, key: str) -> None:
        cols = list(row)
        self._conn.execute(
            f'INSERT INTO {table} ({", ".join(cols)}) VALUES ({", ".join(":" + c for c in cols)}) '
            f'ON CONFLICT ({key}) DO UPDATE SET ' + ', '.join(f'{c} = excluded.{c}' for c in cols), row)

    def states(self) -> list[dict]:
        """The stored states, by crossing id."""
        return [dict(r) for r in self._conn.execute('SELECT * FROM crossing_states ORDER BY crossing_id')]

    def append_verdicts(self, verdicts: Iterable[CrossingVerdict]) -> None:
        for v in verdicts:
            self.append(v)

    def verdicts(self, crossing_id: str | None = None) -> list[dict]:
        """Rows as dicts, by crossing and time."""
        q = 'SELECT * FROM crossing_verdicts'
        args: tuple = ()
        if crossing_id is not None:
            q, args = q + ' WHERE crossing_id = ?', (crossing_id,)
        if self.read_only and not self._conn.execute(
                "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'crossing_verdicts'").fetchone():
            return []       # a store written before crossing verdicts existed
        return [dict(r) for r in self._conn.execute(q + ' ORDER BY crossing_id, stamp_ns, id', args)]


@dataclass
class CrossingState:
    """The health state of one crossing over its runs."""
    crossing_id: str
    verdict: str                      # state since the last change (VERDICTS)
    confidence: float
    runs: int                         # runs seen
    runs_in_state: int                # assessed runs accumulated since the last change
    since_ns: int | None              # first run of the current state
    change_ns: int | None             # date of the last detected change (None: none)
    change: str                       # '' or 'previous -> current verdict'
    trend_pct_per_30d: float | None   # slope of SAWP[band1] at the impact
    latitude_deg: float | None
    longitude_deg: float | None
    latest_run: str


def _combined(rows: list[dict]) -> Combined:
    return combine([[r[f'log_mean_{k}'] for k in (1, 2, 3)] for r in rows],
                   [[r[f'log_stderr_{k}'] for k in (1, 2, 3)] for r in rows])


def crossing_state(rows: list[dict], config: DetectorConfig) -> CrossingState:
    """State of one crossing from its verdict rows, oldest first (module doc)."""
    rows = sorted(rows, key=lambda r: r['stamp_ns'])
    assessed = [r for r in rows if r['verdict'] != 'not_assessed' and r['log_mean_1'] is not None]
    last = rows[-1]
    base = dict(crossing_id=last['crossing_id'], runs=len(rows), latitude_deg=last['latitude_deg'],
                longitude_deg=last['longitude_deg'], latest_run=last['run_id'])
    if not assessed:
        return CrossingState(**base, verdict='not_assessed', confidence=0.0, runs_in_state=0, since_ns=None,
                             change_ns=None, change='', trend_pct_per_30d=None)
    segment, change_ns, change = [assessed[0]], None, ''
    for r in assessed[1:]:
        acc = _combined(segment)
        z = [abs(r[f'log_mean_{k + 1}'] - acc.mean[k]) / math.hypot(r[f'log_stderr_{k + 1}'], acc.stderr[k])
             for k in range(3)]
        if max(z) > CHANGE_SIGMAS:
            before = verdict_of(*probabilities(acc, config))[0]
            now = verdict_of(*probabilities(_combined([r]), config))[0]
            change_ns, change, segment = r['stamp_ns'], f'{before} -> {now}', [r]
        else:
            segment.append(r)
    name, conf = verdict_of(*probabilities(_combined(segment), config))
    trend = None
    if len(assessed) >= 2:
        t_days = np.array([r['stamp_ns'] for r in assessed], dtype=float) / 86400e9
        if np.ptp(t_days) > 0:
            slope = np.polyfit(t_days - t_days[0], [r['log_mean_1'] for r in assessed], 1)[0]
            trend = float(math.expm1(slope * 30.0) * 100.0)
    return CrossingState(**base, verdict=name, confidence=conf, runs_in_state=len(segment),
                         since_ns=segment[0]['stamp_ns'], change_ns=change_ns, change=change,
                         trend_pct_per_30d=trend)


def crossing_states(rows: list[dict], config: DetectorConfig) -> list[CrossingState]:
    """Every crossing's state, ranked: degraded first, then by confidence (highest first)."""
    by_id: dict[str, list[dict]] = {}
    for r in rows:
        by_id.setdefault(r['crossing_id'], []).append(r)
    return crossing_states_ranked([crossing_state(v, config) for v in by_id.values()])


def crossing_states_ranked(states: list[CrossingState]) -> list[CrossingState]:
    """Degraded first (both types, type 1, type 2), then nominal, then not assessed; within a
    state the most confident first."""
    rank = {'type1+type2': 0, 'type1': 1, 'type2': 2, 'nominal': 3, 'not_assessed': 4}
    return sorted(states, key=lambda s: (rank[s.verdict], -s.confidence, s.crossing_id))


STATE_COLOURS = {'nominal': '#2e7d32', 'type1': '#ef6c00', 'type2': '#f9a825', 'type1+type2': '#c62828',
                 'not_assessed': '#757575'}


def route_map_png(states: list[CrossingState]) -> str:
    """Map of the crossings (register nose tips, local east/north in metres, no tiles) coloured by
    state; base64 PNG."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from .report_figures import png_base64
    pts = [s for s in states if s.latitude_deg is not None and s.longitude_deg is not None
           and math.isfinite(s.latitude_deg)]
    fig, ax = plt.subplots(figsize=(9, 6))
    if pts:
        lats = [float(s.latitude_deg) for s in pts if s.latitude_deg is not None]
        lons = [float(s.longitude_deg) for s in pts if s.longitude_deg is not None]
        lat0, lon0 = float(np.mean(lats)), float(np.mean(lons))
        k = math.cos(math.radians(lat0))
        for name, colour in STATE_COLOURS.items():
            sel = [s for s in pts if s.verdict == name]
            if sel:
                x = [(float(s.longitude_deg or 0.0) - lon0) * 111_320.0 * k for s in sel]   # None filtered above
                y = [(float(s.latitude_deg or 0.0) - lat0) * 110_574.0 for s in sel]
                ax.scatter(x, y, c=colour, s=[30 + 60 * s.confidence for s in sel], label=f'{name} ({len(sel)})',
                           edgecolors='k', linewidths=0.4, zorder=3)
                for s, xi, yi in zip(sel, x, y):
                    if name != 'nominal':
                        ax.annotate(s.crossing_id, (xi, yi), fontsize=7, xytext=(3, 3), textcoords='offset points')
        ax.set_aspect('equal', adjustable='datalim')
        ax.legend(fontsize=8, loc='best')
    ax.set_xlabel('east [m]')
    ax.set_ylabel('north [m]')
    ax.set_title('crossings by state (marker size = confidence), register coordinates')
    ax.grid(alpha=0.3)
    return png_base64(fig)


def trend_png(rows: list[dict], state: CrossingState) -> str:
    """Combined SAWP at the impact per run against time, with the fitted band-1 trend; base64 PNG."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from .report_figures import png_base64
    rows = [r for r in sorted(rows, key=lambda r: r['stamp_ns']) if r['sawp_band1'] is not None]
    fig, ax = plt.subplots(figsize=(10, 3.2))
    if rows:
        t0 = rows[0]['stamp_ns']
        days = np.array([(r['stamp_ns'] - t0) / 86400e9 for r in rows])
        for key, colour, label in (('sawp_band1', '#1565c0', 'band 1 at impact'),
                                   ('sawp_band2', '#c62828', 'band 2 at impact'),
                                   ('type2_candidate', '#6a1b9a', 'second band-2 position')):
            ax.plot(days, [r[key] for r in rows], '-o', color=colour, label=label, ms=5)
        if len(rows) >= 2 and np.ptp(days) > 0:
            c = np.polyfit(days, np.log([r['sawp_band1'] for r in rows]), 1)
            ax.plot(days, np.exp(np.polyval(c, days)), '--', color='#1565c0', lw=1,
                    label=f'trend {state.trend_pct_per_30d:+.1f} % / 30 days')
        if state.change_ns is not None:
            ax.axvline((state.change_ns - t0) / 86400e9, color='k', ls=':', label=f'change: {state.change}')
        ax.set_xlabel(f'days since {rows[0]["run_id"]}')
    ax.set_ylabel('combined normalized SAWP [-]')
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7, loc='upper left')
    return png_base64(fig)
