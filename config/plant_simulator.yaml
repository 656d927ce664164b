# Default plant of the `plant_simulator` node (and of `thrust-estimator simulate`).
# Stands in for the propeller rig of Pivano, Johansen & Smogeli (001): an electrically driven
# fixed-pitch propeller, D = 0.25 m, on a towing carriage, sampled at 200 Hz. SI units, omega in rad/s.
# Equation numbers refer to MODEL.md. A scenario (config/scenarios/<name>.yaml) deep-merges its
# `plant_overrides` (and its `losses`, `noise`, `drive_mode`) over these values.
plant_simulator:
  ros__parameters:
    rate_hz: 200.0                 # output rate [Hz] (shaft/state, truth/*): node 1..1000, simulate 50..1000
    scenario: thrust_step          # file stem in config/scenarios/ or a path; thrust_step closes the loop with controller.yaml
    seed: 0                        # seed of every random part (noise, unsteady loads)
    publish_clock: false           # publish /clock (use_sim_time for the other nodes)
    real_time_factor: 1.0          # pace of the node: simulated seconds per wall-clock second
    max_substep: 0.005             # longest integration substep [s] (L-stable Rosenbrock method; see README)

    propeller:                     # Wageningen B4-70, P/D about 1.0, from config/propellers/b4_70.yaml
      diameter: 0.25               # D [m] (001 Table I)
      water_density: 1000.0        # rho [kg/m^3]
      four_quadrant:               # M9: C_T(beta) = sum_k a_t[k] cos(k beta) + b_t[k] sin(k beta), k = 0..20
        a_t: [2.5350e-02, 1.7820e-01, 1.4674e-02, 2.8054e-02, -1.6328e-02, -5.3041e-02, 6.0605e-04, 3.6823e-02, -2.5429e-03, -1.7680e-02, 2.7331e-03, 2.1436e-02, -2.4782e-03, 1.2317e-03, 5.0980e-03, 7.8076e-03, -3.7816e-03, 3.5353e-03, 5.3014e-03, 2.1940e-03, -2.8306e-03]
        b_t: [0.0000e+00, -7.4777e-01, -1.3822e-02, 1.0077e-01, -1.1318e-02, 4.7186e-02, 1.0666e-02, -9.0239e-03, -7.8452e-03, 2.3941e-02, 8.0787e-03, -1.4942e-04, -3.1925e-03, 9.2620e-03, 1.5527e-03, -6.5683e-03, -6.1655e-04, 5.1033e-03, -6.0263e-04, -8.2244e-03, -6.3789e-04]
        a_q: [2.4645e-03, 2.6718e-02, 1.6056e-03, 6.5822e-03, -2.2497e-03, -7.8062e-03, 2.4126e-04, 6.1475e-03, -1.6065e-03, -3.3291e-03, 1.2311e-03, 3.1123e-03, -1.2559e-03, 1.3948e-03, 8.8397e-04, 5.0358e-05, -7.9990e-04, 1.3345e-03, 1.1928e-03, -1.3556e-04, -7.0825e-04]
        b_q: [0.0000e+00, -1.1081e-01, 1.5909e-04, 1.6455e-02, -2.0601e-03, 8.5343e-03, 8.7856e-04, -3.1327e-03, -9.6650e-04, 4.3190e-03, 1.2453e-03, 9.5986e-05, -7.9986e-04, 1.5073e-03, 2.4595e-04, -1.6918e-03, 5.1603e-04, 1.1504e-03, -4.7976e-04, -1.4566e-03, 2.3280e-04]

    shaft:                         # M11-M12, 001 Table II
      inertia: 6.07e-3             # J_m [kg m^2]
      gear_ratio: 1.0              # R_gb [-]
      friction:
        kf1: 0.397                 # Coulomb [N m]
        kf2: 9.28e-3               # linear viscous [N m s/rad]
        kf3: 6.61e-3               # nonlinear viscous [N m]
        kf4: 8.94e-2               # nonlinear viscous [s/rad]
        epsilon: 1.0e-3            # smoothing of the Coulomb term [rad/s]

    drive:
      mode: torque                 # 'torque': Q_m follows the command; 'speed': the drive's PI follows omega_ref
      max_torque: 20.0             # torque limit of the drive [N m], both modes
      torque_time_constant: 0.0    # first-order lag of the delivered torque [s]; 0.0 = none
      speed_loop:                  # the drive's own PI speed controller (speed mode)
        kp: 0.5                    # [N m s/rad]
        ki: 5.0                    # [N m/rad]

    vessel:                        # M14 (000 eq. 25), used when a scenario runs free (free_running: true)
      mode: towed                  # 'towed' (U from the scenario's profile) or 'free_running'
      mass: 200.0                  # m [kg]
      added_mass: -10.0            # X_udot [kg] (<= 0; about -0.05 m)
      linear_damping: -20.0        # X_u [kg/s] (<= 0)
      quadratic_damping: -30.0     # X_|u|u [kg/m] (<= 0; -rho C_d A / 2)
      thrust_deduction: 0.1        # t [-]

    inflow:
      wake_forward: 0.0            # wake fraction w for U >= 0 (M5; the 001 rig: 0)
      wake_reverse: 0.0            # wake fraction w for U < 0
      propeller_depth: 0.5         # shaft depth h [m] below still water: h/R = 4 (001 open-water tests)
      axial_flow:                  # M15 as corrected (damping on u_p - u_a), 000 eq. 28, 33-34
        enabled: false
        mass: 6.0                  # m_f [kg] = rho A_p L gamma
        linear_damping: 12.0       # d_f0 [kg/s] = m_f / (0.5 s)
        quadratic_damping: 98.2    # d_f [kg/m] = 2 rho A_p (momentum theory)

    losses:                        # every effect off by default
      wake_screen:                 # 001 VI-C: u_a scaled by (1 - w)
        enabled: false
        wake_forward: 0.3          # w for U > 0
        wake_reverse: 0.0          # w for U < 0
      waves:                       # 001 VI-D: regular deep-water waves and vertical propeller motion
        enabled: false
        amplitude: 0.05            # wave amplitude a [m]
        frequency: 0.69            # [Hz]
        phase: 0.0                 # [rad]
        motion_amplitude: 0.0      # vertical motion of the propeller [m] (positive up)
        motion_frequency: 0.1      # [Hz]
        motion_phase: 0.0          # [rad]
      ventilation:                 # thrust/torque loss as h/R falls (two-speed first-order lag)
        enabled: false
        onset_ratio: 1.5           # h/R where the loss starts [-]
        full_ratio: 0.5            # h/R where the loss is full [-]
        max_loss: 0.8              # fraction of the thrust lost at full ventilation [-]
        torque_exponent: 0.8       # vent_Q = vent_T ** m, m < 1: torque drops less than thrust
        tau_drop: 0.03             # time constant of the drop [s]
        tau_recover: 0.4           # time constant of the recovery [s]
      unsteady_load:               # ring-vortex fluctuation in quadrants 2 and 4 (multiplicative)
        enabled: false
        intensity: 0.15            # relative std at the worst advance angle [-]
        correlation_time: 0.3      # [s]
        thrust_torque_correlation: 0.8
      friction_drift:              # Q_f scaled by s(t) = 1 + (final_scale - 1)(1 - exp(-t/tau))
        enabled: false
        final_scale: 0.8           # [-]
        time_constant: 300.0       # [s]

    noise:                         # Gaussian measurement noise, seeded
      enabled: false
      omega_std: 0.1               # [rad/s]
      motor_torque_std: 0.02       # [N m]
      surge_speed_std: 0.01        # [m/s]
