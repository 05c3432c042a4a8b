# The same, under the paper's own assumptions: no friction limit, and limits the paper's path meets
# (clearance 2 mm: its swing foot clears the ground by ~2.6 mm; delta2 <= 0.999: it reaches 0.991
# at R = 0.75), so the paper's path is a feasible start and the optimum can only be cheaper.
name: radius-choice-paper-noslip
study: optimize
optimize:
  objective: total_power      # the paper's measure, eq. 61: int |sum_j P_j| dt
  friction: null             # no limit [-]
  delta2_max: 0.999          # [-]
  min_normal_force: 0.1      # fraction of M g [-]
  clearance: 0.002           # [m]
  xi_c: 16.27                # [(kg m^2/s)^2]
  starts: 1                  # the paper's path is a feasible start here
  mfpt:                      # each optimum's and the paper path's MFPT on random ground [m]
    height_std: 0.01
sweep:
  radius: [0.0, 0.25, 0.5, 0.75]   # [m]
