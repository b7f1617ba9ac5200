"""Settings of the localizer core (`localizer.Localizer`): the window, the impact search, the
passage trigger, the input queue and the fusion filter (`FusionConfig`), each with the thesis
section it comes from; `from_mapping` reads the flat keys of ROS parameters or YAML."""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from .fusion_config import FusionConfig


@dataclass(frozen=True)
class LocalizerConfig:
    window_before_m: float = 1.0          # window start before the nose tip (thesis 5.3: ~1 m)
    window_after_m: float = 2.0           # window end after the nose tip
    impact_offset_facing_m: float = 0.25  # expected impact past the nose tip, facing (2.4.2, 3.3.2)
    impact_offset_trailing_m: float = -0.25  # trailing: onto the wing rail, before the tip
    search_sigmas: float = 4.0            # impact search half-width in position sigmas
    min_search_m: float = 0.3             # ... but at least this (impact position varies 0.23-0.35 m)
    max_search_m: float = 6.0             # ... and at most this
    position_sigma_limit_m: float = 2.0   # above: flag position_uncertain
    lateral_tolerance_m: float = 5.0      # antenna abeam of the nose tip within this (or 3 sigma)
    max_heading_error_deg: float = 30.0   # running direction vs through route
    rearm_m: float = 30.0                 # a crossing fires again only after the antenna left it
    buffer_s: float = 10.0                # ABA ring buffer length
    standstill_keep_s: float = 0.5        # at a stand-still the ring keeps this much at each end
    wait_for_aba_s: float = 2.0           # how long a passage waits for late ABA blocks
    tacho_timeout_s: float = 1.0          # no tachometer for this long: GPS speed drives the odometer
    stream_silence_s: float = 10.0        # a stream this far behind the others is not waited for
    min_impact_contrast: float = 25.0     # SAWP[band1] peak / its median over the window (noise: < 11)
    impact_feedback: bool = True          # a found impact corrects the fused position (landmark)
    impact_feedback_sigma_m: float = 0.1  # its 1-sigma (impact position spread, thesis 3.3.2)
    feedback_agreement_m: float = 0.3     # the wheels' shifts must agree this well
    run_id: str = ''                      # copied into every passage
    fusion: FusionConfig = field(default_factory=FusionConfig)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name in ('run_id', 'fusion', 'impact_offset_facing_m', 'impact_offset_trailing_m',
                          'impact_feedback'):
                continue
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f'LocalizerConfig.{f.name} must be a positive number, got {v!r}')
        for name in ('impact_offset_facing_m', 'impact_offset_trailing_m'):
            v = getattr(self, name)
            if not -self.window_before_m < v < self.window_after_m:
                raise ValueError(f'LocalizerConfig.{name} = {v} must lie inside the window '
                                 f'(-{self.window_before_m}, {self.window_after_m})')
        if self.min_search_m > self.max_search_m:
            raise ValueError('LocalizerConfig.min_search_m must be <= max_search_m')

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> LocalizerConfig:
        """From flat keys (``fusion.<name>`` for the filter), as ROS parameters or YAML give them."""
        own = {f.name for f in dataclasses.fields(cls)} - {'fusion'}
        fusion_names = {f.name for f in dataclasses.fields(FusionConfig)}
        top, fus = {}, {}
        for key, value in values.items():
            if key.startswith('fusion.') and key[7:] in fusion_names:
                fus[key[7:]] = value
            elif key in own:
                top[key] = value
            else:
                raise ValueError(f'unknown localizer setting {key!r}')
        return cls(**top, fusion=FusionConfig(**fus))

    def as_mapping(self) -> dict[str, Any]:
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != 'fusion'}
        out.update({f'fusion.{f.name}': getattr(self.fusion, f.name) for f in dataclasses.fields(FusionConfig)})
        return out


DEFAULT_LOCALIZER_CONFIG = LocalizerConfig()   # frozen: one shared default instance
