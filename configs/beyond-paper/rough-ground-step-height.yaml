# Walking on rough ground (1/2): the largest single step down and up each foot radius survives,
# starting on its cycle (torso calibrated to xi_c = 16.27), then 30 level steps without a fall,
# and the step-down limit's sensitivity to where the step's edge is.
name: rough-ground-step-height
study: step_height
step_height:
  survive_steps: 30
  tolerance: 2.0e-4        # [m]
  max_height: 0.08         # [m]
  # where the lower level begins (docs/decisions D223): the limits above put it at th3 = 0
  # (swing_crossing); these find the step-down limit with the edge at the trailing foot's contact
  # and 5 mm / 1 cm beyond the cycle's trailing contact (table step_height_edges)
  edge_sensitivity: [swing_crossing, trailing_contact, 0.005, 0.01]
sweep:
  radius: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]
