# Inflow dynamics a real propeller sees (beyond the 001 rig): the open-water trapezoid of 001
# Figs. 13-14, but the inflow in the propeller disc lags the quasi-steady (1 - w) U by a first-order
# lag of 0.3 s and carries seeded Ornstein-Uhlenbeck turbulence (0.04 m/s, correlation 0.5 s).
# A speed log (vessel/velocity) still reports the carriage speed U, so (1 - w) U is not the disc
# inflow; truth/inflow reports the disc inflow the map sees. No wake (w = 0).
description: "Open-water trapezoid (001 Figs. 13-14) with the disc inflow lagging (1 - w) U by 0.3 s and OU turbulence of 0.04 m/s (0.5 s)"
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
    disc_lag: 0.3                # [s]
    turbulence:
      enabled: true
      std: 0.04                  # [m/s]
      correlation_time: 0.5      # [s]
