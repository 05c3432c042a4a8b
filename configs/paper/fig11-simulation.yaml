# Fig 11: 100 steps from a start 30 % above the cycle's xi, for R = 0 and 0.5 (converging),
# 0.8 (= leg length: neutral) and 1.3 (beyond it: diverging).
name: fig11-simulation
study: simulation
reproduces: [fig11]
simulation:
  calibrate_xi: 16.27
  steps: 100
  xi_scale: 1.3
  sample_rate: 25
sweep:
  radius: [0.0, 0.5, 0.8, 1.3]
