"""The history logic of the crossing health report: the verdict of each run of a crossing, the
change from run to run (thesis 5.4.2: nominal, degraded, repaired) and one summary per crossing."""
from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime, UTC
from typing import Iterable, Sequence

from .evaluation import ERROR, OK, STALE, WARN
from .health_db import HealthDB, HealthRecord
from .passage import Passage

SIGNIFICANT_CHANGE = 0.10                # relative severity change that counts as worse / improved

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


def severity_rank(level: int) -> int:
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
        worst = max(latest, key=lambda h: (severity_rank(h.record.level), h.record.wheel == 'leading'))
        out.append(CrossingSummary(cid, rows[-1].record.crossing_type, rows, latest, worst))
    return out


def utc_text(stamp_ns: int) -> str:
    return datetime.fromtimestamp(stamp_ns / 1e9, UTC).strftime('%Y-%m-%d %H:%M:%S')
