# Walking on rough ground, pushed: steps to a fall when a horizontal impulse at the hip (normal,
# standard deviation push_std, drawn per step) acts at the start of each step, on mildly rough
# ground, Monte Carlo against the Markov chain over (xi, h, push) (a Gauss-Hermite mixture of the
# step map meshed at push_nodes pushes). Sized for ~1-2 min of `make report` on 2 cores; the
# plant's and sensors' errors and saturated torques are in configs/studies/rough-ground-plant-errors.yaml.
name: rough-ground-disturbances
study: terrain
terrain:
  height_std: 0.004                 # [m]
  push_std: [0.0, 0.3, 0.6, 0.9]    # [N s]
  push_nodes: 3
  runs: 40
  max_steps: 150
  seed: 2022
  mesh_xi: 9
  mesh_heights: 5
sweep:
  radius: [0.0, 0.5, 0.8]
