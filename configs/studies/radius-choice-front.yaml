# The foot-radius decision of configs/beyond-paper/radius-choice-paper.yaml on a finer front: six required
# MFPTs and two roughnesses' worth of Monte Carlo per point. Not run by `make report` (several
# minutes on 2 cores):
#   arcstudy sweep configs/studies/radius-choice-front.yaml --out out/studies
name: radius-choice-front
study: optimize
optimize:
  objective: positive_work   # sum_j int max(P_j, 0) dt per (M g step length) [-]
  friction: 0.6              # [-]
  delta2_max: 0.99           # [-]
  min_normal_force: 0.1      # fraction of M g [-]
  clearance: 0.01            # [m]
  xi_c: 16.27                # [(kg m^2/s)^2]
  starts: 2
  require:
    mfpt: [10, 30, 100, 300, 1000, 3000]   # [steps]
    height_std: 0.01         # [m]
    runs: 40                 # [-]
    max_steps: 1000          # [-]
    max_iterations: 60       # [-]
sweep:
  radius: [0.0, 0.25, 0.5, 0.75]   # [m]
