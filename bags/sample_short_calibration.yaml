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
  gamma_ref: 431.73310971333336
  speed_ref_mps: 9.98480669657912
  exponent: 4.435238743102357
  speed_min_mps: 9.444691037460181
  speed_max_mps: 10.555810070718948
  n_references: 2
  log_rms: 2.398081733190338e-14
  band2_ratio: 0.4443287574579277
  band2_log_rms: 0.10734468244609063
- crossing_type: 54E1-1:9
  direction: facing
  wheel: rear
  gamma_ref: 210.01119312938775
  speed_ref_mps: 9.984804916838046
  exponent: 2.288348789118882
  speed_min_mps: 9.444691037460181
  speed_max_mps: 10.555806307680243
  n_references: 2
  log_rms: 2.0914668822265654e-14
  band2_ratio: 0.4067288604427324
  band2_log_rms: 0.18201313768205996
- crossing_type: 54E1-1:9
  direction: trailing
  wheel: leading
  gamma_ref: 224.23501586914062
  speed_ref_mps: 10.555979097829518
  exponent: 0.0
  speed_min_mps: 10.555979097829516
  speed_max_mps: 10.555979097829516
  n_references: 1
  log_rms: 0.0
  band2_ratio: 0.37712808835051576
  band2_log_rms: 0.0
- crossing_type: 54E1-1:9
  direction: trailing
  wheel: rear
  gamma_ref: 181.83024597167972
  speed_ref_mps: 10.555979134979959
  exponent: 0.0
  speed_min_mps: 10.555979134979959
  speed_max_mps: 10.555979134979959
  n_references: 1
  log_rms: 0.0
  band2_ratio: 0.13626890845720785
  band2_log_rms: 0.0
