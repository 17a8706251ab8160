# The surface-control map: can a controller that sees only the surface (Omega2, T2 with noise) keep the bit out of
# stick-slip at every speed and rock? 30 speeds x 5 rocks x 4 controllers x 2 estimates = 1200 cells.
study:
  name: surface_control
  description: Omega_ref x T_d x controller x (observer | model), noise on, 150 s each
  duration_s: 150.0
  rate_hz: 100.0
  omega_ref: {start: 0.5, stop: 15.0, step: 0.5}
  t_d_scale: [0.7, 0.85, 1.0, 1.15, 1.3]
  controller: [pi, soft_torque, z_torque, lqr]
  compensator: [observer, model]
  friction_model_scale: [1.0]
  noise: [true]
