# Choosing the foot radius (paper §6.5, issue 11): the best gait per radius for the paper's robot
# on real ground (Coulomb mu = 0.6 at both feet, at impact and along the stance), next to the
# paper's hand-picked path. Each optimum is simulated for 20 steps.
name: radius-choice-paper
study: optimize
optimize:
  objective: positive_work    # sum_j int max(P_j, 0) dt per (M g step length); total_power is the paper's eq. 61
  friction: 0.6              # [-]
  delta2_max: 0.99           # [-]
  min_normal_force: 0.1      # fraction of M g [-]
  clearance: 0.01            # [m]
  xi_c: 16.27                # the paper's cycle [(kg m^2/s)^2]
  starts: 2
  require:                   # robustness as a requirement: per radius, the cheapest gait that walks
    mfpt: [10, 100, 1000]    # at least this many steps on average before a fall [steps]
    height_std: 0.01         # on landing heights of this standard deviation [m]
    runs: 10                 # Monte Carlo walks checking each front point [-]
    max_steps: 300           # each censored there [-]
    max_iterations: 30       # solver iterations per front point [-]
sweep:
  radius: [0.0, 0.25, 0.5, 0.75]   # [m]
