# Fig 7: delta_ss, V, I_sigma and xi over the step of the cycle, for several foot radii.
name: fig07-profile
study: profile
reproduces: [fig07]
profile:
  calibrate_xi: 16.27
  points: 81
sweep:
  radius: [0.0, 0.2, 0.4, 0.6, 0.8]
