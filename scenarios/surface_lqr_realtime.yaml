# On the twin: the best surface-only controller (lqr on the observer) in realtime, with the
# study's measurement noise and limits, step to 10 rad/s.
scenario:
  name: surface_lqr_realtime
  description: realtime, lqr on the surface observer, noise 0.05 rad/s and 50 N m, |T2| <= 10 kN m, ramp 1 rad/s^2
  duration_s: 60.0
  clock_mode: realtime
  rate_hz: 100.0
  setpoint: {times: [0.0], values: [10.0], interpolation: step}
  controller: {mode: lqr, torque_min: -10000.0, torque_max: 10000.0,
               setpoint_ramp: 1.0, saturation_tolerance: 1000.0}
  friction_compensator: {mode: observer}
  plant: {sigma_omega2: 0.05, sigma_t2: 50.0, noise_seed: 1}
