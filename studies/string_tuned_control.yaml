# Laws tuned from the string's own description: z_torque, lqr and string_lqg on
# strings/realistic_deviated.yaml with their parameters from the string file, not from the pendulum.
# Same grid, noise, limits and metrics as studies/string_surface_control.yaml.
# z_torque:
# - z_impedance_scale 1.3285: Z = the drill pipe's characteristic impedance zeta = J sqrt(G rho)
#   (J = pi (0.127^4 - 0.1086^4) / 32 = 1.1883e-5 m^4, sqrt(7.93e10 * 7850) = 2.4950e7 kg/(m^2 s):
#   zeta = 296.5 N m s/rad) over the default sqrt(k J1) = sqrt(306.57 * 162.48) = 223.2 of the string's
#   two-inertia equivalent: a top that presents zeta absorbs the waves arriving from the pipe.
# - z_mean_time_constant 2.01 s: the waves' round trip 2 L/c (L/c = 1.007 s, docs/string.md): the mean
#   string torque follows the wellbore friction within one round trip (10 s let it lag the 6.5 kN m).
# - z_speed_gain 0.25 1/s: chosen from 0.25, 0.5, 1.0 and the default 2.0 (docs/string.md, the sweep).
# lqr:
# - lqr_design_slope 0: the slope of the friction the bit meets where this string can be free at all
#   (3 rad/s to the torque ceiling, 5.74-6.36 rad/s by rock: below, no law here is free): the rock's Eq. (4) slope
#   there is -29 to +0.2 N m s/rad and the wellbore's sliding friction is Coulomb (no slope). The pendulum's
#   -520 is the steepest slope near 1 rad/s, a band the string cannot reach.
# - lqr_q_omega2 100: chosen from 1 and 100 (docs/string.md, the sweep).
# string_lqg (a plugin device of this package, drill_twin/core/string_lqg_device.py): an LQG designed on a
#   lumped model of the string file itself, which it reads from the plant (its defaults; docs/string.md).
study:
  name: string_tuned_control
  description: z_torque and lqr tuned from the string (Z = J sqrt(G rho), mean over 2 L/c; design slope 0), string_lqg designed on it
  duration_s: 150.0
  rate_hz: 100.0
  omega_ref: {start: 0.5, stop: 15.0, step: 0.5}
  t_d_scale: [0.7, 0.85, 1.0, 1.15, 1.3]
  controller: [z_torque, lqr, string_lqg]
  compensator: [observer]
  friction_model_scale: [1.0]
  noise: [true]
  controller_params:
    z_torque: {z_impedance_scale: 1.3285, z_mean_time_constant: 2.01, z_speed_gain: 0.25}
    lqr: {lqr_design_slope: 0.0, lqr_q_omega2: 100.0}
  plant_model: string
  string: ../strings/realistic_deviated.yaml
  plant: {bit_contact: on_bottom}
