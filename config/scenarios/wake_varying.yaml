# A wake that varies in time (beyond the 001 rig): the open-water trapezoid of 001 Figs. 13-14 behind
# a hull whose wake fraction breathes, w(t) = w + 0.1 sin(2 pi t / 15 s) with w = 0.2 for U >= 0
# and 0.1 for U < 0 (clamped to [0, 0.95]). An estimator told a constant wake (the C_T baseline's
# baseline.wake_fraction, e.g. the 001 rig's 0) is wrong by up to 0.3.
description: "Open-water trapezoid (001 Figs. 13-14) behind a time-varying wake, w = 0.2 (U >= 0) / 0.1 (U < 0) + 0.1 sin(2 pi t / 15 s)"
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
  inflow:
    wake_forward: 0.2
    wake_reverse: 0.1
    wake_variation:              # dw(t) [-]
      type: sinusoid
      amplitude: 0.1
      frequency: 0.0666667       # [Hz], period 15 s
