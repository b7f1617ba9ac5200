"""The rows of the health store's per-wheel tables: `HealthRecord` (one assessment of one wheel
passage, as stored in ``assessments`` and ``assessment_versions``), its conversion to and from a
row, `RunKey` (what makes two processings of a run the same) and `health_record` (the record of
an evaluated passage).

Only the scalars of an assessment are kept (the windows stay in the bags), so the store grows by
about 0.5 kB per passage and software version. The rows are what an asset engineer compares over
months (thesis 5.4.2: nominal, degraded, repaired states of one crossing).
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .assess import DetectorConfig
    from .evaluation import Evaluation
    from .passage import Passage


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
    position_sigma_m: float | None = None       # health_schema.INTEGRITY_COLUMNS (None: stored before migration 3)
    impact_where_expected: bool | None = None


#: the stored columns of a record (its bands as lo/hi pairs)
COLUMNS = [f.name for f in fields(HealthRecord) if f.name not in ('band1_hz', 'band2_hz')] + [
    'band1_lo_hz', 'band1_hi_hz', 'band2_lo_hz', 'band2_hi_hz']
_BOOLS = ('complete', 'assessed', 'type1_detected', 'type2_detected', 'impact_where_expected')
#: what identifies one wheel passage of a run
PASSAGE_KEY = ('run_id', 'crossing_id', 'channel_name', 'stamp_ns')


def to_row(r: HealthRecord) -> dict:
    row = asdict(r)
    row['band1_lo_hz'], row['band1_hi_hz'] = (float(v) for v in row.pop('band1_hz'))
    row['band2_lo_hz'], row['band2_hi_hz'] = (float(v) for v in row.pop('band2_hz'))
    row['flags'] = json.dumps(list(r.flags))
    row['type2_distances_m'] = json.dumps([round(float(d), 4) for d in r.type2_distances_m])
    for name in _BOOLS:
        if row[name] is not None:
            row[name] = int(bool(row[name]))
    return row


def from_row(row: dict) -> HealthRecord:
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
