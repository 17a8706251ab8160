# The paper's closed loop (Figs. 6-7): step to 10 rad/s, PI (k_p = 2, k_i = 9) + friction compensation.
scenario:
  name: paper_pi_compensation
  description: step to 10 rad/s, PI + model-based friction compensation (paper Figs. 6-7)
  duration_s: 60.0
  clock_mode: lockstep
  rate_hz: 100.0
  setpoint: {times: [0.0], values: [10.0], interpolation: step}
  controller: {mode: pi, kp: 2.0, ki: 9.0, friction_compensation: true}
