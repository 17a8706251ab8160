# On-bottom drilling on the realistic string at 3 rad/s (28.6 rpm), below every built-in law's free band
# there: string_lqg (a law designed on the string file, docs/string.md) brings the string up to 4 rad/s
# with a soft speed loop, takes over and walks down to 3 rad/s. Noise on the measured table speed and
# torque as in the studies.
scenario:
  name: string_lqg_on_bottom
  description: on-bottom drilling at 3 rad/s on the realistic string, string_lqg (designed on the string file)
  duration_s: 150.0
  clock_mode: lockstep
  rate_hz: 100.0
  plant_model: string
  string: strings/realistic_deviated.yaml
  plant: {bit_contact: on_bottom, sigma_omega2: 0.05, sigma_t2: 50.0}
  setpoint: {times: [0.0], values: [3.0]}
  devices: {controller: string_lqg}
