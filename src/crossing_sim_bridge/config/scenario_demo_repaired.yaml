# The demo route after the repair of crossing D6 by grinding and welding (thesis 5.4.1): the
# same register, D6 now in state `repaired` (type 1 left as it was, type 2 reduced, 5.4.2).
# Everything else comes from scenario_demo.yaml; another seed makes it another run.
base: scenario_demo.yaml
name: demo_repaired
seed: 12
start_time: "2026-09-01T10:00:00Z"
crossings:
  - {id: D6, state: repaired}
