# Default plant of the `plant_simulator` node (and of `thrust-estimator simulate`).
# Stands in for the propeller rig of Pivano, Johansen & Smogeli (001): an electrically driven
# fixed-pitch propeller, D = 0.25 m, on a towing carriage, sampled at 200 Hz. SI units, omega in rad/s.
# Equation numbers refer to MODEL.md. A scenario (config/scenarios/<name>.yaml) deep-merges its
# `plant_overrides` (and its `losses`, `noise`, `drive_mode`) over these values.
# Comments: each parameter's description [unit], rule (docs/plant.md lists them too). Regenerate with
#   .venv/bin/python scripts/make_plant_config.py config/plant_simulator.yaml config/plant_simulator.yaml
/**/plant_simulator:
  ros__parameters:
    rate_hz: 200.0                  # output rate (shaft/state, truth/*): node 1..1000, simulate 50..1000 [Hz], > 0
    scenario: thrust_step           # file stem in config/scenarios/ or a path; thrust_step closes the loop with controller.yaml, a non-empty string
    seed: 0                         # seed of every random part (noise, unsteady loads), >= 0
    publish_clock: false            # publish /clock (use_sim_time for the other nodes), true or false
    real_time_factor: 1.0           # pace of the node: simulated seconds per wall-clock second [-], in (0, 100]
    max_substep: 0.005              # longest integration substep (L-stable Rosenbrock method) [s], in (0, 0.1]

    propeller:                      # four-quadrant propeller, M6-M9 (001 eq. 10-13)
      diameter: 0.25                # propeller diameter D (001 Table I) [m], in [0.01, 20]
      water_density: 1000.0         # water density rho [kg/m^3], in [600, 1500]
      four_quadrant:
        # C_T(beta) cosine coefficients A_k, k = 0..N (M9) [-]
        a_t: [0.02535, 0.1782, 0.014674, 0.028054, -0.016328, -0.053041,
              0.00060605, 0.036823, -0.0025429, -0.01768, 0.0027331, 0.021436,
              -0.0024782, 0.0012317, 0.005098, 0.0078076, -0.0037816, 0.0035353,
              0.0053014, 0.002194, -0.0028306]
        # C_T(beta) sine coefficients B_k (M9) [-], as many values as a_t
        b_t: [0.0, -0.74777, -0.013822, 0.10077, -0.011318, 0.047186,
              0.010666, -0.0090239, -0.0078452, 0.023941, 0.0080787, -0.00014942,
              -0.0031925, 0.009262, 0.0015527, -0.0065683, -0.00061655, 0.0051033,
              -0.00060263, -0.0082244, -0.00063789]
        # C_Q(beta) cosine coefficients (M9) [-], as many values as a_t
        a_q: [0.0024645, 0.026718, 0.0016056, 0.0065822, -0.0022497, -0.0078062,
              0.00024126, 0.0061475, -0.0016065, -0.0033291, 0.0012311, 0.0031123,
              -0.0012559, 0.0013948, 0.00088397, 5.0358e-05, -0.0007999, 0.0013345,
              0.0011928, -0.00013556, -0.00070825]
        # C_Q(beta) sine coefficients (M9) [-], as many values as a_t
        b_q: [0.0, -0.11081, 0.00015909, 0.016455, -0.0020601, 0.0085343,
              0.00087856, -0.0031327, -0.0009665, 0.004319, 0.0012453, 9.5986e-05,
              -0.00079986, 0.0015073, 0.00024595, -0.0016918, 0.00051603, 0.0011504,
              -0.00047976, -0.0014566, 0.0002328]

    shaft:                          # shaft and friction, M11-M12 (001 Table II by default)
      inertia: 0.00607              # J_m: motor, gear and propeller together (M11) [kg m^2], in [1e-07, 1e+07]
      gear_ratio: 1.0               # R_gb (M11) [-], in [0.001, 1000]
      friction:                     # shaft friction Q_f (M12)
        kf1: 0.397                  # Coulomb friction kf1 (M12) [N m], in (0, 1e+07]
        kf2: 0.00928                # linear viscous friction kf2 (M12) [N m s/rad], in (0, 1e+07]
        kf3: 0.00661                # nonlinear viscous friction kf3 (M12) [N m], in (0, 1e+07]
        kf4: 0.0894                 # nonlinear viscous friction kf4 (M12) [s/rad], in (0, 10000]
        epsilon: 0.001              # Coulomb smoothing speed epsilon (M12) [rad/s], in [1e-09, 1000]

    drive:                          # the motor drive
      mode: torque                  # 'torque': Q_m follows the command; 'speed': the drive's PI follows omega_ref, one of 'torque', 'speed'
      max_torque: 20.0              # torque limit of the drive, both modes [N m], > 0
      torque_time_constant: 0.0     # first-order lag of the delivered torque; 0 = none [s], >= 0
      speed_loop:                   # the drive's own PI speed controller (speed mode)
        kp: 0.5                     # proportional gain of the drive's speed loop [N m s/rad], >= 0
        ki: 5.0                     # integral gain of the drive's speed loop [N m/rad], >= 0

    vessel:                         # surge model, M14 (000 eq. 25)
      mode: towed                   # 'towed' (U from the scenario's profile) or 'free_running' (M14), one of 'towed', 'free_running'
      mass: 200.0                   # vessel mass m [kg], > 0
      added_mass: -10.0             # added mass X_udot (about -0.05 m) [kg], <= 0 (SNAME sign convention)
      linear_damping: -20.0         # linear surge damping X_u [kg/s], <= 0 (SNAME sign convention)
      quadratic_damping: -30.0      # quadratic surge damping X_|u|u (-rho C_d A / 2) [kg/m], <= 0 (SNAME sign convention)
      thrust_deduction: 0.1         # thrust deduction t [-], in [0, 1)

    inflow:                         # inflow to the propeller, M5, M15
      wake_forward: 0.0             # wake fraction w for U >= 0 (M5; the 001 rig: 0) [-], in [0, 1)
      wake_reverse: 0.0             # wake fraction w for U < 0 (M5) [-], in [0, 1)
      propeller_depth: 0.5          # shaft depth h below still water (h/R = 4: 001 open-water tests) [m], > 0
      axial_flow:                   # M15 as corrected (damping on u_p - u_a)
        enabled: false              # axial-flow dynamics M15 as corrected (000 eq. 28), true or false
        mass: 6.0                   # m_f = rho A_p L gamma (000 eq. 33) [kg], > 0
        linear_damping: 12.0        # d_f0 = m_f / (0.5 s) (000 eq. 34) [kg/s], >= 0, > 0 when quadratic_damping is 0
        quadratic_damping: 98.2     # d_f = 2 rho A_p (momentum theory) [kg/m], >= 0
      wake_variation: 0.0           # dw(t) added to the wake fraction, w(t) = w + dw(t) clamped to [0, 0.95]; a scenario profile [-], a number or a profile mapping (config/scenarios)
      disc_lag: 0.0                 # first-order lag of the disc inflow u_a behind (1 - w)(1 - w_s) U; 0 = none [s], >= 0
      turbulence:                   # Ornstein-Uhlenbeck turbulence on the disc inflow
        enabled: false              # Ornstein-Uhlenbeck turbulence on the disc inflow, seeded, true or false
        std: 0.04                   # standard deviation of the turbulent inflow [m/s], >= 0
        correlation_time: 0.5       # correlation time of the turbulence [s], > 0

    losses:                         # thrust losses, every effect off by default
      wake_screen:                  # 001 VI-C: u_a scaled by (1 - w)
        enabled: false              # wake screen upstream of the propeller (001 §VI-C), true or false
        wake_forward: 0.3           # wake fraction w of the screen for U > 0 [-], in [0, 1)
        wake_reverse: 0.0           # wake fraction w of the screen for U < 0 [-], in [0, 1)
      waves:                        # 001 VI-D: regular deep-water waves and vertical propeller motion
        enabled: false              # regular deep-water waves and vertical propeller motion, true or false
        amplitude: 0.05             # wave amplitude a [m], >= 0
        frequency: 0.69             # wave frequency f_w [Hz], > 0
        phase: 0.0                  # wave phase [rad], finite
        motion_amplitude: 0.0       # vertical motion of the propeller (positive up) [m], >= 0
        motion_frequency: 0.1       # frequency of the vertical motion [Hz], > 0
        motion_phase: 0.0           # phase of the vertical motion [rad], finite
      ventilation:                  # thrust/torque loss as h/R falls
        enabled: false              # thrust/torque loss as h/R falls (two-speed first-order lag), true or false
        onset_ratio: 1.5            # h/R where the loss starts [-], finite, > full_ratio
        full_ratio: 0.5             # h/R where the loss is full [-], >= 0
        max_loss: 0.8               # fraction of the thrust lost at full ventilation [-], in [0, 1)
        torque_exponent: 0.8        # m in vent_Q = vent_T ** m; m < 1: the torque drops less than the thrust [-], in (0, 1]
        tau_drop: 0.03              # time constant of the drop [s], > 0
        tau_recover: 0.4            # time constant of the recovery [s], > 0, >= tau_drop
      unsteady_load:                # ring-vortex fluctuation in quadrants 2 and 4
        enabled: false              # ring-vortex fluctuation in quadrants 2 and 4 (multiplicative), true or false
        intensity: 0.15             # relative std at the worst advance angle [-], >= 0
        correlation_time: 0.3       # correlation time of the fluctuation [s], > 0
        thrust_torque_correlation: 0.8 # correlation of the thrust and torque fluctuations [-], in [-1, 1]
      friction_drift:               # slow drift of the friction torque
        enabled: false              # Q_f scaled by s(t) = 1 + (final_scale - 1)(1 - exp(-t/tau)) (M12), true or false
        final_scale: 0.8            # final scale of the friction (0.8: warm oil, less friction) [-], > 0
        time_constant: 300.0        # time constant tau of the drift [s], > 0

    noise:                          # Gaussian measurement noise, seeded
      enabled: false                # Gaussian measurement noise, seeded, true or false
      omega_std: 0.1                # standard deviation of the measured omega [rad/s], >= 0
      motor_torque_std: 0.02        # standard deviation of the measured Q_m [N m], >= 0
      surge_speed_std: 0.01         # standard deviation of the measured U [m/s], >= 0

    sensors:                        # the sensors: noise, bias, drift, quantisation, latency, dropouts, stuck values, glitches
      shaft_speed:                  # the shaft-speed encoder [rad/s]
        noise: 0.0                  # standard deviation of white noise (channel unit), >= 0
        relative_noise: 0.0         # standard deviation of white noise relative to |value| [-], >= 0
        bias: 0.0                   # constant offset (channel unit)
        drift: 0.0                  # standard deviation of the slow drift (channel unit), >= 0
        relative_drift: 0.0         # standard deviation of the slow drift relative to |value| [-], >= 0
        drift_time: 20.0            # correlation time of the drift (Ornstein-Uhlenbeck) [s], > 0
        quantum: 0.0                # quantisation step (0: none; channel unit), >= 0
        latency: 0.0                # the reading stamped t is the value at t - latency [s], >= 0
        dropout: 0.0                # probability that a sample is lost [-], in [0, 1)
        stuck_rate: 0.0             # rate of stuck episodes (the reading freezes) [1/s], >= 0
        stuck_time: 0.5             # length of a stuck episode [s], >= 0
        glitch_rate: 0.0            # rate of glitches inside the limits [1/s], >= 0
        glitch_size: 4.0            # a glitch reads value (1 + glitch_size u), u uniform in +-[0.5, 1] [-], >= 0
        glitch_burst: 1             # samples in a row a glitch lasts, >= 1
      motor_torque:                 # the drive's torque signal [N m]
        noise: 0.0                  # standard deviation of white noise (channel unit), >= 0
        relative_noise: 0.0         # standard deviation of white noise relative to |value| [-], >= 0
        bias: 0.0                   # constant offset (channel unit)
        drift: 0.0                  # standard deviation of the slow drift (channel unit), >= 0
        relative_drift: 0.0         # standard deviation of the slow drift relative to |value| [-], >= 0
        drift_time: 20.0            # correlation time of the drift (Ornstein-Uhlenbeck) [s], > 0
        quantum: 0.0                # quantisation step (0: none; channel unit), >= 0
        latency: 0.0                # the reading stamped t is the value at t - latency [s], >= 0
        dropout: 0.0                # probability that a sample is lost [-], in [0, 1)
        stuck_rate: 0.0             # rate of stuck episodes (the reading freezes) [1/s], >= 0
        stuck_time: 0.5             # length of a stuck episode [s], >= 0
        glitch_rate: 0.0            # rate of glitches inside the limits [1/s], >= 0
        glitch_size: 4.0            # a glitch reads value (1 + glitch_size u), u uniform in +-[0.5, 1] [-], >= 0
        glitch_burst: 1             # samples in a row a glitch lasts, >= 1
      vessel_speed:                 # the vessel speed log [m/s]
        noise: 0.0                  # standard deviation of white noise (channel unit), >= 0
        relative_noise: 0.0         # standard deviation of white noise relative to |value| [-], >= 0
        bias: 0.0                   # constant offset (channel unit)
        drift: 0.0                  # standard deviation of the slow drift (channel unit), >= 0
        relative_drift: 0.0         # standard deviation of the slow drift relative to |value| [-], >= 0
        drift_time: 20.0            # correlation time of the drift (Ornstein-Uhlenbeck) [s], > 0
        quantum: 0.0                # quantisation step (0: none; channel unit), >= 0
        latency: 0.0                # the reading stamped t is the value at t - latency [s], >= 0
        dropout: 0.0                # probability that a sample is lost [-], in [0, 1)
        stuck_rate: 0.0             # rate of stuck episodes (the reading freezes) [1/s], >= 0
        stuck_time: 0.5             # length of a stuck episode [s], >= 0
        glitch_rate: 0.0            # rate of glitches inside the limits [1/s], >= 0
        glitch_size: 4.0            # a glitch reads value (1 + glitch_size u), u uniform in +-[0.5, 1] [-], >= 0
        glitch_burst: 1             # samples in a row a glitch lasts, >= 1
      stamp_jitter: 0.0             # bound of the uniform jitter of the shaft message's stamp [s], >= 0
