# Walking on rough ground (2/2): steps to a fall on random ground, Monte Carlo against the Markov
# chain of the meshed step map, per foot radius and roughness (standard deviation of the landing
# heights). Sized for ~90 s of `make report` on 2 cores; scale up by raising runs, max_steps,
# mesh_xi and mesh_heights (the mesh is cached: changing runs, seed or max_steps reuses it).
name: rough-ground-terrain
study: terrain
terrain:
  height_std: [0.0, 0.008, 0.010, 0.012]   # [m]
  distribution: normal
  runs: 50
  max_steps: 200
  seed: 2009
  mesh_xi: 13
  mesh_heights: 9
sweep:
  radius: [0.0, 0.2, 0.5, 0.8]
