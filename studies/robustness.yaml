# The same map with the compensator's friction model 30 % off the rock's (model mode uses it; the
# observer uses no friction model, so its cells are the reference), noise on.
study:
  name: robustness
  description: friction model T_d x0.7 and x1.3 of the rock's, noise on, 150 s each
  duration_s: 150.0
  omega_ref: {start: 0.5, stop: 15.0, step: 0.5}
  t_d_scale: [0.7, 1.0, 1.3]
  controller: [pi, lqr]
  compensator: [model, observer]
  friction_model_scale: [0.7, 1.3]
  noise: [true]
