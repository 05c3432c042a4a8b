# Walking on rough ground (1/2): the largest single step down and up each foot radius survives,
# starting on its cycle (torso calibrated to xi_c = 16.27), then 30 level steps without a fall.
name: rough-ground-step-height
study: step_height
step_height:
  survive_steps: 30
  tolerance: 2.0e-4        # [m]
  max_height: 0.08         # [m]
sweep:
  radius: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]
