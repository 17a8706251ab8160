# Off-bottom start-up in the deviated well: the top drive's speed loop (soft_torque: a PI on the
# measured top speed) ramps the surface to 40 rpm (4.19 rad/s) over 20 s. The string winds up against
# the wellbore's static friction, the bit breaks free, and with the static limit above the sliding one
# the string can stick and slip with the bit off bottom.
scenario:
  name: string_off_bottom_startup
  description: off-bottom start-up to 40 rpm in the deviated well (3200 m), top-drive speed loop
  duration_s: 120.0
  clock_mode: lockstep
  rate_hz: 100.0
  plant_model: string
  string: strings/realistic_deviated.yaml
  plant: {bit_contact: off_bottom}
  setpoint: {times: [0.0, 20.0], values: [0.0, 4.18879], interpolation: linear}
  controller: {mode: soft_torque, friction_compensation: false}
