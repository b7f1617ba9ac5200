"""Self-contained HTML health report of the crossings in a health database (no rclpy).

What an asset engineer reads at the office:
  * a table of every crossing with the verdict of its latest run (worst wheel), the change since
    the run before, and links to the details;
  * per crossing, the picture of thesis Figure 5.10 for its latest window: (a) the ABA window,
    (b) the wavelet power spectrum in 150-1500 Hz (thesis 5.3.2: below 150 Hz is substructure,
    above 1500 Hz is too weak to see) with the two bands marked, (c) SAWP[band1] and SAWP[band2]
    (eq. 5.3) with the thresholds of thesis 5.3.3 drawn, the impact (arrow A) and the type 2
    locations (arrow B) marked, and the SAWP curves of earlier runs overlaid (Figure 5.12(b));
  * per crossing, its history over runs (thesis 5.4.2: nominal, degraded, repaired states): SAWP
    at the impact per run against the thresholds, and a table with the change from run to run
    (degraded, repaired, improved, worse...) and the relative change of both SAWP values.

Verdicts come from the database (what the detector said at the time). The curves are recomputed
from the passage windows found in the bags (`crossings/passage`) with the core of the detector and
the gamma and bands stored with the record, so they are the curves the verdict was made on.
Figures are matplotlib (Agg) PNGs embedded as base64: the file opens anywhere, offline.

Modules: `report_history` (verdicts and changes over runs), `report_figures` (the pictures), this
one (the HTML page and `build_report`).
"""
from __future__ import annotations

import html
from collections import defaultdict
from dataclasses import dataclass, field
from datetime import datetime, UTC
from typing import Sequence

from . import __version__
from .evaluation import LEVEL_NAMES
from .health_db import HealthDB, HealthRecord
from .passage import Passage
from .report_figures import (LEVEL_COLOURS, PLOT_COLUMNS, WPS_BAND_HZ, ZOOM_AFTER_M, ZOOM_BEFORE_M,
                             history_figure, png_base64, record_config, window_figure)
from .report_history import (SIGNIFICANT_CHANGE, CrossingSummary, HistoryRow, Key, change, detected_types,
                             history_rows, passage_key, record_key, relative_change, severity_rank, summarize,
                             utc_text, worst_severity)

__all__ = ['LEVEL_COLOURS', 'MAX_OVERLAY_RUNS', 'PLOT_COLUMNS', 'SIGNIFICANT_CHANGE', 'WPS_BAND_HZ', 'ZOOM_AFTER_M',
           'ZOOM_BEFORE_M', 'CrossingSummary', 'HistoryRow', 'Key', 'ReportStats', 'build_report', 'change',
           'detected_types', 'history_figure', 'history_rows', 'load_windows', 'passage_key', 'png_base64',
           'record_config', 'record_key', 'relative_change', 'summarize', 'window_figure', 'worst_severity']

MAX_OVERLAY_RUNS = 4                     # SAWP curves of this many latest runs in one plot

# ------------------------------------------------------------------------------ HTML

CSS = """
body { font-family: -apple-system, 'Segoe UI', Helvetica, Arial, sans-serif; margin: 24px; color: #222; }
h1 { margin-bottom: 4px; } .meta { color: #555; margin-bottom: 16px; }
table { border-collapse: collapse; margin: 8px 0 18px; font-size: 13px; }
th, td { border: 1px solid #ccc; padding: 4px 8px; text-align: left; vertical-align: top; }
th { background: #eceff1; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
.lvl { color: #fff; font-weight: bold; border-radius: 3px; padding: 1px 6px; }
.crossing { border-top: 2px solid #90a4ae; margin-top: 28px; padding-top: 8px; }
img { max-width: 100%; border: 1px solid #ddd; } .note { color: #666; font-style: italic; }
"""


def _e(v: object) -> str:
    return html.escape(str(v))


def _level(level: int) -> str:
    return f'<span class="lvl" style="background:{LEVEL_COLOURS[level]}">{LEVEL_NAMES[level]}</span>'


def _num(v: float | None, fmt: str = '.2f') -> str:
    return '–' if v is None else format(v, fmt)


def _pct(v: float | None) -> str:
    return '' if v is None else f' ({v:+.0%})'


def _verdict(r: HealthRecord) -> tuple[str, str]:
    if not r.assessed:
        return '–', '–'
    t1 = f'yes ({r.type1_severity:.2f})' if r.type1_detected else 'no'
    t2 = (f'yes ({r.type2_severity:.2f}) at ' + ', '.join(f'{d:.2f} m' for d in r.type2_distances_m)
          if r.type2_detected else 'no')
    return t1, t2


def _summary_table(crossings: Sequence[CrossingSummary]) -> str:
    head = ('<tr><th>crossing</th><th>type</th><th>level</th><th>run / time (UTC)</th><th>speed m/s</th>'
            '<th>direction, wheel</th><th>SAWP b1 / b2 at impact</th><th>type 1 (severity)</th>'
            '<th>type 2 (severity) location</th><th>calibration</th><th>change since previous run</th>'
            '<th>message</th></tr>')
    rows = []
    for c in crossings:
        r = c.worst.record
        t1, t2 = _verdict(r)
        rows.append(
            f'<tr><td><a href="#c-{_e(c.crossing_id)}">{_e(c.crossing_id)}</a></td><td>{_e(c.crossing_type)}</td>'
            f'<td>{_level(r.level)}</td><td>{_e(r.run_id)}<br>{utc_text(r.stamp_ns)}</td>'
            f'<td class="num">{r.speed_mps:.1f}</td><td>{_e(r.direction)}, {_e(r.wheel)}</td>'
            f'<td class="num">{_num(r.sawp_band1_at_impact)} / {_num(r.sawp_band2_at_impact)}</td>'
            f'<td>{t1}</td><td>{_e(t2)}</td><td>{_e(r.calibration_state)}</td><td>{_e(c.worst.change)}</td>'
            f'<td>{_e(r.message)}</td></tr>')
    return f'<table>{head}{"".join(rows)}</table>'


def _integrity(r: HealthRecord) -> str:
    """Localization integrity of a passage: its position sigma and whether the impact was where the
    position put it ('-' for rows stored before it was recorded)."""
    if r.impact_where_expected is None:
        return '-'
    where = 'yes' if r.impact_where_expected else '<b>no</b>'
    return f'{_num(r.position_sigma_m)}, {where}'


def _history_table(rows: Sequence[HistoryRow]) -> str:
    head = ('<tr><th>run</th><th>time (UTC)</th><th>direction, wheel, channel</th><th>speed m/s</th>'
            '<th>level</th><th>SAWP b1 at impact</th><th>SAWP b2 at impact</th><th>type 1</th><th>type 2</th>'
            '<th>change</th><th>position sigma m, impact where expected</th><th>software</th></tr>')
    body = []
    for h in rows:
        r = h.record
        t1, t2 = _verdict(r)
        body.append(
            f'<tr><td>{_e(r.run_id)}</td><td>{utc_text(r.stamp_ns)}</td>'
            f'<td>{_e(r.direction)}, {_e(r.wheel)}, {_e(r.channel_name)}</td><td class="num">{r.speed_mps:.1f}</td>'
            f'<td>{_level(r.level)}</td><td class="num">{_num(r.sawp_band1_at_impact)}{_pct(h.d_band1)}</td>'
            f'<td class="num">{_num(r.sawp_band2_at_impact)}{_pct(h.d_band2)}</td><td>{t1}</td><td>{_e(t2)}</td>'
            f'<td>{_e(h.change)}</td><td>{_integrity(r)}</td><td>{_e(r.software_version)}</td></tr>')
    return f'<table>{head}{"".join(body)}</table>'


@dataclass
class ReportStats:
    crossings: int = 0
    windows: int = 0                      # crossings with a window figure
    missing_windows: list[str] = field(default_factory=list)
    levels: dict[str, int] = field(default_factory=dict)


def load_windows(bags: Sequence[str], wanted: set[Key]) -> dict[Key, Passage]:
    """The passages of `wanted` found in the bags (others are not kept: memory stays small)."""
    from .recorded_passages import read_passages
    found: dict[Key, Passage] = {}
    for p in read_passages(list(bags)):
        k = passage_key(p)
        if k in wanted:
            found[k] = p
    return found


def _state_rows(db_path: str) -> dict[str, list[dict]]:
    from .crossing_db import CrossingStore
    with CrossingStore(db_path, read_only=True) as store:
        rows = store.verdicts()
    out: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        out[r['crossing_id']].append(r)
    return out


def _state_section(db_path: str, crossings: Sequence[CrossingSummary]) -> list[str]:
    """The report's lead (issue 15): crossings ranked by state over runs and confidence, route map;
    each crossing's state with the thresholds its assessments were made with."""
    from .crossing_db import STATE_COLOURS, crossing_states, crossing_states_ranked, route_map_png
    by_id = _state_rows(db_path)
    states = [s for c in crossings if by_id.get(c.crossing_id)
              for s in crossing_states(by_id[c.crossing_id], record_config(c.worst.record))]
    if not states:
        return ['<p class="note">No crossing verdicts in this database (made before issue 15): per-wheel '
                'passages only.</p>']
    states = crossing_states_ranked(states)
    head = ('<tr><th>rank</th><th>crossing</th><th>state</th><th>confidence</th><th>runs (in state)</th>'
            '<th>state since (UTC)</th><th>change</th><th>trend band 1</th><th>latest run</th></tr>')
    body = []
    for i, s in enumerate(states, 1):
        badge = f'<span class="lvl" style="background:{STATE_COLOURS[s.verdict]}">{_e(s.verdict)}</span>'
        trend = '–' if s.trend_pct_per_30d is None else f'{s.trend_pct_per_30d:+.1f} % / 30 d'
        body.append(f'<tr><td class="num">{i}</td><td><a href="#c-{_e(s.crossing_id)}">{_e(s.crossing_id)}</a></td>'
                    f'<td>{badge}</td><td class="num">{s.confidence:.3f}</td>'
                    f'<td class="num">{s.runs} ({s.runs_in_state})</td>'
                    f'<td>{utc_text(s.since_ns) if s.since_ns is not None else "–"}</td>'
                    f'<td>{_e(s.change) or "–"}{"<br>" + utc_text(s.change_ns) if s.change_ns is not None else ""}</td>'
                    f'<td class="num">{trend}</td><td>{_e(s.latest_run)}</td></tr>')
    return ['<h2>Crossings by state and confidence</h2>',
            '<p>One verdict per crossing and run from every wheel that passed it, accumulated over runs '
            'until a change (degradation, repair) is detected; confidence = probability that the state '
            'is right, from the calibration\'s measured scatter and the agreement of the wheels and runs.</p>',
            f'<table>{head}{"".join(body)}</table>',
            f'<img alt="route map of the crossings by state" src="data:image/png;base64,{route_map_png(states)}">']


def build_report(db_path: str, bags: Sequence[str], title: str = 'Crossing health report',
                 crossing_ids: Sequence[str] | None = None) -> tuple[str, ReportStats]:
    """(HTML text, stats) for the crossings of the database (all, or `crossing_ids`)."""
    with HealthDB(db_path, read_only=True) as db:
        crossings = summarize(db, crossing_ids)
        runs = db.run_ids()
    crossings.sort(key=lambda c: (-severity_rank(c.level), c.crossing_id))
    overlay_rows = {}
    wanted: set[Key] = set()
    for c in crossings:
        r = c.worst.record
        same = [h.record for h in c.history if (h.record.direction, h.record.wheel, h.record.channel_name) ==
                (r.direction, r.wheel, r.channel_name) and h.record.run_id != r.run_id
                and h.record.assessed == r.assessed]
        overlay_rows[c.crossing_id] = same[-(MAX_OVERLAY_RUNS - 1):]
        wanted |= {record_key(x) for x in [r, *overlay_rows[c.crossing_id]]}
    windows = load_windows(bags, wanted) if bags else {}
    stats = ReportStats(crossings=len(crossings))
    for c in crossings:
        name = LEVEL_NAMES[c.level]
        stats.levels[name] = stats.levels.get(name, 0) + 1
    parts = [f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>{_e(title)}</title>'
             f'<style>{CSS}</style></head><body><h1>{_e(title)}</h1>',
             f'<div class="meta">database {_e(db_path)} · {len(runs)} run(s): {_e(", ".join(runs))} · '
             f'{len(crossings)} crossing(s): ' +
             ', '.join(f'{n} {k}' for k, n in sorted(stats.levels.items())) +
             f' · generated {datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")} by crossing_detector '
             f'{_e(__version__)}</div>',
             '<p>Verdicts after thesis 5.3.3: type 1 (uneven deformation between wing rail and nose) when '
             'SAWP[band 1] and SAWP[band 2] at the impact reach their thresholds; type 2 (local irregularity '
             'of the nose) when more than one position reaches the band-2 threshold. SAWP is normalized by '
             'the nominal value γ of the crossing type, direction, wheel and speed. STALE = not calibrated; '
             'incomplete windows are never reported as healthy.</p>',
             *_state_section(db_path, crossings),
             '<h2>Per-wheel passages (latest run, worst wheel)</h2>',
             _summary_table(crossings)]
    state_rows = _state_rows(db_path)
    for c in crossings:
        r = c.worst.record
        parts.append(f'<div class="crossing" id="c-{_e(c.crossing_id)}"><h2>{_e(c.crossing_id)} '
                     f'({_e(c.crossing_type)}) {_level(c.level)}</h2><p>{_e(r.message)}</p>')
        p = windows.get(record_key(r))
        if p is None:
            stats.missing_windows.append(c.crossing_id)
            why = 'no bag given' if not bags else 'this passage is not in the given bags'
            parts.append(f'<p class="note">No window figure: {why} (run {_e(r.run_id)}, channel '
                         f'{_e(r.channel_name)}, {utc_text(r.stamp_ns)}).</p>')
        elif not r.complete:
            parts.append(f'<p class="note">Window incomplete ({_e(", ".join(r.flags))}): not analysed.</p>')
        else:
            overlays = [(o, windows[record_key(o)]) for o in overlay_rows[c.crossing_id]
                        if record_key(o) in windows and o.complete]
            parts.append(f'<img alt="ABA, WPS and SAWP of {_e(c.crossing_id)}" '
                         f'src="data:image/png;base64,{window_figure(p, r, overlays)}">')
            stats.windows += 1
        crossing_rows = state_rows.get(c.crossing_id, [])
        if crossing_rows:
            from .crossing_db import crossing_state, trend_png
            st = crossing_state(crossing_rows, record_config(r))
            parts.append(f'<h3>Crossing state: {_e(st.verdict)} (confidence {st.confidence:.3f}, '
                         f'{st.runs_in_state} run(s) in this state)</h3>'
                         f'<img alt="trend of {_e(c.crossing_id)}" src="data:image/png;base64,'
                         f'{trend_png(crossing_rows, st)}">')
        parts.append('<h3>History over runs</h3>')
        if any(h.record.assessed for h in c.history):
            parts.append(f'<img alt="history of {_e(c.crossing_id)}" '
                         f'src="data:image/png;base64,{history_figure(c.history)}">')
        parts.append(_history_table(c.history) + '</div>')
    parts.append('</body></html>')
    return '\n'.join(parts), stats
