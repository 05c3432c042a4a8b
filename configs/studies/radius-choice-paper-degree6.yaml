# The foot-radius choice of configs/beyond-paper/radius-choice-paper.yaml with a path of degree 6: two
# extra terms per output that keep the impact and mid-step conditions (docs/decisions.md D100-D104),
# free with the paper's five groups. Not run by `make report` (74 s for the 4 radii on one core):
#   arcstudy sweep configs/studies/radius-choice-paper-degree6.yaml --out out/studies
name: radius-choice-paper-degree6
study: optimize
optimize:
  free: [final_slopes, stance_extension, swing_retraction, torso_mid_ratio, torso_angle, extra_coefficients]
  degree: 6                  # [-]
  objective: positive_work    # sum_j int max(P_j, 0) dt per (M g step length); total_power is the paper's eq. 61
  friction: 0.6              # [-]
  delta2_max: 0.99           # [-]
  min_normal_force: 0.1      # fraction of M g [-]
  clearance: 0.01            # [m]
  xi_c: 16.27                # the paper's cycle [(kg m^2/s)^2]
  starts: 2
  max_iterations: 400        # degree 6 needs ~130 SLSQP iterations (D104)
sweep:
  radius: [0.0, 0.25, 0.5, 0.75]   # [m]
