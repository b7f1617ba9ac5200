# Probe route I: route A (R 190 m, 12 m/s, 30 s stop) with another seed and a 21 m multipath offset
# lasting 50 s (longer than the 30 s after which the filter used to adopt an offset), over A4-A6.
base: ../../config/bench_curves_r190.yaml
name: probe_long_jump_r190
seed: 55
gps:
  jumps: [[55.0, 50.0, 15.0, -15.0]]
crossings:
  - {id: A3, state: type1}
  - {id: A8, state: type2}
