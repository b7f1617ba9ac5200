# Calibration run for the short test route: the same route and speeds as scenario_short.yaml,
# every crossing nominal, another seed (other background vibration, GPS noise).
base: ../../src/crossing_sim_bridge/config/scenario_short.yaml
name: short_calibration
seed: 21
crossings:
  - {id: S2, state: nominal}
  - {id: S3, state: nominal}
