# 001 section VI-D, Fig. 18: the carriage at rest (U = 0), omega held at 38 rad/s by the drive's
# speed loop, regular waves of 0.05 m at 0.69 Hz (periodic axial inflow), and a slow vertical motion
# of the propeller that brings it close to the surface (h/R down to about 0.95), where it ventilates:
# thrust and torque drop sharply and recover more slowly.
description: "Waves 0.05 m at 0.69 Hz, U = 0, omega = 38 rad/s (speed loop), vertical motion down to h/R ~ 0.95: ventilation (001 Fig. 18)"
duration: 40.0
drive_mode: speed
surge_speed: 0.0
shaft_speed: 38.0
plant_overrides:
  inflow:
    propeller_depth: 0.25        # mean shaft depth [m]: h/R = 2 without motion
losses:
  waves:
    enabled: true
    amplitude: 0.05              # [m]
    frequency: 0.69              # [Hz]
    motion_amplitude: 0.08       # vertical motion of the propeller [m]
    motion_frequency: 0.1        # [Hz]
  ventilation:
    enabled: true
