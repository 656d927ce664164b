# Open-water test for identifying K_T(J) and K_Q(J) tables (001 section IV-B.2, Figs. 6-7): a
# staircase of towing-carriage speeds at constant shaft speed, omega = +30 rad/s (J from -1.5 to 1.1)
# then omega = -30 rad/s (J from -1.5 to 0.9); each level held 3 s (the speed loop settles in
# well under 1 s), 0.5 s ramps between levels. Average the truth over the last second of each level.
description: "Open-water test: staircase of U at omega = +30 then -30 rad/s (speed loop), J over [-1.5, 1.1] and [-1.5, 0.9]"
duration: 80.0
drive_mode: speed
surge_speed:                     # U [m/s]: J = 2 pi U / (omega D)
  type: piecewise_linear
  times: [0.0, 3.0, 3.5, 6.5, 7.0, 10.0, 10.5, 13.5, 14.0, 17.0, 17.5, 20.5, 21.0, 24.0, 24.5, 27.5, 28.0, 31.0, 31.5, 34.5, 35.0, 38.0, 38.5, 41.5, 42.0, 45.0, 45.5, 48.5, 49.0, 52.0, 52.5, 55.5, 56.0, 59.0, 59.5, 62.5, 63.0, 66.0, 66.5, 69.5, 70.0, 73.0, 73.5, 76.5, 77.0, 80.0]
  values: [-1.7905, -1.7905, -1.4324, -1.4324, -1.0743, -1.0743, -0.7162, -0.7162, -0.3581, -0.3581, 0.0000, 0.0000, 0.2387, 0.2387, 0.4775, 0.4775, 0.7162, 0.7162, 0.9549, 0.9549, 1.1937, 1.1937, 1.3130, 1.3130, 1.7905, 1.7905, 1.4324, 1.4324, 1.0743, 1.0743, 0.7162, 0.7162, 0.3581, 0.3581, 0.0000, 0.0000, -0.2387, -0.2387, -0.4775, -0.4775, -0.7162, -0.7162, -0.9549, -0.9549, -1.0743, -1.0743]
shaft_speed:                     # omega_ref [rad/s]
  type: piecewise_linear
  times: [0.0, 41.5, 42.0]
  values: [30.0, 30.0, -30.0]
