"""`aba_msgs/CrossingAssessment` and the per-crossing `/diagnostics` key-values from an evaluated
passage (no rclpy needed). When the passage was not assessed (incomplete, not calibrated) the
verdicts are false, the normalized SAWP values NaN and the curves empty: nothing meaningless is
passed on as if it were a measurement."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

from aba_msgs.msg import CrossingAssessment

from aba_acquisition.msg_conv import float32_field, ns_to_stamp

from .assess import Assessment, DetectorConfig
from .evaluation import CALIBRATION_STATES, LEVEL_NAMES
from .passage import DIRECTIONS, WHEELS, Passage

if TYPE_CHECKING:
    from .crossing_verdict import CrossingVerdict

NAN = float('nan')


def assessment_to_msg(passage: Passage, assessment: Assessment | None, lookup_state: str, level: int,
                      message: str, config: DetectorConfig, software_version: str) -> CrossingAssessment:
    msg = CrossingAssessment()
    msg.header.stamp = ns_to_stamp(passage.stamp_ns)
    msg.header.frame_id = 'track'
    for name in ('run_id', 'crossing_id', 'crossing_type', 'channel_name'):
        setattr(msg, name, getattr(passage, name))
    msg.direction = DIRECTIONS.index(passage.direction)
    msg.wheel = WHEELS.index(passage.wheel)
    msg.speed_mps = float(passage.speed_mps)
    msg.position_sigma_m = float(passage.position_sigma_m)
    msg.impact_where_expected = bool(passage.impact_where_expected)
    msg.calibration_state = CALIBRATION_STATES.index(lookup_state)
    msg.band1_hz = [float(v) for v in config.band1_hz]
    msg.band2_hz = [float(v) for v in config.band2_hz]
    a = assessment if assessment is not None and assessment.calibrated else None
    msg.assessed = a is not None
    msg.impact_index = int(passage.impact_index if assessment is None else assessment.impact_index)
    msg.gamma = NAN if a is None else float(a.gamma)
    msg.sawp_band1_at_impact = NAN if a is None else float(a.sawp_band1_at_impact)
    msg.sawp_band2_at_impact = NAN if a is None else float(a.sawp_band2_at_impact)
    if a is not None:
        msg.sawp_band1 = float32_field(a.sawp_band1)
        msg.sawp_band2 = float32_field(a.sawp_band2)
        msg.distance_m = float32_field(passage.distance_m)
        msg.type1_detected = bool(a.type1_detected)
        msg.type1_severity = float(a.type1_severity)
        msg.type2_detected = bool(a.type2_detected)
        msg.type2_severity = float(a.type2_severity)
        msg.type2_indices = [int(i) for i in a.type2_indices]
        msg.type2_distances_m = float32_field(passage.distance_m[a.type2_indices])
    msg.level = int(level)
    msg.message = message
    msg.software_version = software_version
    return msg


def diagnostic_values(msg: CrossingAssessment, flags: list[str]) -> dict[str, object]:
    """Key-values of the crossing's DiagnosticStatus (values as the message carries them)."""
    def num(v: float) -> object:
        return 'nan' if math.isnan(v) else float(v)
    return {
        'run_id': msg.run_id, 'crossing_type': msg.crossing_type,
        'direction': DIRECTIONS[msg.direction], 'wheel': WHEELS[msg.wheel], 'channel': msg.channel_name,
        'speed_mps': float(msg.speed_mps), 'assessed': msg.assessed,
        'position_sigma_m': num(msg.position_sigma_m), 'impact_where_expected': msg.impact_where_expected,
        'calibration_state': CALIBRATION_STATES[msg.calibration_state], 'gamma': num(msg.gamma),
        'sawp_band1_at_impact': num(msg.sawp_band1_at_impact),
        'sawp_band2_at_impact': num(msg.sawp_band2_at_impact),
        'band1_hz': f'{msg.band1_hz[0]:g}-{msg.band1_hz[1]:g}', 'band2_hz': f'{msg.band2_hz[0]:g}-{msg.band2_hz[1]:g}',
        'type1_detected': msg.type1_detected, 'type1_severity': float(msg.type1_severity),
        'type2_detected': msg.type2_detected, 'type2_severity': float(msg.type2_severity),
        'type2_locations_m': ' '.join(f'{d:.3f}' for d in msg.type2_distances_m),
        'flags': ' '.join(flags), 'level': LEVEL_NAMES[msg.level], 'software_version': msg.software_version,
    }


def health_to_msg(v: CrossingVerdict):
    """`aba_msgs/CrossingHealth` of one crossing verdict (topic crossings/health)."""
    from aba_msgs.msg import CrossingHealth
    msg = CrossingHealth()
    msg.header.stamp = ns_to_stamp(v.stamp_ns)
    msg.header.frame_id = 'track'
    for name in ('run_id', 'crossing_id', 'crossing_type', 'verdict', 'message'):
        setattr(msg, name, getattr(v, name))
    msg.direction = DIRECTIONS.index(v.direction)
    msg.confidence, msg.p_type1, msg.p_type2 = float(v.confidence), float(v.p_type1), float(v.p_type2)
    msg.passages, msg.wheels = int(v.passages), int(v.wheels)
    msg.sawp_band1_at_impact = NAN if v.sawp_band1 is None else float(v.sawp_band1)
    msg.sawp_band2_at_impact = NAN if v.sawp_band2 is None else float(v.sawp_band2)
    msg.type2_candidate = NAN if v.type2_candidate is None else float(v.type2_candidate)
    msg.speed_mps, msg.latitude_deg, msg.longitude_deg = (float(v.speed_mps), float(v.latitude_deg),
                                                          float(v.longitude_deg))
    msg.level = int(v.level)
    msg.wheel_messages = list(v.wheel_messages)
    return msg


def health_values(v: CrossingVerdict) -> dict[str, object]:
    """Key-values of the crossing's DiagnosticStatus, driven by its crossing verdict."""
    def num(x) -> object:
        return 'nan' if x is None or math.isnan(x) else float(x)
    return {'run_id': v.run_id, 'crossing_type': v.crossing_type, 'direction': v.direction, 'verdict': v.verdict,
            'confidence': float(v.confidence), 'p_type1': num(v.p_type1), 'p_type2': num(v.p_type2),
            'passages': v.passages, 'wheels': v.wheels, 'sawp_band1_at_impact': num(v.sawp_band1),
            'sawp_band2_at_impact': num(v.sawp_band2), 'type2_candidate': num(v.type2_candidate),
            'speed_mps': float(v.speed_mps), 'level': LEVEL_NAMES[v.level],
            'wheel_messages': ' | '.join(v.wheel_messages)}
