# 001 section VI-B, Figs. 13-14: the first open-water test. Towing carriage and shaft speed both
# trapezoidal, with different periods so that every combination of signs (all four quadrants) occurs;
# the shaft speed is held by the drive's own speed controller; h/R = 4 (no ventilation).
description: "Open water, trapezoidal U (+-1 m/s) and omega (+-60 rad/s, drive speed loop), all four quadrants (001 Figs. 13-14)"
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
