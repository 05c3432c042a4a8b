# Floquet multipliers of the full-order closed loop at the cycle, against the analytic delta2.
name: floquet-multipliers
study: floquet
floquet:
  calibrate_xi: 16.27
sweep:
  radius: [0.0, 0.5, 0.8]
