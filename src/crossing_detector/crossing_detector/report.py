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
"""
from __future__ import annotations

import base64
import html
import io
import math
from collections import defaultdict
from dataclasses import dataclass, field
from datetime import datetime, UTC
from typing import Iterable, Sequence, cast

import numpy as np

from . import __version__
from . import cwt as _cwt
from .assess import Assessment, DetectorConfig, assess_window
from .evaluation import ERROR, LEVEL_NAMES, OK, STALE, WARN
from .health_db import HealthDB, HealthRecord
from .passage import Passage

WPS_BAND_HZ = (150.0, 1500.0)           # thesis 5.3.2, Figure 5.10(a)
MAX_OVERLAY_RUNS = 4                     # SAWP curves of this many latest runs in one plot
PLOT_COLUMNS = 1200                      # time columns of the WPS picture
ZOOM_BEFORE_M, ZOOM_AFTER_M = 1.0, 1.5    # shown around the impact and the type 2 locations
SIGNIFICANT_CHANGE = 0.10                # relative severity change that counts as worse / improved
LEVEL_COLOURS = {OK: '#2e7d32', WARN: '#ef6c00', ERROR: '#c62828', STALE: '#616161'}

# ------------------------------------------------------------------------------ history logic

Key = tuple[str, str, int]               # (crossing_id, channel_name, stamp_ns): one passage


def record_key(r: HealthRecord) -> Key:
    return (r.crossing_id, r.channel_name, int(r.stamp_ns))


def passage_key(p: Passage) -> Key:
    return (p.crossing_id, p.channel_name, int(p.stamp_ns))


def detected_types(r: HealthRecord) -> set[int]:
    return {t for t, d in ((1, r.type1_detected), (2, r.type2_detected)) if d}


def worst_severity(r: HealthRecord) -> float:
    s1 = r.type1_severity if r.type1_detected else 0.0
    s2 = r.type2_severity if r.type2_detected else 0.0
    assert s1 is not None and s2 is not None   # a detected type has its severity
    return max([s1, s2])


def change(prev: HealthRecord | None, cur: HealthRecord) -> str:
    """Health change between two assessments of the same crossing, direction and wheel
    (thesis 5.4.2: degraded -> repaired; a renewed crossing reads as restored to nominal)."""
    if not cur.assessed:
        return 'not assessed'
    if prev is None:
        return 'first assessment'
    before, now = detected_types(prev), detected_types(cur)
    new = sorted(now - before)
    if new:
        return 'degraded: ' + ', '.join(f'type {t}' for t in new) + ' appeared'
    if before and not now:
        return 'repaired / renewed: nominal again'
    if before - now:
        return 'partly repaired: ' + ', '.join(f'type {t}' for t in sorted(before - now)) + ' gone'
    if not now:
        return 'nominal'
    s0, s1 = worst_severity(prev), worst_severity(cur)
    rel = (s1 - s0) / s0 if s0 > 0 else 0.0
    if rel >= SIGNIFICANT_CHANGE:
        return f'worse (severity +{rel:.0%})'
    if rel <= -SIGNIFICANT_CHANGE:
        return f'improved (severity {rel:.0%})'
    return 'unchanged (still degraded)'


def relative_change(prev: float | None, cur: float | None) -> float | None:
    if prev is None or cur is None or prev == 0:
        return None
    return (cur - prev) / prev


@dataclass
class HistoryRow:
    record: HealthRecord
    change: str
    d_band1: float | None                # relative change of SAWP[band1] at the impact vs previous assessed
    d_band2: float | None


def history_rows(records: Sequence[HealthRecord]) -> list[HistoryRow]:
    """Rows oldest first; each compared with the previous ASSESSED record of the same direction
    and wheel (gamma, and so the SAWP scale, is per direction and wheel)."""
    last: dict[tuple[str, str], HealthRecord] = {}
    out = []
    for r in sorted(records, key=lambda r: (r.stamp_ns, r.channel_name)):
        series = (r.direction, r.wheel)
        prev = last.get(series)
        out.append(HistoryRow(r, change(prev, r),
                              relative_change(None if prev is None else prev.sawp_band1_at_impact,
                                              r.sawp_band1_at_impact),
                              relative_change(None if prev is None else prev.sawp_band2_at_impact,
                                              r.sawp_band2_at_impact)))
        if r.assessed:
            last[series] = r
    return out


@dataclass
class CrossingSummary:
    crossing_id: str
    crossing_type: str
    history: list[HistoryRow]
    latest: list[HistoryRow]             # rows of the latest run (one per wheel / channel)
    worst: HistoryRow                    # the latest row with the highest level

    @property
    def level(self) -> int:
        return self.worst.record.level


def _severity_rank(level: int) -> int:
    """OK < STALE (no information) < WARN < ERROR, for picking the row to show."""
    return {OK: 0, STALE: 1, WARN: 2, ERROR: 3}[level]


def summarize(db: HealthDB, crossing_ids: Iterable[str] | None = None) -> list[CrossingSummary]:
    out = []
    for cid in (crossing_ids or db.crossing_ids()):
        rows = history_rows(db.history(cid))
        if not rows:
            continue
        latest_run = rows[-1].record.run_id
        latest = [h for h in rows if h.record.run_id == latest_run]
        worst = max(latest, key=lambda h: (_severity_rank(h.record.level), h.record.wheel == 'leading'))
        out.append(CrossingSummary(cid, rows[-1].record.crossing_type, rows, latest, worst))
    return out


# ------------------------------------------------------------------------------ figures

def record_config(r: HealthRecord) -> DetectorConfig:
    """The detector configuration stored with a record (what its curves depend on)."""
    return DetectorConfig(band1_hz=cast(tuple[float, float], tuple(r.band1_hz)),   # stored as a (lo, hi) pair
                          band2_hz=cast(tuple[float, float], tuple(r.band2_hz)), dj=r.dj,
                          type1_band1_threshold=r.type1_band1_threshold,
                          type1_band2_threshold=r.type1_band2_threshold,
                          type2_band2_threshold=r.type2_band2_threshold)


def curves(p: Passage, r: HealthRecord) -> Assessment:
    """SAWP curves of the window, normalized with the record's gamma (raw when not calibrated)."""
    return assess_window(p.aba, p.sample_rate_hz, r.gamma if r.assessed else None, record_config(r),
                         impact_index=p.impact_index)


def wavelet_power_spectrum(p: Passage, dj: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(distance [m] per column, frequency [Hz] per row, power) on 150-1500 Hz, at most
    PLOT_COLUMNS columns (max over each group of samples, so short bursts stay visible)."""
    freqs = _cwt.band_frequencies_hz(*WPS_BAND_HZ, dj)
    power = _cwt.wavelet_power(_cwt.cwt(p.aba, p.sample_rate_hz, _cwt.frequency_to_scale_s(freqs)))
    step = max(1, int(math.ceil(p.aba.size / PLOT_COLUMNS)))
    n = (p.aba.size // step) * step
    power = power[:, :n].reshape(freqs.size, -1, step).max(axis=2)
    dist = p.distance_m[:n].reshape(-1, step).mean(axis=1)
    return dist, freqs, power


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format='png', dpi=90, bbox_inches='tight')
    import matplotlib.pyplot as plt
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode('ascii')


def window_figure(p: Passage, r: HealthRecord, overlays: Sequence[tuple[HealthRecord, Passage]]) -> str:
    """Thesis Figure 5.10 for one window (+ Figure 5.12(b) overlay of earlier runs); base64 PNG."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    a = curves(p, r)
    dist, freqs, power = wavelet_power_spectrum(p, r.dj)
    norm = r.gamma if r.assessed else 1.0
    fig, (ax_t, ax_w, ax_s) = plt.subplots(3, 1, figsize=(10, 9), sharex=True,
                                           gridspec_kw={'height_ratios': [1, 1.4, 1.2]})
    x_imp = float(p.distance_m[a.impact_index])
    ax_t.plot(p.distance_m, p.aba, lw=0.6, color='#1f3b73')
    ax_t.set_ylabel('ABA [m/s²]')
    ax_t.set_title(f'(a) ABA  {p.channel_name}, {p.wheel} wheel, {p.direction}, {p.speed_mps:.1f} m/s, '
                   f'{r.run_id}, {_time(r.stamp_ns)} UTC')
    mesh = ax_w.pcolormesh(dist, freqs, power / norm, shading='nearest', cmap='jet')
    ax_w.set_yscale('log')
    ax_w.set_ylim(*WPS_BAND_HZ)
    ax_w.set_yticks([150, 230, 350, 460, 650, 1000, 1500])
    ax_w.get_yaxis().set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax_w.minorticks_off()
    for lo, hi in (r.band1_hz, r.band2_hz):
        for f in (lo, hi):
            ax_w.axhline(f, color='white', lw=0.8, ls='--')
    ax_w.set_ylabel('frequency [Hz]')
    ax_w.set_title('(b) wavelet power spectrum ' + ('|W|²/γ' if r.assessed else '|W|² [(m/s²)²], not calibrated'))
    fig.colorbar(mesh, cax=ax_w.inset_axes([1.01, 0.0, 0.015, 1.0]))   # keeps the panels aligned
    b1 = f'{r.band1_hz[0]:g}-{r.band1_hz[1]:g} Hz'
    b2 = f'{r.band2_hz[0]:g}-{r.band2_hz[1]:g} Hz'
    for (old_r, old_p), ls in zip(overlays, (':', '-.', (0, (5, 2, 1, 2)))):
        old = curves(old_p, old_r)
        ax_s.plot(old_p.distance_m, old.sawp_band1, lw=1.0, ls=ls, color='#90a4ae')
        ax_s.plot(old_p.distance_m, old.sawp_band2, lw=1.0, ls=ls, color='#e57373',
                  label=f'{old_r.run_id} (earlier run, both bands)')
    ax_s.plot(p.distance_m, a.sawp_band1, lw=1.4, color='#1565c0', label=f'SAWP[{b1}]')
    ax_s.plot(p.distance_m, a.sawp_band2, lw=1.4, color='#c62828', label=f'SAWP[{b2}]')
    if r.assessed:
        ax_s.axhline(r.type1_band1_threshold, color='#1565c0', ls='--', lw=1,
                     label=f'type 1: band 1 ≥ {r.type1_band1_threshold:g}')
        ax_s.axhline(r.type1_band2_threshold, color='#c62828', ls='--', lw=1,
                     label=f'type 1: band 2 ≥ {r.type1_band2_threshold:g}')
        ax_s.axhline(r.type2_band2_threshold, color='#c62828', ls=':', lw=1.2,
                     label=f'type 2: band 2 ≥ {r.type2_band2_threshold:g}')
        ax_s.set_ylabel('normalized SAWP [-]')
    else:
        ax_s.set_ylabel('raw SAWP [(m/s²)²]')
    top = float(max(a.sawp_band1.max(), a.sawp_band2.max()))
    ax_s.annotate('A', (x_imp, top), xytext=(x_imp, top * 1.12), ha='center', fontweight='bold',
                  arrowprops=dict(arrowstyle='->'))
    for i in a.type2_indices:
        xb = float(p.distance_m[i])
        ax_s.annotate('B', (xb, float(a.sawp_band2[i])), xytext=(xb, top * 1.12), ha='center',
                      fontweight='bold', color='#c62828', arrowprops=dict(arrowstyle='->', color='#c62828'))
    ax_s.set_ylim(0, top * 1.3 if top > 0 else 1)
    marks = [x_imp] + [float(p.distance_m[i]) for i in a.type2_indices]
    lo, hi = float(p.distance_m.min()), float(p.distance_m.max())
    ax_s.set_xlim(max(lo, min(marks) - ZOOM_BEFORE_M), min(hi, max(marks) + ZOOM_AFTER_M))
    ax_s.set_xlabel('distance from the nose tip [m]')
    ax_s.set_title('(c) scale-averaged wavelet power' + ('' if r.assessed else ' (not calibrated: no thresholds)'))
    ax_s.legend(fontsize=7, loc='upper right', ncol=2)
    for ax in (ax_t, ax_w, ax_s):
        ax.axvline(x_imp, color='k', lw=0.6, alpha=0.5)
    return _png(fig)


def _or_nan(value: float | None) -> float:
    """A value to plot: a missing one is a gap in the line."""
    return math.nan if value is None else value


def history_figure(rows: Sequence[HistoryRow]) -> str:
    """SAWP at the impact per run, one line per direction / wheel, thresholds drawn; base64 PNG."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    runs = list(dict.fromkeys(h.record.run_id for h in rows))
    fig, ax = plt.subplots(figsize=(10, 3.6))
    series: dict[tuple[str, str], list[HistoryRow]] = defaultdict(list)
    for h in rows:
        if h.record.assessed:
            series[(h.record.direction, h.record.wheel)].append(h)
    for (direction, wheel), hs in sorted(series.items()):
        x = [runs.index(h.record.run_id) for h in hs]
        ax.plot(x, [_or_nan(h.record.sawp_band1_at_impact) for h in hs], '-o', color='#1565c0',
                label=f'band 1, {direction} {wheel}')
        ax.plot(x, [_or_nan(h.record.sawp_band2_at_impact) for h in hs], '-s', color='#c62828',
                label=f'band 2, {direction} {wheel}')
        b = [(xi, h.record.type2_severity * h.record.type2_band2_threshold)
             for h, xi in zip(hs, x) if h.record.type2_detected and h.record.type2_severity is not None]
        if b:
            ax.plot(*zip(*b), 'v', color='#6a1b9a', ms=8, label=f'band 2 at B (type 2), {direction} {wheel}')
        for h, xi in zip(hs, x):
            ax.plot(xi, _or_nan(h.record.sawp_band1_at_impact), 'o', ms=11, mfc='none',
                    mec=LEVEL_COLOURS[h.record.level], mew=2)
    r0 = rows[-1].record
    ax.axhline(r0.type1_band1_threshold, color='#1565c0', ls='--', lw=1)
    ax.axhline(r0.type1_band2_threshold, color='#c62828', ls='--', lw=1)
    ax.axhline(r0.type2_band2_threshold, color='#c62828', ls=':', lw=1)
    ax.set_ylim(bottom=0)
    ax.set_xticks(range(len(runs)))
    ax.set_xticklabels(runs, rotation=20, fontsize=8)
    ax.set_ylabel('normalized SAWP at impact [-]')
    ax.set_title('history over runs (ring colour = level; dashed: type 1 thresholds, dotted: type 2)')
    if series:
        ax.legend(fontsize=7, loc='upper left')
    return _png(fig)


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


def _time(stamp_ns: int) -> str:
    return datetime.fromtimestamp(stamp_ns / 1e9, UTC).strftime('%Y-%m-%d %H:%M:%S')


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
            f'<td>{_level(r.level)}</td><td>{_e(r.run_id)}<br>{_time(r.stamp_ns)}</td>'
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
            f'<tr><td>{_e(r.run_id)}</td><td>{_time(r.stamp_ns)}</td>'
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
                    f'<td>{_time(s.since_ns) if s.since_ns is not None else "–"}</td>'
                    f'<td>{_e(s.change) or "–"}{"<br>" + _time(s.change_ns) if s.change_ns is not None else ""}</td>'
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
    crossings.sort(key=lambda c: (-_severity_rank(c.level), c.crossing_id))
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
                         f'{_e(r.channel_name)}, {_time(r.stamp_ns)}).</p>')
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
