format: crossing_detector.calibration
version: 1
detector:
  band1_hz:
  - 230.0
  - 350.0
  band2_hz:
  - 460.0
  - 650.0
  dj: 0.08333333333333333
  type1_band1_threshold: 1.0
  type1_band2_threshold: 0.6
  type2_band2_threshold: 0.3
  type2_min_separation_s: 0.006
  type2_min_prominence_ratio: 0.5
speed_tolerance: 0.05
model: gamma = gamma_ref * (speed_mps / speed_ref_mps) ** exponent
entries:
- crossing_type: 54E1-1:9
  direction: facing
  wheel: leading
  gamma_ref: 449.2640426226118
  speed_ref_mps: 9.985168357033086
  exponent: 4.460988958620862
  speed_min_mps: 9.444691037355433
  speed_max_mps: 10.556574770307396
  n_references: 2
  log_rms: 2.4461214127882888e-14
- crossing_type: 54E1-1:9
  direction: facing
  wheel: rear
  gamma_ref: 213.4880567367259
  speed_ref_mps: 9.985175149557737
  exponent: 2.742182886836099
  speed_min_mps: 9.444698679554214
  speed_max_mps: 10.556580590885652
  n_references: 2
  log_rms: 8.881784197001252e-16
- crossing_type: 54E1-1:9
  direction: trailing
  wheel: leading
  gamma_ref: 345.0516662597656
  speed_ref_mps: 10.555987925907422
  exponent: 0.0
  speed_min_mps: 10.55598792590742
  speed_max_mps: 10.55598792590742
  n_references: 1
  log_rms: 0.0
- crossing_type: 54E1-1:9
  direction: trailing
  wheel: rear
  gamma_ref: 262.5393981933595
  speed_ref_mps: 10.555978415282539
  exponent: 0.0
  speed_min_mps: 10.555978415282539
  speed_max_mps: 10.555978415282539
  n_references: 1
  log_rms: 0.0
