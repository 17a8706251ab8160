# drill_twin parameters: the paper's values (Abdulgalil & Siguerdidjane 2004, Table 1 and Eq. 4)
# and, where the paper is silent, this project's assumptions (marked ASSUMPTION).
# Units are SI throughout; angles in rad. Every value is checked against its range at start-up.
/**:
  ros__parameters:
    rate_hz: 100.0            # [Hz] exchange rate of all nodes
    clock_mode: realtime      # realtime | lockstep (the launcher sets lockstep for scenario runs)
    duration_s: 0.0           # [s] 0 = run until stopped
    step_timeout_s: 5.0       # [s] lockstep: wait for one step's inputs
    startup_timeout_s: 30.0   # [s] lockstep: wait for the first inputs

/**/plant:
  ros__parameters:
    j1: 374.0                 # [kg m^2] BHA + 1/3 drillstring inertia (Table 1)
    j2: 2122.0                # [kg m^2] rotary table + drive inertia (Table 1)
    c1: 0.5                   # [N m s/rad] BHA damping (Table 1)
    c2: 425.0                 # [N m s/rad] rotary table damping (Table 1)
    k: 473.0                  # [N m/rad] drillstring stiffness (Table 1)
    t_d: 500.0                # [N m] T_lobdyn (Eq. 4)
    alpha1: 9.5               # (Eq. 4)
    alpha2: 2.2               # (Eq. 4)
    alpha3: 35.0              # (Eq. 4)
    omega1_0: 0.0             # [rad/s] rig at rest
    phi_0: 0.0                # [rad]
    omega2_0: 0.0             # [rad/s]
    sigma_omega2: 0.0         # [rad/s] noise on the measured table speed (off: the paper; studies use 0.05)
    sigma_t2: 0.0             # [N m] noise on the measured table torque (off: the paper; studies use 50)
    noise_seed: 1

/**/top_drive:
  ros__parameters:
    k_m: 2.5                  # [N m/A] ASSUMPTION: motor constant (K = n K_m = 18 N m/A at the table)
    gear_ratio: 7.2           # [-] n, from J2 = 930 + 7.2^2 * 23 (Serrarens et al. 1998)
    resistance: 0.05          # [ohm] ASSUMPTION
    inductance: 0.001         # [H] ASSUMPTION (L/R = 20 ms)
    voltage_limit: 600.0      # [V] ASSUMPTION
    current_limit: 800.0      # [A] ASSUMPTION (|T2| <= 14.4 kN m)
    current_loop_time_constant: 0.005   # [s] ASSUMPTION: current regulator closed loop
    current_loop_rate_hz: 2000.0        # [Hz] ASSUMPTION: current regulator update rate

/**/friction_compensator:
  ros__parameters:
    mode: model               # model (paper: T_lob of the model at the true Omega1) | observer | off
    # the compensator's friction model; equal to the plant's = the paper's perfect-model case
    t_d: 500.0
    alpha1: 9.5
    alpha2: 2.2
    alpha3: 35.0
    # the surface observer's Kalman tuning and its drillstring model (= Table 1)
    observer_t_lob_rate: 30.0         # [N m/s^0.5] random walk of T_lob
    observer_sigma_omega2: 0.05       # [rad/s]
    observer_sigma_t2: 50.0           # [N m]
    j1: 374.0
    j2: 2122.0
    c1: 0.5
    c2: 425.0
    k: 473.0

/**/controller:
  ros__parameters:
    mode: pi                          # pi | open_loop | soft_torque | z_torque | lqr
    kp: 2.0                           # [N m s/rad] (paper, Section 5)
    ki: 9.0                           # [N m/rad] (paper, Section 5)
    c2_feedforward: 425.0             # [N m s/rad] C2 in T2 = C2 Omega_ref + u (Eq. 3)
    error_sign: reference_minus_measured   # or 'paper': e = Omega1 - Omega_ref as printed
    friction_compensation: true
    torque_min: -14400.0              # [N m] = -n K_m I_max
    torque_max: 14400.0               # [N m] =  n K_m I_max (studies: +-10 kN m)
    setpoint_ramp: 0.0                # [rad/s^2] 0 = the paper's step (studies: 1)
    saturation_tolerance: 0.0         # [N m] 0 = no drive-saturation anti-windup, as the paper (studies: 1000)
    # the controller's drillstring model (soft_torque, z_torque, lqr); the same as the observer's
    j1: 374.0
    j2: 2122.0
    c1: 0.5
    c2: 425.0
    k: 473.0
    setpoint_times: [0.0]             # [s]
    setpoint_values: [10.0]           # [rad/s] the paper's step to 10 rad/s
    setpoint_interpolation: step      # step | linear
