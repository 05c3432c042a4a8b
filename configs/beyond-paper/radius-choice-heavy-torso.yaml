# Choosing the foot radius for robots/heavy-torso.yaml (a 22 kg torso, 0.9 m legs) on real ground,
# mu = 0.6. The paper's path is calibrated to the same xi_c.
name: radius-choice-heavy-torso
study: optimize
robot:
  from: ../../robots/heavy-torso.yaml   # the same robot `make report ROBOT=robots/heavy-torso.yaml` runs
optimize:
  objective: positive_work    # sum_j int max(P_j, 0) dt per (M g step length); total_power is the paper's eq. 61
  friction: 0.6              # [-]
  delta2_max: 0.99           # [-]
  min_normal_force: 0.1      # fraction of M g [-]
  clearance: 0.01            # [m]
  xi_c: 50.0                 # heavier robot, larger xi: at 16.27 the paper's path does not complete
                             # its step for R <= 0.25 (xi_min 37 and 24) [(kg m^2/s)^2]
  starts: 1
  require:                   # robustness as a requirement: per radius, the cheapest gait that walks
    mfpt: [10, 100, 1000]    # at least this many steps on average before a fall [steps]
    height_std: 0.01         # on landing heights of this standard deviation [m]
    runs: 10                 # Monte Carlo walks checking each front point [-]
    max_steps: 300           # each censored there [-]
    max_iterations: 30       # solver iterations per front point [-]
sweep:
  radius: [0.0, 0.25, 0.5, 0.75]   # [m]
