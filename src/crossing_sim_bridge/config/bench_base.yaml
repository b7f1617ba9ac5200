# Shared part of the localization benchmark route set (bench_curves_r190.yaml, bench_tunnel_r600.yaml,
# bench_reversal_r2000.yaml; scored by crossing_detector/benchmarks/real_lines.py). Not a run by itself:
# each route file starts from it with `base: bench_base.yaml`. Format: scenario_example.yaml.
start_time: "2026-03-02T08:00:00Z"
coach:
  wheel_diameter_m: 0.92
  wheel_diameter_error: 0.004
  channels:
    - {name: a1_left_z,  axle: 1, side: left,  axis: vertical, offset_from_gps_m: 1.25}
    - {name: a1_right_z, axle: 1, side: right, axis: vertical, offset_from_gps_m: 1.25}
    - {name: a2_left_z,  axle: 2, side: left,  axis: vertical, offset_from_gps_m: -1.25}
    - {name: a2_right_z, axle: 2, side: right, axis: vertical, offset_from_gps_m: -1.25}
welds:
  spacing_m: 30.0
gps:
  rate_hz: 10.0
  sigma_m: 1.5
  correlation_s: 5.0
tacho:
  rate_hz: 50.0
  pulses_per_revolution: 100
