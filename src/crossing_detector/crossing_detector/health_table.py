"""The per-crossing health table an operator reads at the end of a run (one line per wheel
passage), from health-database records."""
from __future__ import annotations

from typing import TYPE_CHECKING, Iterable

from .evaluation import LEVEL_NAMES
from .health_db import HealthRecord

if TYPE_CHECKING:
    from .crossing_verdict import CrossingVerdict


def _num(v: float | None, fmt: str = '.2f') -> str:
    return '-' if v is None else format(v, fmt)


def _verdict(detected: bool | None, severity: float | None) -> str:
    if detected is None:
        return 'n/a'
    return f'YES {severity:.1f}' if detected else 'no'


def format_table(records: Iterable[HealthRecord]) -> str:
    """Fixed-width text table sorted by crossing, time and wheel."""
    head = ('crossing', 'type', 'dir', 'km/h', 'wheel', 'channel', 'SAWP1', 'SAWP2', 'type 1', 'type 2',
            'level', 'message')
    rows = [head]
    for r in sorted(records, key=lambda r: (r.crossing_id, r.stamp_ns, r.wheel)):
        rows.append((r.crossing_id, r.crossing_type, r.direction, f'{r.speed_mps * 3.6:.1f}', r.wheel,
                     r.channel_name, _num(r.sawp_band1_at_impact), _num(r.sawp_band2_at_impact),
                     _verdict(r.type1_detected, r.type1_severity), _verdict(r.type2_detected, r.type2_severity),
                     LEVEL_NAMES.get(r.level, str(r.level)), r.message))
    widths = [max(len(row[i]) for row in rows) for i in range(len(head) - 1)]
    lines = ['  '.join(cell.ljust(w) for cell, w in zip(row[:-1], widths)) + '  ' + row[-1] for row in rows]
    lines.insert(1, '-' * min(len(lines[0]) + 20, 160))
    return '\n'.join(lines)


def format_crossing_table(verdicts: Iterable[CrossingVerdict]) -> str:
    """One line per crossing pass (every wheel combined, issue 15), in route order."""
    head = ('crossing', 'dir', 'km/h', 'verdict', 'confidence', 'wheels', 'level', 'message')
    rows = [head]
    for v in sorted(verdicts, key=lambda v: v.stamp_ns):
        rows.append((v.crossing_id, v.direction, f'{v.speed_mps * 3.6:.1f}', v.verdict, f'{v.confidence:.3f}',
                     f'{v.passages}/{v.wheels}', LEVEL_NAMES.get(v.level, str(v.level)), v.message))
    widths = [max(len(row[i]) for row in rows) for i in range(len(head) - 1)]
    lines = ['  '.join(cell.ljust(w) for cell, w in zip(row[:-1], widths)) + '  ' + row[-1] for row in rows]
    lines.insert(1, '-' * min(len(lines[0]) + 20, 160))
    return '\n'.join(lines)
