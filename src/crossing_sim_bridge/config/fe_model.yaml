# Reduced FE vehicle-track model of a wheel passing a 54E1-1:9 crossing: default parameters.
# `crossing-sim passage ... --params FILE.yaml` merges a (partial) file of this layout over these
# defaults; unknown keys or wrong types are errors. SI units throughout (m, s, N, kg, rad).
# Sources: thesis 2.2.1 / 3.3.2 (railpad, ballast, suspension, static load), Table 2.1 (contact),
# 4.4 (crossing mode frequencies; masses, shape ratios and damping fitted),
# 5.2.2 / 5.4.3 (degradation states); the fitted values are explained in docs/fe-model.md.
# This file is kept identical to crossing_sim_bridge.synthesis.DEFAULT_PARAMS (a test checks it).
track: {young_pa: 210000000000.0, shear_modulus_pa: 81000000000.0, area_m2: 0.006977,
  inertia_m4: 2.338e-05, mass_kg_per_m: 54.77, shear_coefficient: 0.4, sleeper_spacing_m: 0.6,
  pad_stiffness_n_per_m: 1560000000.0, pad_damping_ns_per_m: 67500.0, sleeper_mass_kg: 150.0,
  ballast_stiffness_n_per_m: 45000000.0, ballast_damping_ns_per_m: 32000.0, element_length_m: 0.025,
  n_bays: 50, end_zone_m: 3.0, end_damping_ns_per_m2: 400000.0, max_mode_hz: 5000.0}
vehicle: {unsprung_mass_kg: 750.0, static_load_n: 84300.0, primary_stiffness_n_per_m: 1150000.0,
  primary_damping_ns_per_m: 2500.0}
# Hertz constants from the thesis's contact patches (Table 2.1): wing rail at t2, nose at t4
contact: {wing_patch_force_n: 74900.0, wing_patch_semi_axes_m: [0.009, 0.0033],
  nose_patch_force_n: 167100.0, nose_patch_semi_axes_m: [0.0126, 0.003]}
geometry: {wing_drop_start_m: -0.1, wing_slope_rad: 0.003, nose_tip_depth_m: 0.0028,
  nose_slope_rad: 0.007, wheel_radius_m: 0.46, transition_m: 0.15}
states:
  nominal: {}
  type1: {wing_loss_m: 0.0008, wing_loss_half_width_m: 0.203, nose_loss_m: 0.000595,
    nose_loss_at_m: 0.235, nose_loss_end_m: 0.335}
  type2: {irregularity_depth_m: 2.3e-05, irregularity_length_m: 0.018, irregularity_at_m: 0.37}
  repaired: {wing_loss_m: 0.0, nose_loss_m: 0.00085, nose_loss_at_m: 0.22, nose_loss_end_m: 0.5,
    irregularity_depth_m: 2.8e-05, irregularity_length_m: 0.018, irregularity_at_m: 0.48}
crossing_modes:
  frequencies_hz: [265.0, 490.0, 548.0, 621.0]
  modal_masses_kg: [625.0, 4160.0, 1400.0, 3560.0]
  wing_shape_ratio: [0.828, 1.17, 0.414, 2.0]
  damping_ratios: [0.0784, 0.0188, 0.038, 0.209]
  shape_node_m: [-0.416, -0.24, 0.06, -0.185]
  shape_reference_m: 0.25
  section_bending_stiffness_n_m2: 4909800.0
  section_mass_kg_per_m: 54.77
  panel_start_m: -1.5
  panel_end_m: 2.5
  taper_m: 0.6
numerics: {oversample: 2, lead_in_m: 1.2}
profile_csv: ''
