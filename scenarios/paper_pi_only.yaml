# The paper's PI without friction compensation, step to 10 rad/s.
scenario:
  name: paper_pi_only
  description: step to 10 rad/s, PI (k_p = 2, k_i = 9) without friction compensation
  duration_s: 60.0
  clock_mode: lockstep
  rate_hz: 100.0
  setpoint: {times: [0.0], values: [10.0], interpolation: step}
  controller: {mode: pi, kp: 2.0, ki: 9.0, friction_compensation: false}
