# Probe route F2: route F with a shorter tunnel (40 s) over its first 60 deg curve of R 300 m only.
base: probe_scurves_r300.yaml
name: probe_tunnel_curve_r300
gps:
  outages: [[75.0, 40.0]]
