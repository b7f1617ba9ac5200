# tacho_node parameters (thesis 5.2.1: tachometer for speed and positioning)
tacho_node:
  ros__parameters:
    source: simulated            # simulated | gpiod | nidaqmx
    pulses_per_revolution: 100
    wheel_diameter_m: 0.92
    direction: forward           # single-phase sources; quadrature sources measure it
    publish_rate_hz: 50.0
    speed_window_s: 0.25
    standstill_timeout_s: 2.0
    frame_id: tacho
    sim_profile_times_s: [0.0, 20.0, 80.0, 100.0]
    sim_profile_speeds_mps: [0.0, 21.0, 21.0, 0.0]
    sim_profile_loop: true
    gpio_chip: /dev/gpiochip0
    gpio_line_a: 17
    gpio_line_b: -1
    gpio_bias: pull_up
    daq_counter: cDAQ1Mod3/ctr0
    daq_two_phase: false
