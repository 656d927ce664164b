# 001 section VI-B, Figs. 15-16: the second open-water test. Sinusoidal towing-carriage speed and
# shaft speed of incommensurate periods (20 s and 13 s), so that the advance angle beta sweeps all
# four quadrants; drive speed loop; h/R = 4.
description: "Open water, sinusoidal U (1 m/s, 20 s) and omega (60 rad/s, 13 s), all four quadrants (001 Figs. 15-16)"
duration: 52.0                   # [s]
drive_mode: speed
surge_speed:                     # U [m/s]
  type: sinusoid
  amplitude: 1.0
  frequency: 0.05                # [Hz]
shaft_speed:                     # omega_ref [rad/s]
  type: sinusoid
  amplitude: 60.0
  frequency: 0.076923            # [Hz], period 13 s
  phase: 0.5                     # [rad]
