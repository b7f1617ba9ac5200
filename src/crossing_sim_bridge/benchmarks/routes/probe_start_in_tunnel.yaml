# Probe route H: route C (R 2000 m, 25 m/s, 120 s stop, reversal) with another seed and no GPS for
# the first 45 s: the run starts in a tunnel, three crossings are passed before the first fix.
base: ../../config/bench_reversal_r2000.yaml
name: probe_start_in_tunnel
seed: 77
gps:
  outages: [[0.0, 45.0]]
crossings:
  - {id: C2, state: type1}
  - {id: C5, state: type2}
