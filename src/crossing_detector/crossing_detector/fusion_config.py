"""Noise model and gates of the GPS / tachometer position filter (`fusion.PositionFilter`; the model
is described there, thesis 5.2.1)."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class FusionConfig:
    """Noise model and gates of the filter; defaults suit a measurement coach at 5-40 m/s."""

    odometer_noise_m_per_sqrt_m: float = 0.005     # along-track slip/quantisation noise
    gps_odometer_noise_m_per_sqrt_m: float = 0.05  # the same for distance integrated from GPS speed
    lateral_noise_m_per_sqrt_m: float = 0.02       # path-model error across the track
    heading_noise_rad_per_sqrt_m: float = 0.001    # heading random walk of the path model
    curvature_sigma_per_m: float = 2e-3             # stationary spread of the curvature estimate (R 500 m) [1/m]
    curvature_length_m: float = 150.0               # its correlation length along the track
    min_curve_radius_m: float = 150.0               # tightest curve of the line: unobserved track at 2 sigma [m]
    scale_noise_per_sqrt_m: float = 2e-6            # wheel wear / diameter drift
    initial_scale_sigma: float = 0.02               # prior on the wheel diameter error (2 %)
    default_fix_sigma_m: float = 5.0                # when a fix has no covariance
    min_fix_sigma_m: float = 0.3                    # floor on a fix's claimed accuracy (its white part)
    fix_error_correlation_s: float = 5.0            # GPS error correlation time (0: white fixes)
    fix_white_fraction: float = 0.25                # share of a fix's covariance that is white
    course_sigma_mps: float = 0.2                   # GPS velocity noise; course sigma = this / speed
    min_course_speed_mps: float = 2.0               # below this a GPS course is noise
    use_gps_speed: bool = True                      # GPS speed updates the odometer scale
    init_baseline_m: float = 40.0                   # displacement between fixes to initialise heading
    gate_probability: float = 0.999                 # chi-square gate of every update
    max_consecutive_rejects: int = 20               # creeping rejects: then re-initialise from GPS
    step_gate_factor: float = 2.0                   # innovation change > this x gate radius: a GPS jump
    max_gps_jump_s: float = 300.0                   # a GPS step dead reckoning still rules out after this: adopted
    course_reset_count: int = 10                    # consecutive rejected courses: heading := GPS course
    trust_after_fixes: int = 10                     # accepted fixes that confirm a re-initialised state
    landmark_lateral_sigma_m: float = 2.0           # a found crossing: the antenna is abeam its nose tip within this
    history_size: int = 4096                        # odometer samples kept (tacho at 100 Hz: 40 s)

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if isinstance(value, bool):
                continue
            if name == 'fix_error_correlation_s' and value == 0:
                continue
            if not value > 0:
                raise ValueError(f'FusionConfig.{name} must be > 0, got {value!r}')
        if not self.fix_white_fraction <= 1:
            raise ValueError('FusionConfig.fix_white_fraction must be in (0, 1]')
        if not self.gate_probability < 1:
            raise ValueError('FusionConfig.gate_probability must be < 1')
        if not self.step_gate_factor >= 1:
            raise ValueError('FusionConfig.step_gate_factor must be >= 1 (a step lies beyond the gate)')


DEFAULT_FUSION_CONFIG = FusionConfig()   # frozen: one shared default instance
