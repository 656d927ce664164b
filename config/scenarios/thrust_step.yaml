# The case study of Fossen & Blanke (000 section VIII, Figs. 5-9): a free-running UUV driven by one
# propeller (the default B4-70, D = 0.25 m), torque-controlled motor, a thrust demand stepped up and
# later down, and measurement noise of 0.1 m/s on U and 0.1 rps (0.628 rad/s) on n.
# The UUV (000 eq. 31-34): a slender body 2.4 m long, 0.4 m in diameter, m = 200 kg;
#   X_udot = -0.05 m = -10 kg; X_u = -(m - X_udot) / T_surge = -21 kg/s with T_surge = 10 s;
#   X_|u|u = -rho C_d A / 2 = -12.6 kg/m with C_d = 0.2, A = pi 0.2^2 = 0.126 m^2;
#   thrust deduction t = 0.1, wake fraction w = 0.2 (000: t and w typically 0.05-0.2 and 0.1-0.4);
#   axial flow (M15, corrected): m_f = rho A_p L gamma = 6 kg (A_p = 0.049 m^2, L = 0.25 m, gamma = 0.5),
#   d_f0 = m_f / 0.5 s = 12 kg/s, d_f = 2 rho A_p = 98.2 kg/m (momentum theory).
# Steady operating points: T_d = 20 N -> U = 0.62 m/s, n = 4.3 rps, J = 0.42; 60 N -> U = 1.40 m/s,
# n = 8.1 rps, J = 0.56; 30 N -> U = 0.86 m/s, n = 5.4 rps. The controller's model of this vehicle is
# in config/controller.yaml. The thrust set-point needs a controller (`simulate --controller MODE`).
description: "000 case study: free-running UUV, torque-controlled motor, thrust demand 20 -> 60 -> 30 N, noise 0.1 m/s on U and 0.1 rps on n"
duration: 120.0
free_running: true
drive_mode: torque
initial_shaft_speed: 0.0
initial_surge_speed: 0.0
thrust_setpoint:                 # T_d [N]
  type: steps
  times: [0.0, 40.0, 80.0]
  values: [20.0, 60.0, 30.0]
noise:
  enabled: true
  omega_std: 0.628               # [rad/s] = 0.1 rps
  surge_speed_std: 0.1           # [m/s]
  motor_torque_std: 0.02         # [N m]
plant_overrides:
  vessel:
    mode: free_running
    mass: 200.0
    added_mass: -10.0
    linear_damping: -21.0
    quadratic_damping: -12.6
    thrust_deduction: 0.1
  inflow:
    wake_forward: 0.2
    wake_reverse: 0.2
    axial_flow:
      enabled: true
      mass: 6.0
      linear_damping: 12.0
      quadratic_damping: 98.2
