# The second open-water test (001 Figs. 15-16) read by a glitchy encoder: quantised to 0.01 rad/s,
# white noise 0.05 rad/s, and in-range glitches (the reading x -3 .. x 5) at 0.5 per second in
# bursts of up to three samples, plus 0.5 % of the samples lost. The estimator's dynamic test
# (docs/estimator.md "Samples the dynamics cannot explain") rejects and counts them.
description: "Open water, sinusoidal U and omega (001 Figs. 15-16), a glitchy encoder: glitches 0.5/s in bursts of 3, 0.5 % lost"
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
plant_overrides:
  sensors:
    shaft_speed:
      noise: 0.05                # [rad/s]
      quantum: 0.01              # [rad/s]
      glitch_rate: 0.5           # [1/s]
      glitch_size: 4.0           # [-]
      glitch_burst: 3
      dropout: 0.005             # [-]
