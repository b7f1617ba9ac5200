"""Crossing verdicts and the crossing health state over runs in the health store (issue 15), on
SQLite and PostgreSQL alike: the tables ``crossing_verdicts`` (the latest verdict of every crossing
pass), ``crossing_verdict_versions`` (the verdict of every software version, for
`diff_crossing_versions`) and ``crossing_states`` (one row per crossing) are migration 4 of
`health_schema`, written through the same `health_db.HealthDB` connection as the per-wheel rows.

State over runs (`crossing_states`): the runs of a crossing, oldest first, are combined with the
same inverse-variance rule as the wheels of one run (`crossing_verdict.combine`), so evidence
accumulates over passes. A run whose log levels differ from the accumulated ones by more than
`CHANGE_SIGMAS` combined standard errors in any quantity (ln SAWP band 1, band 2 at the impact, the
type-2 candidate) is a change (degradation or repair, thesis 5.4): it is dated at that run and the
accumulation restarts from it. The trend is the least-squares slope of ln SAWP[band1] at the
impact against time over every assessed run, reported as % per 30 days.

Concurrent writers (fleet workers): a crossing's state is recomputed from all its stored verdicts
inside the writing transaction, under the store-wide `STATE_LOCK` (SQLite: its single writer), so
whatever order the runs arrive in, the last commit leaves the state of every run.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from . import SOFTWARE_VERSION
from .assess import DetectorConfig
from .crossing_verdict import Combined, CrossingVerdict, RunningCombination, combine, probabilities, verdict_of
from .health_db import HealthDB, check_versions, pair_in_order
from .health_schema import CROSSING_VERDICT_COLUMNS
from .health_sql import upsert_sql

#: a run this many combined standard errors away from the accumulated state is a change
CHANGE_SIGMAS = 3.0
#: advisory lock key of a crossing-state update (PostgreSQL; SQLite has one writer at a time)
STATE_LOCK = 1920
_THRESHOLDS = ('type1_band1_threshold', 'type1_band2_threshold', 'type2_band2_threshold')
_VERDICT_KEY = ('run_id', 'crossing_id', 'stamp_ns')
_UPSERT_VERDICT = upsert_sql('crossing_verdicts', CROSSING_VERDICT_COLUMNS, _VERDICT_KEY)
_UPSERT_VERDICT_VERSION = upsert_sql('crossing_verdict_versions', CROSSING_VERDICT_COLUMNS,
                                     _VERDICT_KEY + ('software_version',))
#: what a diff compares of two crossing verdicts of the same pass
_CROSSING_VERDICT_FIELDS = ('verdict', 'level')


def _nan_none(v):
    return None if isinstance(v, float) and math.isnan(v) else v


def verdict_row(v: CrossingVerdict, software_version: str, config: DetectorConfig | None) -> dict:
    """The stored row of one crossing verdict (NaN as NULL; thresholds NULL without a config)."""
    row = {f: _nan_none(getattr(v, f)) for f in CROSSING_VERDICT_COLUMNS
           if f in CrossingVerdict.__dataclass_fields__}
    for k in range(3):
        row[f'log_mean_{k + 1}'] = None if v.log_mean is None else v.log_mean[k]
        row[f'log_stderr_{k + 1}'] = None if v.log_stderr is None else v.log_stderr[k]
    row['software_version'] = software_version
    for name in _THRESHOLDS:
        row[name] = None if config is None else float(getattr(config, name))
    return row


def verdict_config(rows: Sequence[dict], default: DetectorConfig | None = None) -> DetectorConfig:
    """The detector thresholds the latest of these verdict rows was made with (`default` where the
    rows do not say, e.g. verdicts stored before migration 4 without assessments of their pass)."""
    default = default or DetectorConfig()
    known = [r for r in rows if all(r.get(n) is not None for n in _THRESHOLDS)]
    if not known:
        return default
    last = max(known, key=lambda r: r['stamp_ns'])
    return dataclasses.replace(default, type1_band1_threshold=float(last['type1_band1_threshold']),
                               type1_band2_threshold=float(last['type1_band2_threshold']),
                               type2_band2_threshold=float(last['type2_band2_threshold']))


class CrossingStore:
    """The crossing tables of a health store (an address, or an open `HealthDB` to share its
    connection and transactions). With a detector configuration (its thresholds), every append
    also brings the states of the crossings it touches up to date."""

    def __init__(self, db: HealthDB | str | Path, config: DetectorConfig | None = None, read_only: bool = False,
                 software_version: str = SOFTWARE_VERSION) -> None:
        self.config, self.software_version = config, software_version
        self._own = not isinstance(db, HealthDB)
        self.db = HealthDB(db, read_only=read_only) if not isinstance(db, HealthDB) else db
        self.read_only = self.db.read_only
        self._tables = self.db.tables()

    def close(self) -> None:
        if self._own:
            self.db.close()

    def __enter__(self) -> CrossingStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def append(self, v: CrossingVerdict) -> None:
        """One verdict in its own transaction (a re-assessed pass replaces its row)."""
        self.append_verdicts([v])

    def append_verdicts(self, verdicts: Iterable[CrossingVerdict]) -> None:
        """The verdicts (of one run, typically) and the states of their crossings, in one
        transaction (or the caller's, e.g. with the run's assessments: `HealthDB.transaction`)."""
        rows = [verdict_row(v, self.software_version, self.config) for v in verdicts]
        if not rows:
            return
        with self.db.transaction():
            self.db.lock(STATE_LOCK)
            self.db.executemany(_UPSERT_VERDICT, rows)
            self.db.executemany(_UPSERT_VERDICT_VERSION, rows)
            if self.config is not None:
                for crossing_id in sorted({r['crossing_id'] for r in rows}):
                    self.update_state(crossing_id, self.config)

    def update_state(self, crossing_id: str, config: DetectorConfig) -> CrossingState:
        """Recompute and store one crossing's state from all its verdicts."""
        state = crossing_state(self.verdicts(crossing_id), config)
        row = {k: _nan_none(x) for k, x in asdict(state).items()}
        with self.db.transaction():
            self.db.execute(upsert_sql('crossing_states', list(row), ('crossing_id',)), row)
        return state

    def states(self) -> list[dict]:
        """The stored states, by crossing id."""
        if 'crossing_states' not in self._tables:
            return []
        return self.db.execute('SELECT * FROM crossing_states ORDER BY crossing_id')

    def verdicts(self, crossing_id: str | None = None) -> list[dict]:
        """The latest verdict rows as dicts (without their id), by crossing, time and run."""
        return self._select('crossing_verdicts', 'crossing_id', crossing_id)

    def version_verdicts(self, software_version: str) -> list[dict]:
        """Every verdict row one software version stored, by run, crossing and time."""
        return self._select('crossing_verdict_versions', 'software_version', software_version)

    def software_versions(self) -> list[str]:
        if 'crossing_verdict_versions' not in self._tables:
            return []
        return [r['software_version'] for r in self.db.execute(
            'SELECT DISTINCT software_version FROM crossing_verdict_versions ORDER BY software_version')]

    def _select(self, table: str, column: str, value: str | None) -> list[dict]:
        if table not in self._tables:
            return []       # a read-only store written before crossing verdicts were stored
        where = '' if value is None else f' WHERE {column} = :v'
        order = 'run_id, crossing_id, stamp_ns' if table.endswith('versions') else 'crossing_id, stamp_ns, run_id'
        rows = self.db.execute(f'SELECT * FROM {table}{where} ORDER BY {order}',
                               {'v': value} if value is not None else ())
        for r in rows:
            r.pop('id', None)
        return rows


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


def _logs(r: dict) -> tuple[list[float], list[float]]:
    """The combined log levels of a verdict row and their standard errors."""
    return [r[f'log_mean_{k}'] for k in (1, 2, 3)], [r[f'log_stderr_{k}'] for k in (1, 2, 3)]


def _combined(rows: list[dict]) -> Combined:
    return combine([_logs(r)[0] for r in rows], [_logs(r)[1] for r in rows])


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
    running = RunningCombination()
    running.add(*_logs(assessed[0]))
    for r in assessed[1:]:
        acc = running.combined()
        x, sigma = _logs(r)
        z = [abs(x[k] - acc.mean[k]) / math.hypot(sigma[k], acc.stderr[k]) for k in range(3)]
        if max(z) > CHANGE_SIGMAS:
            before = verdict_of(*probabilities(acc, config))[0]
            now = verdict_of(*probabilities(_combined([r]), config))[0]
            change_ns, change, segment = r['stamp_ns'], f'{before} -> {now}', [r]
            running = RunningCombination()
        else:
            segment.append(r)
        running.add(x, sigma)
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


#: a confidence that moved by more than this between two versions is a change (`diff_crossing_versions`)
CONFIDENCE_TOL = 0.01


@dataclass(frozen=True)
class CrossingChange:
    """A crossing pass (`run_id` set) or a crossing's state over runs (`run_id` '') whose verdict,
    level or confidence differs between two software versions; `before`/`after` is None when only
    one version has it (rows of `CrossingStore.version_verdicts`, or `CrossingState`s)."""
    run_id: str
    crossing_id: str
    before: dict | CrossingState | None
    after: dict | CrossingState | None


def _changed(a, b, fields: Sequence[str], confidence_tol: float) -> bool:
    if a is None or b is None:
        return True
    get = (lambda x, f: x[f]) if isinstance(a, dict) else getattr
    return (any(get(a, f) != get(b, f) for f in fields)
            or abs(float(get(a, 'confidence')) - float(get(b, 'confidence'))) > confidence_tol)


def diff_crossing_versions(store: CrossingStore, version_a: str, version_b: str,
                           confidence_tol: float = CONFIDENCE_TOL) -> tuple[list[CrossingChange], list[CrossingChange]]:
    """(passes, states): the crossing verdicts of the runs both versions processed whose verdict,
    level or confidence (by more than `confidence_tol`) differ, paired by run, crossing and order
    in the run (`health_db.pair_in_order`); and the crossings whose state over those runs differs,
    each version's state computed from its own verdicts and thresholds (`verdict_config`)."""
    check_versions(store.software_versions(), version_a, version_b, what='crossing verdicts')
    rows_a, rows_b = store.version_verdicts(version_a), store.version_verdicts(version_b)
    passes = [CrossingChange(k[0], k[1], a, b)
              for k, a, b in pair_in_order(rows_a, rows_b, lambda r: (r['run_id'], r['crossing_id']))
              if _changed(a, b, _CROSSING_VERDICT_FIELDS, confidence_tol)]
    both = {r['run_id'] for r in rows_a} & {r['run_id'] for r in rows_b}
    states: list[dict[str, CrossingState]] = []
    for rows in (rows_a, rows_b):
        by_id: dict[str, list[dict]] = {}
        for r in rows:
            if r['run_id'] in both:
                by_id.setdefault(r['crossing_id'], []).append(r)
        states.append({c: crossing_state(v, verdict_config(v)) for c, v in by_id.items()})
    changed = [CrossingChange('', c, states[0].get(c), states[1].get(c))
               for c in sorted(set(states[0]) | set(states[1]))
               if _changed(states[0].get(c), states[1].get(c), ('verdict', 'change'), confidence_tol)]
    return passes, changed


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
