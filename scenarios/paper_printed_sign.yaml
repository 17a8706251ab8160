# The paper's controller with the error sign as printed, e = Omega1 - Omega_ref (positive feedback).
scenario:
  name: paper_printed_sign
  description: step to 10 rad/s, PI + compensation with e = Omega1 - Omega_ref as printed in the paper
  duration_s: 60.0
  clock_mode: lockstep
  rate_hz: 100.0
  setpoint: {times: [0.0], values: [10.0], interpolation: step}
  controller: {mode: pi, kp: 2.0, ki: 9.0, friction_compensation: true, error_sign: paper}
