"""ROS-free form of one crossing passage (mirrors `aba_msgs/CrossingPassage`, thesis 5.2.1):
one instrumented wheel over one crossing, the ABA window's origin at the wheel-crossing impact."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

DIRECTIONS = ('facing', 'trailing')   # facing: closure rail -> nose (thesis 4.3.2)
WHEELS = ('leading', 'rear')          # position in the bogie in the running direction (thesis 4.3.3)


@dataclass
class Passage:
    crossing_id: str
    crossing_type: str
    direction: str                    # 'facing' | 'trailing'
    wheel: str                        # 'leading' | 'rear'
    channel_name: str
    speed_mps: float
    sample_rate_hz: float
    aba: np.ndarray                   # vertical ABA window, float32 [m/s^2]
    distance_m: np.ndarray            # along-track distance of each sample from the nose tip [m]
    impact_index: int                 # index of the wheel-crossing impact in `aba`
    stamp_ns: int = 0                 # time the wheel passes the impact [ns since epoch]
    first_sample_index: int = 0       # index of aba[0] in the source stream
    run_id: str = ''
    track: str = ''
    axle: int = 1
    side: str = 'left'
    latitude_deg: float = float('nan')
    longitude_deg: float = float('nan')
    impact_distance_m: float = float('nan')
    position_sigma_m: float = float('nan')   # 1-sigma along-track position at the impact [m]
    alignment_shift_m: float = 0.0
    impact_where_expected: bool = False      # impact found clearly within 3 sigma of the fused position
    complete: bool = True
    flags: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.direction not in DIRECTIONS:
            raise ValueError(f'direction must be one of {DIRECTIONS}, got {self.direction!r}')
        if self.wheel not in WHEELS:
            raise ValueError(f'wheel must be one of {WHEELS}, got {self.wheel!r}')
        self.aba = np.asarray(self.aba, dtype=np.float32)
        self.distance_m = np.asarray(self.distance_m, dtype=np.float32)
        if self.aba.ndim != 1 or self.distance_m.shape != self.aba.shape:
            raise ValueError(f'aba and distance_m must be 1-D of equal length, got {self.aba.shape} '
                             f'and {self.distance_m.shape}')
        if self.aba.size and not 0 <= self.impact_index < self.aba.size:
            raise ValueError(f'impact_index {self.impact_index} outside the window of {self.aba.size} samples')
