# The first open-water test (001 Figs. 13-14) with a speed log that lies: it reads 0.2 m/s high,
# with noise of 0.05 m/s, a slow drift of 0.1 m/s (correlation 20 s), 0.2 s of latency and 5 % of
# its samples lost. The torque-based 001 scheme does not use it; the C_T baseline and the speed aid
# do (the aid's consistency weight, docs/MODEL.md S7-S9, should let it lose weight).
description: "Open-water trapezoid (001 Figs. 13-14), the speed log biased by +0.2 m/s, drifting, late and lossy"
duration: 48.0                   # [s]
drive_mode: speed
surge_speed:                     # towing carriage U [m/s]
  type: trapezoid
  low: -1.0
  high: 1.0
  rise: 4.0
  hold: 8.0
  fall: 4.0
  period: 24.0
  delay: 2.0
shaft_speed:                     # omega_ref [rad/s]
  type: trapezoid
  low: -60.0
  high: 60.0
  rise: 2.0
  hold: 5.0
  fall: 2.0
  period: 16.0
  delay: 0.0
plant_overrides:
  sensors:
    vessel_speed:
      bias: 0.2                  # [m/s]
      noise: 0.05                # [m/s]
      drift: 0.1                 # [m/s]
      drift_time: 20.0           # [s]
      latency: 0.2               # [s]
      dropout: 0.05              # [-]
