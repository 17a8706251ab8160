# Low speed, where this model falls into a stick-slip limit cycle: ramp to 2 rad/s, PI + compensation.
scenario:
  name: low_speed_stick_slip
  description: ramp to 2 rad/s over 5 s, PI + friction compensation; the bit sticks and slips
  duration_s: 60.0
  clock_mode: lockstep
  rate_hz: 100.0
  setpoint: {times: [0.0, 5.0], values: [0.0, 2.0], interpolation: linear}
  controller: {mode: pi, friction_compensation: true}
