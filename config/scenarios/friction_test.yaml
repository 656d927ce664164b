# Friction identification runs (001 section IV-A, Fig. 4; MODEL.md M13): torque mode with a rich
# motor-torque excitation (three sinusoids) that sweeps omega over about [-80, 80] rad/s, with a slowly
# varying towing-carriage speed. The propeller torque Q_p is measured on the rig: here the truth topic
# (truth/thrust, torque.x) carries it, so z = Q_m - Q_p = Q_f(omega) + J_m domega/dt identifies M12.
description: "Friction test (M13): torque mode, multi-sine motor torque, omega over about [-80, 80] rad/s, slow U"
duration: 60.0
drive_mode: torque
motor_torque:                    # Q_m command [N m]
  type: sum
  terms:
    - {type: sinusoid, amplitude: 9.0, frequency: 0.05}
    - {type: sinusoid, amplitude: 2.5, frequency: 0.37, phase: 1.0}
    - {type: sinusoid, amplitude: 1.0, frequency: 1.3, phase: 2.0}
surge_speed:                     # U [m/s]
  type: sinusoid
  amplitude: 0.3
  frequency: 0.02
plant_overrides:
  # A finer internal step than the default 5 ms: identification differentiates omega, and at 5 ms the
  # integration error of the stiff Coulomb term (about 0.2 rad/s RMS) spoils kf3/kf4 (and, on the full
  # 60 s, the whole fit). With 1 ms, `identify friction` recovers every parameter within 2 % at 200 Hz.
  max_substep: 0.001
