# Figs 5 and 6: CoM path over a step and the CoM velocity just before and after the impact.
name: fig05-06-com
study: com
reproduces: [fig05, fig06]
com:
  calibrate_xi: 16.27
  xi: 16.27
sweep:
  radius: {start: 0.0, stop: 1.0, num: 11}
