# Route scenario for the simulation bridge (sim_bridge_node, crossing-sim route): every key
# explained. Units are in the key names; unknown keys are errors; `null` or a missing key
# takes the default shown. Load and check one with:
#   crossing-sim route scenario_example.yaml --check
#
# base: other.yaml          # optional: start from another scenario (path relative to this file);
#                           # mappings merge key by key, `crossings` entries merge by `id`.
name: example               # run name (truth file, bag metadata); default: the file name
seed: 42                    # every random stream (vibration, welds, GPS noise, scatter) [int >= 0]
start_time: "2026-03-01T10:00:00Z"   # UTC time of sample 0 (header stamps), ISO 8601
sample_rate_hz: 25600.0     # ABA sampling rate (thesis 4.2.1: 25.6 kHz)
block_samples: 1280         # samples per channel per aba/raw block (1280 = 50 ms)

route:
  points:                   # WGS84 polyline [lat_deg, lon_deg], at least 2 points
    - [52.0900, 5.1100]
    - [52.0918, 5.1130]
    - [52.0924, 5.1148]
  corner_radius_m: 500.0    # every interior vertex becomes a circular arc of this radius, tangent to
                            # both legs (track has no kinks); >= 150 m; an arc that does not fit
                            # between its neighbouring vertices is an error [m]. Distances along the
                            # route (start_m, position_m, ...) run along the arcs.
  direction: forward        # forward = first -> last point; reverse = last -> first
  start_m: 0.0              # GPS antenna position at t = 0, along the polyline from its first
                            # point [m]; default: the start of the polyline in `direction`
  end_m: 420.0              # the run ends when the antenna gets here [m]; default: the other end
  reverse_at_m: null        # e.g. 300.0: the coach stops there (braking at speed.decel_mps2), waits
                            # reverse_dwell_s and runs back to start_m, passing the crossings before
                            # it again in the other orientation (the other end of the coach leads,
                            # the tacho direction reverses); not together with end_m [m]
  reverse_dwell_s: 20.0     # stand-still at the reversal [s]
  altitude_m: 2.0           # ellipsoidal height reported in gps/fix [m]

speed:                      # piecewise-linear speed profile, constant after the last point
  along: distance           # breakpoints in distance travelled since the start [m] or `time` [s]
  unit: km/h                # km/h or m/s; every profile speed must be > 0 (stand-still: `stops`)
  profile:                  # [x, speed]; x strictly increasing, the first >= 0
    - [0, 28]
    - [150, 28]
    - [220, 36]             # accelerate from 28 to 36 km/h between 150 and 220 m travelled
  decel_mps2: 0.5           # braking into and accelerating out of stops and the reversal [m/s^2]
  stops: []                 # stand-stills on the way out, e.g. [{at_m: 250.0, dwell_s: 30.0}]: brake
                            # to 0 at route position at_m (inside the run), no tacho pulse for
                            # dwell_s (> 0), accelerate back to the profile; a stop with no room to brake
                            # (after the start or the previous stop) is an error

coach:
  front_leading: true       # the coach's front (where offsets are positive) leads; false = the coach
                            # runs rear first (tacho direction REVERSE, sides and axles swap roles)
  wheel_diameter_m: 0.92    # nominal diameter the tachometer uses [m]
  wheel_diameter_error: 0.003   # relative: true diameter = nominal * (1 + error) -> odometer drift
  rear_wheel_gain: 0.76     # rear-wheel crossing response relative to the leading wheel
                            # (thesis 4.3.3: leading wheel 30-35 % larger amplitude)
  longitudinal_gain: 0.3    # longitudinal channels get this share of the vertical response
                            # (thesis 4.3.4: LABA 58-76 % smaller than VABA)
  channels:                 # the instrumented axle boxes of one bogie (thesis 4.2.1, Figure 4.3b):
                            # vertical channels on both sides of at least two axles; the channels of
                            # one axle share its offset
    - {name: a1_left_z,  axle: 1, side: left,  axis: vertical,     offset_from_gps_m: 1.25}
    - {name: a1_right_z, axle: 1, side: right, axis: vertical,     offset_from_gps_m: 1.25}
    - {name: a2_left_z,  axle: 2, side: left,  axis: vertical,     offset_from_gps_m: -1.25}
    - {name: a2_right_z, axle: 2, side: right, axis: vertical,     offset_from_gps_m: -1.25}
    - {name: a1_left_x,  axle: 1, side: left,  axis: longitudinal, offset_from_gps_m: 1.25, range_mps2: 250.0}
    - {name: a2_left_x,  axle: 2, side: left,  axis: longitudinal, offset_from_gps_m: -1.25, range_mps2: 250.0}
    # keys: name, axle (>= 1, 1 = front), side (left/right seen in the coach's forward direction),
    # axis (vertical/longitudinal, default vertical), offset_from_gps_m (+ towards the front),
    # range_mps2 (full scale, default 500; samples at or beyond it are flagged clipped)

crossings:                  # sorted by position; each one is passed by every instrumented wheel
  - id: X1                  # register id (unique)
    type: 54E1-1:9          # crossing type (thesis 4.2), default 54E1-1:9
    position_m: 100.0       # nose tip along the polyline from its first point [m] ...
    # lat: 52.0906          # ... or the nose tip's lat/lon, projected onto the route; an error
    # lon: 5.1110           #     when further than max_offset_m (default 5 m) from it
    nose_side: left         # rail of the nose, seen from the closure rail towards the nose tip
    orientation: facing     # this run passes it facing (closure rail -> nose) or trailing (4.3.2)
    state: nominal          # nominal | type1 | type2 | repaired (reduced FE model, thesis 5.3.3/5.4)
    track: "1"              # optional track name for the register
  - id: X2
    position_m: 200.0
    nose_side: right
    orientation: trailing
    state: type1
  # - id: X3                # an external FE result instead of the built-in model:
  #   position_m: 300.0
  #   nose_side: left
  #   orientation: facing
  #   fe_file: my_passage.csv        # CSV or LS-DYNA nodout, relative to this file
  #   fe_options: {units: mm_ms}     # passed to the FE importer (see docs/simulation.md)

synthesis:                  # the crossing passages (synthesized once, cached on disk)
  before_m: 1.5             # window before the nose tip [m]
  after_m: 2.5              # and after it [m]; crossings must lie this far inside the run
  speed_step_mps: 0.05      # passages are synthesized at the speed rounded to this step [m/s]
  gain_sigma: 0.05          # log-normal passage-to-passage amplitude scatter (repeatability, 4.3.1)

background:
  level: 1.0                # factor on the plain-track vibration (broadband, speed dependent); 0 = off

welds:                      # thesis 5.2.1, Figure 5.5: transients of crossing-like amplitude, other bands
  spacing_m: 30.0           # plain-track weld spacing on each rail (rails staggered); 0 = none [m]
  jitter_m: 4.0             # +- uniform jitter of each weld position [m], < spacing / 2
  amplitude_mps2: 60.0      # peak ABA of an average weld at ref_speed_mps, grows with speed [m/s^2]
  ref_speed_mps: 10.0
  beside_crossings_m: [-4.8, 6.6]   # welds on the nose rail at these offsets from each nose tip [m]
  clear_of_crossings_m: 3.0 # no plain-track weld closer than this to a nose tip [m]
  bands_hz: [[60, 150], [700, 1100]]  # one damped mode per band, frequency drawn within it [Hz]

gps:
  rate_hz: 10.0             # fix rate (0 < rate <= 50) [Hz]
  sigma_m: 1.5              # 1-sigma position error per horizontal axis [m]
  correlation_s: 5.0        # Gauss-Markov correlation time of that error; 0 = white [s]
  velocity_sigma_mps: 0.05  # speed noise of gps/vel [m/s]
  outages:                  # [start_s, duration_s] since the run start: NO_FIX, no gps/vel
    - [12.0, 4.0]
  jumps: []                 # multipath: [start_s, duration_s, east_m, north_m], the fixes offset by
                            # (east, north) while still claiming sigma_m, e.g. [[30.0, 5.0, 20.0, -10.0]]

tacho:
  rate_hz: 50.0             # tacho message rate [Hz]
  pulses_per_revolution: 100
