# The paper's closed loop (step to 10 rad/s, PI k_p = 2, k_i = 9 + friction compensation) on the
# distributed string whose lumped equivalent is Table 1's pendulum.
scenario:
  name: string_paper_step
  description: paper step to 10 rad/s, PI + compensation, on the distributed paper-equivalent string
  duration_s: 60.0
  clock_mode: lockstep
  rate_hz: 100.0
  plant_model: string
  string: strings/paper_equivalent.yaml
  setpoint: {times: [0.0], values: [10.0], interpolation: step}
  controller: {mode: pi, kp: 2.0, ki: 9.0, friction_compensation: true}
