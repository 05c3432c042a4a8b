# Scale (docs/cluster.md): 10^5 Monte Carlo walks, 40 foot radii x 2500 walks of up to 10 steps on
# 12 mm roughness, at the Monte Carlo tolerance (docs/decisions/D231), no Markov chain. About
# 9 x 10^5 simulated steps: ~3-5 CPU-minutes, so that the bench's 1- and 2-worker runs take a few
# minutes together (a scale test: most walks end censored); not run by `make report`. Measured on 1 and 2 dask workers by
# `python -m arcstudy.bench --only cluster`; on a cluster:
#   arcstudy sweep configs/studies/terrain-cluster.yaml --out out/studies --backend dask --scheduler ADDR
name: terrain-cluster
study: terrain
terrain:
  height_std: 0.012        # [m]
  runs: 2500
  max_steps: 10
  markov: false
  mc_rtol: 1.0e-4
  seed: 2026
sweep:
  radius: {start: 0.0, stop: 0.78, num: 40}   # foot radius R [m]
