# Figs 3 and 4: one step drawn to scale for four foot radii, and the time responses of the cycle
# at R = 0.5. Torso angle calibrated so that every cycle has xi_c = 16.27 (Table 2).
name: fig03-04-simulation
study: simulation
reproduces: [fig03, fig04]
gait:
  step_angle: 0.24
simulation:
  calibrate_xi: 16.27
  steps: 3
  sample_rate: 200
sweep:
  radius: [0.0, 0.2, 0.5, 0.7]
