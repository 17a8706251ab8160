# The map with the compensator's friction model off the rock's: T_d x0.7, x1.0 (reference), x1.3, noise on.
# Only the model compensation uses a friction model; the observer uses none, so its cells would equal the
# main map's (studies/surface_control.yaml) by construction.
study:
  name: robustness
  description: friction model T_d x0.7, x1.0 and x1.3 of the rock's, noise on, 150 s each
  duration_s: 150.0
  omega_ref: {start: 0.5, stop: 15.0, step: 0.5}
  t_d_scale: [0.7, 1.0, 1.3]
  controller: [pi, lqr]
  compensator: [model]
  friction_model_scale: [0.7, 1.0, 1.3]
  noise: [true]
