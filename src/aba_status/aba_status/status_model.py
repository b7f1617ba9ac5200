"""What the operator's page shows (ROS-free core of `aba-status`): the latest coach rollup from
`/diagnostics_agg`, the GPS fix and the assessments as they arrive, turned into the JSON of
`/api/status`. The ROS executor writes, the web server's thread reads: every access holds one lock.

JSON keys: `run_id`, `coach_level`, `coach_message`, `gps`, `sensors`, `recording`,
`disk_free_gb`, `last_assessments` (wheel passages, newest first), `last_crossings` (crossing
verdicts of crossings/health, newest first), `updated_utc`. Whatever has not been heard
from lately is reported STALE, never OK.
"""
from __future__ import annotations

import collections
import math
import shutil
import threading
from datetime import datetime, UTC
from pathlib import Path
from typing import Any, Mapping, Sequence

from .rollup import COACH_NAME, LEVEL_NAMES, TOPICS_PREFIX

#: sensor_msgs/NavSatStatus.status
FIX_NAMES = {-1: 'no fix', 0: 'fix', 1: 'SBAS fix', 2: 'GBAS fix'}
RECORDING_TASK = 'recording'      # the recorder's diagnostic task ("aba_record: recording")


def utc_text(stamp_ns: int | None) -> str | None:
    if stamp_ns is None:
        return None
    return datetime.fromtimestamp(stamp_ns / 1e9, UTC).isoformat(timespec='milliseconds')


def horizontal_sigma_m(covariance: Sequence[float], covariance_type: int) -> float | None:
    """1-sigma of the worse horizontal axis from a NavSatFix ENU covariance [m]; None if unknown."""
    if covariance_type == 0 or len(covariance) < 5:   # COVARIANCE_TYPE_UNKNOWN
        return None
    worst = max(float(covariance[0]), float(covariance[4]))
    return math.sqrt(worst) if math.isfinite(worst) and worst >= 0 else None


def _number(text: str | None) -> float | None:
    try:
        value = float(text)   # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


class StatusModel:
    def __init__(self, run_id: str = '', max_assessments: int = 50, disk_path: str = '',
                 agg_timeout_s: float = 5.0, gps_timeout_s: float = 3.0) -> None:
        self.run_id = run_id
        self.disk_path = disk_path
        self.agg_timeout_s = agg_timeout_s
        self.gps_timeout_s = gps_timeout_s
        self._lock = threading.Lock()
        self._agg: dict[str, dict[str, Any]] = {}
        self._agg_s: float | None = None
        self._fix: dict[str, Any] | None = None
        self._fix_s: float | None = None
        self._assessments: collections.deque = collections.deque(maxlen=max_assessments)
        self._crossings: collections.deque = collections.deque(maxlen=max_assessments)
        self._assessment_count = 0

    # -- writers (the ROS side)
    def set_rollup(self, statuses: Sequence[Mapping[str, Any]], now_s: float) -> None:
        """One /diagnostics_agg array: dicts with name, level, message, values."""
        with self._lock:
            self._agg = {s['name']: dict(s) for s in statuses}
            self._agg_s = now_s

    def set_fix(self, status: int, latitude_deg: float, longitude_deg: float, altitude_m: float,
                sigma_m: float | None, stamp_ns: int, now_s: float) -> None:
        with self._lock:
            fixed = status >= 0 and math.isfinite(latitude_deg) and math.isfinite(longitude_deg)
            self._fix = {'status': FIX_NAMES.get(status, f'status {status}'), 'fixed': fixed,
                         'latitude_deg': latitude_deg if fixed else None,
                         'longitude_deg': longitude_deg if fixed else None,
                         'altitude_m': altitude_m if fixed and math.isfinite(altitude_m) else None,
                         'horizontal_sigma_m': sigma_m if fixed else None, 'stamp_utc': utc_text(stamp_ns)}
            self._fix_s = now_s

    def add_assessment(self, assessment: Mapping[str, Any]) -> None:
        """One crossings/assessment as a dict (`assessment_dict`)."""
        with self._lock:
            self._assessments.appendleft(dict(assessment))
            self._assessment_count += 1
            if not self.run_id and assessment.get('run_id'):
                self.run_id = str(assessment['run_id'])

    def add_crossing(self, verdict: Mapping[str, Any]) -> None:
        """One crossings/health verdict (every wheel of a pass combined) as a dict (`crossing_dict`)."""
        with self._lock:
            self._crossings.appendleft(dict(verdict))

    # -- reader (the web side)
    def snapshot(self, now_s: float) -> dict[str, Any]:
        with self._lock:
            agg = dict(self._agg)
            agg_age = None if self._agg_s is None else now_s - self._agg_s
            fix = dict(self._fix) if self._fix else None
            fix_age = None if self._fix_s is None else now_s - self._fix_s
            assessments = list(self._assessments)
            crossings = list(self._crossings)
            count = self._assessment_count
            run_id = self.run_id
        fresh = agg_age is not None and agg_age <= self.agg_timeout_s
        coach = agg.get(COACH_NAME)
        if coach is None or not fresh:
            coach_level, coach_message = 'STALE', ('no coach status on /diagnostics_agg yet' if agg_age is None else
                                                   f'no coach status for {agg_age:.1f} s (is aba-aggregator running?)')
        else:
            coach_level, coach_message = LEVEL_NAMES.get(coach['level'], 'STALE'), coach['message']
        sensors = []
        for name, s in sorted(agg.items()):
            if name.startswith(TOPICS_PREFIX):
                kind, short = 'topic', name[len(TOPICS_PREFIX) - 1:]
            elif name.count('/') == 2:
                kind, short = 'node', name[len(COACH_NAME) + 1:]
            else:
                continue
            sensors.append({'name': short, 'kind': kind, 'level': LEVEL_NAMES.get(s['level'], 'STALE') if fresh
                            else 'STALE', 'message': s['message'], 'age_s': _number(s['values'].get('age_s'))})
        recording = self._recording(agg, fresh)
        if fix is None:
            gps = {'status': 'no message', 'fixed': False, 'level': 'STALE', 'age_s': None}
        else:
            assert fix_age is not None   # the fix and its time are stored together
            stale = fix_age > self.gps_timeout_s
            gps = {**fix, 'age_s': round(fix_age, 2),
                   'level': 'STALE' if stale else ('OK' if fix['fixed'] else 'WARN')}
        if not run_id and recording:
            run_id = recording.get('run_id') or ''
        return {'run_id': run_id, 'coach_level': coach_level, 'coach_message': coach_message, 'gps': gps,
                'sensors': sensors, 'recording': recording, 'disk_free_gb': self._disk_free_gb(recording),
                'last_assessments': assessments, 'assessments_total': count, 'last_crossings': crossings,
                'updated_utc': datetime.now(UTC).isoformat(timespec='seconds')}

    @staticmethod
    def _recording(agg: Mapping[str, Mapping[str, Any]], fresh: bool) -> dict[str, Any] | None:
        for name, s in sorted(agg.items()):
            if (not name.startswith(TOPICS_PREFIX) and name.count('/') == 3
                    and name.rsplit('/', 1)[1] == RECORDING_TASK and 'file_mb' in s['values']):
                v = s['values']
                return {'node': name.split('/')[2], 'path': v.get('path'), 'run_id': v.get('run_id'),
                        'file_mb': _number(v.get('file_mb')), 'written': _number(v.get('written')),
                        'dropped': _number(v.get('dropped')), 'state': v.get('state'),
                        'level': LEVEL_NAMES.get(s['level'], 'STALE') if fresh else 'STALE', 'message': s['message']}
        return None

    def _disk_free_gb(self, recording: Mapping[str, Any] | None) -> float | None:
        """Free space where the bag is written (`disk_path`, else the recorder's path, else here)."""
        path = Path(self.disk_path or (recording or {}).get('path') or '.').expanduser().resolve()
        while not path.exists() and path != path.parent:
            path = path.parent
        try:
            return round(shutil.disk_usage(path).free / 1e9, 2)
        except OSError:
            return None


def assessment_dict(run_id: str, crossing_id: str, stamp_ns: int, direction: str, wheel: str, channel_name: str,
                    speed_mps: float, assessed: bool, level: int, message: str) -> dict[str, Any]:
    return {'run_id': run_id, 'crossing_id': crossing_id, 'time_utc': utc_text(stamp_ns), 'direction': direction,
            'wheel': wheel, 'channel_name': channel_name,
            'speed_kmh': round(speed_mps * 3.6, 1) if math.isfinite(speed_mps) else None, 'assessed': assessed,
            'level': LEVEL_NAMES.get(level, 'STALE'), 'message': message}



def crossing_dict(run_id: str, crossing_id: str, stamp_ns: int, direction: str, verdict: str, confidence: float,
                  passages: int, wheels: int, level: int, message: str) -> dict[str, Any]:
    return {'run_id': run_id, 'crossing_id': crossing_id, 'time_utc': utc_text(stamp_ns), 'direction': direction,
            'verdict': verdict, 'confidence': round(confidence, 3) if math.isfinite(confidence) else None,
            'passages': passages, 'wheels': wheels, 'level': LEVEL_NAMES.get(level, 'STALE'), 'message': message}
