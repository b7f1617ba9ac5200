"""PC clock against GPS time (ROS-free): every header stamp, bag and assessment of a run is PC
time, so the offset to the receiver's UTC is watched for the whole run (issue 17).

Input: pairs (PC receive time, GPS time) as `gps/time_reference` carries them
(sensor_msgs/TimeReference: ``header.stamp`` = PC time at reception, ``time_ref`` = the NMEA
UTC). ``pc - gps`` is the clock offset plus the delay from the receiver's epoch to the reception
(serial transmission, the receiver's own latency: >= 0, up to a few hundred ms at 4800 Bd). The
offset is therefore estimated as the smallest ``pc - gps`` of the last `window` samples (the
sample least delayed, as NTP's clock filter does). Levels: OK, WARN above `warn_s` (50 ms),
ERROR above `error_s` (1 s), STALE without a sample for `stale_s`.
"""
from __future__ import annotations

import time
from collections import deque
from typing import Callable

OK, WARN, ERROR, STALE = 0, 1, 2, 3          # diagnostic_msgs/DiagnosticStatus levels
LEVEL_NAMES = ('OK', 'WARN', 'ERROR', 'STALE')
WARN_S = 0.05
ERROR_S = 1.0
WINDOW = 16
STALE_S = 10.0


class ClockCheck:
    """Offset of the PC clock from GPS time, its level, and a summary for the run's metadata."""

    def __init__(self, warn_s: float = WARN_S, error_s: float = ERROR_S, window: int = WINDOW,
                 stale_s: float = STALE_S, clock: Callable[[], float] = time.monotonic) -> None:
        if not 0 < warn_s < error_s:
            raise ValueError(f'need 0 < warn_s < error_s, got {warn_s}, {error_s}')
        self.warn_s, self.error_s, self.stale_s = warn_s, error_s, stale_s
        self._recent: deque[float] = deque(maxlen=window)
        self._clock = clock
        self._last_s: float | None = None
        self.samples = 0
        self.max_abs_offset_s = 0.0
        self.worst_level = STALE

    def add(self, pc_ns: int, gps_ns: int) -> None:
        """One (PC receive time, GPS time) pair [ns since the epoch]."""
        self._recent.append((pc_ns - gps_ns) * 1e-9)
        self._last_s = self._clock()
        self.samples += 1
        offset = self.offset_s
        self.max_abs_offset_s = max(self.max_abs_offset_s, abs(offset))
        level = self._level(offset)
        self.worst_level = level if self.worst_level == STALE else max(self.worst_level, level)

    @property
    def offset_s(self) -> float:
        """PC minus GPS time [s], positive when the PC clock is ahead (NaN before the first sample)."""
        return min(self._recent) if self._recent else float('nan')

    def _level(self, offset_s: float) -> int:
        return ERROR if abs(offset_s) > self.error_s else WARN if abs(offset_s) > self.warn_s else OK

    def status(self) -> tuple[int, str, dict]:
        """(level, message, values) for /diagnostics."""
        values = {'offset_s': self.offset_s, 'max_abs_offset_s': self.max_abs_offset_s, 'samples': self.samples,
                  'warn_s': self.warn_s, 'error_s': self.error_s}
        if self._last_s is None:
            return STALE, 'no GPS time received yet', values
        age_s = self._clock() - self._last_s
        if age_s > self.stale_s:
            return STALE, f'no GPS time for {age_s:.0f} s', values
        offset = self.offset_s
        level = self._level(offset)
        ahead = 'ahead of' if offset >= 0 else 'behind'
        text = f'PC clock {abs(offset) * 1e3:.0f} ms {ahead} GPS time'
        if level == ERROR:
            text += f' (> {self.error_s:g} s: stamps of this run are wrong; sync the PC clock)'
        elif level == WARN:
            text += f' (> {self.warn_s * 1e3:g} ms)'
        return level, text, values

    def summary(self) -> dict:
        """For the run's metadata: the worst level seen, the last and largest offsets."""
        return {'level': LEVEL_NAMES[self.worst_level], 'offset_s': round(self.offset_s, 6) if self.samples else None,
                'max_abs_offset_s': round(self.max_abs_offset_s, 6), 'samples': self.samples,
                'warn_s': self.warn_s, 'error_s': self.error_s}
