# Fig 12: actuator work per cyclic step (absolute = "consumed", and net) and cost of transport.
name: fig12-energy
study: energy
reproduces: [fig12]
energy:
  calibrate_xi: 16.27
sweep:
  radius: {start: 0.0, stop: 1.0, num: 21}
