# The paper's Fig. 5: no controller, T2 = C2 Omega_ref, step to 10 rad/s.
scenario:
  name: paper_open_loop
  description: step to 10 rad/s, open loop T2 = C2 Omega_ref (paper Fig. 5)
  duration_s: 60.0
  clock_mode: lockstep
  rate_hz: 100.0
  setpoint: {times: [0.0], values: [10.0], interpolation: step}
  controller: {mode: open_loop}
