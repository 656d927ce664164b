# Bollard test for `thrust-estimator identify bollard`: the vessel held at zero speed (J = 0), the
# shaft speed stepped ahead through 10, 20, 30, 40 rad/s and astern through -10 .. -40 rad/s (speed
# loop), each level held 4 s (the loop settles in well under 1 s), 0.3 s ramps between levels.
# K_T0 and K_Q0 of each direction follow from the steady levels (M2-M3 at J = 0).
description: "Bollard test: U = 0, omega steps 10..40 rad/s ahead then -10..-40 astern (speed loop), 4 s each"
duration: 32.0
drive_mode: speed
surge_speed: {type: constant, value: 0.0}  # U [m/s]
shaft_speed:                     # omega_ref [rad/s]
  type: piecewise_linear
  times: [0.0, 4.0, 4.3, 8.0, 8.3, 12.0, 12.3, 16.0, 16.3, 20.0, 20.3, 24.0, 24.3, 28.0, 28.3, 32.0]
  values: [10.0, 10.0, 20.0, 20.0, 30.0, 30.0, 40.0, 40.0, -10.0, -10.0, -20.0, -20.0, -30.0, -30.0, -40.0, -40.0]
