# A thruster test stand with a poor torque signal: the carriage at rest (U = 0, the speed log says
# so truly), omega stepped and reversed through zero by the drive's speed loop, and a motor-torque
# reading with white noise of 15 % and a slow drift of 30 % of its value (correlation 10 s) plus a
# bias of 0.1 N m, while the shaft speed is clean.
description: "Test stand, U = 0, omega steps and reversals, torque signal noisy (15 %) and drifting (30 %)"
duration: 40.0                   # [s]
drive_mode: speed
surge_speed: 0.0
shaft_speed:                     # omega_ref [rad/s]
  type: trapezoid
  low: -60.0
  high: 60.0
  rise: 1.0
  hold: 4.0
  fall: 1.0
  period: 10.0
  delay: 0.0
plant_overrides:
  sensors:
    motor_torque:
      relative_noise: 0.15       # [-]
      relative_drift: 0.3        # [-]
      drift_time: 10.0           # [s]
      bias: 0.1                  # [N m]
