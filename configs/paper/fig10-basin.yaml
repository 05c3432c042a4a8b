# Fig 10: basin of attraction (lower edge: the step is completed; upper edge: no lift-off),
# with both sides of each edge re-checked by the full simulation.
name: fig10-basin
study: basin
reproduces: [fig10]
basin:
  calibrate_xi: 16.27
  grid: 40
  check: true
sweep:
  radius: {start: 0.0, stop: 0.8, num: 17}
