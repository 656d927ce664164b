# 001 section VI-C, Fig. 17: a wake screen upstream of the propeller scales the inflow down,
# u_a = (1 - w) U with w = 0.3 for U > 0 and w = 0 for U < 0 (the grid does not affect a reversed
# inflow). Unknown to the estimator. Trapezoidal U and omega as in the open-water test.
description: "Wake screen (w = 0.3 for U > 0, 0 for U < 0), trapezoidal U and omega, drive speed loop (001 Fig. 17)"
duration: 48.0
drive_mode: speed
surge_speed:
  type: trapezoid
  low: -0.8
  high: 1.0
  rise: 4.0
  hold: 8.0
  fall: 4.0
  period: 24.0
  delay: 2.0
shaft_speed:
  type: trapezoid
  low: -50.0
  high: 60.0
  rise: 2.0
  hold: 6.0
  fall: 2.0
  period: 20.0
  delay: 1.0
losses:
  wake_screen:
    enabled: true
    wake_forward: 0.3
    wake_reverse: 0.0
