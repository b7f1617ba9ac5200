"""One passage -> verdict, diagnostic level and message: the ROS-free core shared by the detector
node and the batch tools, so a bag replayed offline gives the same answer as the live run.

Levels (values of diagnostic_msgs/DiagnosticStatus and aba_msgs/CrossingAssessment):
  * incomplete passage (the localizer's flags: missing samples, clipping, ...): WARN,
    "incomplete: <flags>", not assessed. The crossing may be fine; the measurement is not.
  * no calibration for the crossing type / direction / wheel: STALE, "not calibrated", not
    assessed (docs/design.md: "not calibrated", never a guess). STALE, the diagnostic level for "no
    current information", because nothing can be said about the crossing's health. The raw
    (un-normalized) SAWP is still computed when the window is good, for the report's figures.
  * a window the detector rejects (too short, NaN): ERROR, "not assessed: <reason>".
  * assessed (thesis 5.3.3): nominal -> OK; type 1 or type 2 detected -> WARN, or ERROR when the
    larger severity reaches `error_severity` (severities of `rules`: 1 at the threshold; the
    degraded crossing of thesis 5.3.2 is about 3 for type 1 and 6 for type 2).
  * speed outside the calibrated speed range (CrossingAssessment.CALIBRATION_OUT_OF_RANGE:
    "assessed, flagged"): gamma from the key's speed model extrapolated to the passage speed
    (`Calibration.lookup` itself gives no gamma there), verdict kept, level at least WARN and the
    message says so.
Nothing that was not assessed is ever OK.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping, NamedTuple

from .assess import Assessment, DetectorConfig, assess_window
from .calibration import Calibration
from .passage import Passage

OK, WARN, ERROR, STALE = 0, 1, 2, 3
LEVEL_NAMES = {OK: 'OK', WARN: 'WARN', ERROR: 'ERROR', STALE: 'STALE'}

#: severity (`rules`: 1 at the detection threshold) from which a detection is an ERROR
DEFAULT_ERROR_SEVERITY = 2.0

CALIBRATION_STATES = ('ok', 'missing', 'out_of_range')   # index = CrossingAssessment.CALIBRATION_*


def detector_settings(params: Mapping[str, Any]) -> tuple[DetectorConfig, float]:
    """DetectorConfig and error severity from detector_node parameters (a flat mapping, e.g. from
    `aba_acquisition.params.load_node_params`); keys that are not detector settings are ignored."""
    names = {f.name for f in dataclasses.fields(DetectorConfig)}
    config = DetectorConfig.from_dict({k: [float(x) for x in v] if k.endswith('_hz') else v
                                       for k, v in params.items() if k in names})
    return config, float(params.get('error_severity', DEFAULT_ERROR_SEVERITY))


class Evaluation(NamedTuple):
    assessment: Assessment | None     # None when the window could not be analysed at all
    level: int
    message: str
    calibration_state: str            # 'ok' | 'missing' | 'out_of_range'

    @property
    def assessed(self) -> bool:
        """True when the verdicts mean something (complete window, calibrated)."""
        return self.assessment is not None and self.assessment.calibrated


def verdict(a: Assessment, passage: Passage, error_severity: float) -> tuple[int, str]:
    """Level and message from the rules of thesis 5.3.3 for a calibrated assessment."""
    parts = []
    if a.type1_detected:
        parts.append(f'type 1 (uneven wing rail/nose deformation) severity {a.type1_severity:.2f}')
    if a.type2_detected:
        where = ', '.join(f'{float(passage.distance_m[i]):.2f}' for i in a.type2_indices)
        parts.append(f'type 2 (nose irregularity) at {where} m severity {a.type2_severity:.2f}')
    if not parts:
        return OK, (f'nominal (SAWP {a.sawp_band1_at_impact:.2f} / {a.sawp_band2_at_impact:.2f} at impact)')
    worst = max(a.type1_severity if a.type1_detected else 0.0, a.type2_severity if a.type2_detected else 0.0)
    return (ERROR if worst >= error_severity else WARN), '; '.join(parts)


def _gamma(calibration: Calibration, passage: Passage) -> tuple[float | None, str]:
    found = calibration.lookup(passage.crossing_type, passage.direction, passage.wheel, passage.speed_mps)
    if found.state != 'out_of_range':
        return found.gamma, found.state
    model = calibration.models[(passage.crossing_type, passage.direction, passage.wheel)]
    speed_ok = math.isfinite(passage.speed_mps) and passage.speed_mps > 0
    return (model.gamma(passage.speed_mps) if speed_ok else None), found.state


def evaluate(passage: Passage, calibration: Calibration | None, config: DetectorConfig,
             error_severity: float = DEFAULT_ERROR_SEVERITY) -> Evaluation:
    """Assess one passage (thesis 5.2.1 eq. 5.1-5.3, 5.3.3) and grade it; see the module docstring.

    `calibration` None means no calibration file: every crossing is "not calibrated".
    """
    if calibration is None:
        gamma, state = None, 'missing'
    else:
        calibration.check_config(config)
        gamma, state = _gamma(calibration, passage)
    if not passage.complete or passage.aba.size == 0:
        reason = ', '.join(passage.flags) or ('empty window' if passage.aba.size == 0 else 'no reason given')
        return Evaluation(None, WARN, f'incomplete: {reason}', state)
    try:
        a = assess_window(passage.aba, passage.sample_rate_hz, gamma, config, impact_index=passage.impact_index)
    except ValueError as exc:
        return Evaluation(None, ERROR, f'not assessed: {exc}', state)
    if gamma is None:
        what = (f'not calibrated: no gamma for {passage.crossing_type} {passage.direction} {passage.wheel} wheel'
                if state == 'missing' else f'not assessed: no gamma at speed {passage.speed_mps!r} m/s')
        return Evaluation(a, STALE, what, state)
    level, message = verdict(a, passage, error_severity)
    if state == 'out_of_range':
        assert calibration is not None   # the state comes from _gamma(calibration, ...)
        model = calibration.models[(passage.crossing_type, passage.direction, passage.wheel)]
        level = max(level, WARN)
        message += (f'; speed {passage.speed_mps:.1f} m/s outside the calibrated '
                    f'{model.speed_min_mps:.1f}-{model.speed_max_mps:.1f} m/s: gamma extrapolated')
    return Evaluation(a, level, message, state)
