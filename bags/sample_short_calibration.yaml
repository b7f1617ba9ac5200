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
  gamma_ref: 592.2231932088453
  speed_ref_mps: 9.984943892967262
  exponent: 3.9553724246131945
  speed_min_mps: 9.444691037460181
  speed_max_mps: 10.556100157249272
  n_references: 2
  log_rms: 0.0
  band2_ratio: 0.4171437091347
  band2_log_rms: 0.10249834844317274
- crossing_type: 54E1-1:9
  direction: facing
  wheel: rear
  gamma_ref: 297.4133178643033
  speed_ref_mps: 9.984937787537268
  exponent: 2.2807855300979947
  speed_min_mps: 9.444690995236657
  speed_max_mps: 10.556087295102815
  n_references: 2
  log_rms: 8.881784197001252e-16
  band2_ratio: 0.3743551183223393
  band2_log_rms: 0.15109685379606885
- crossing_type: 54E1-1:9
  direction: trailing
  wheel: leading
  gamma_ref: 262.28875732421875
  speed_ref_mps: 10.55598973346453
  exponent: 0.0
  speed_min_mps: 10.55598973346453
  speed_max_mps: 10.55598973346453
  n_references: 1
  log_rms: 0.0
  band2_ratio: 0.5397740322557749
  band2_log_rms: 0.0
- crossing_type: 54E1-1:9
  direction: trailing
  wheel: rear
  gamma_ref: 205.0736236572266
  speed_ref_mps: 10.555989696314048
  exponent: 0.0
  speed_min_mps: 10.55598969631405
  speed_max_mps: 10.55598969631405
  n_references: 1
  log_rms: 0.0
  band2_ratio: 0.21862628309177917
  band2_log_rms: 0.0
