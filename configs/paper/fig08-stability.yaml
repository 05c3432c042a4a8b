# Paper Fig. 8: delta_ss, delta_sigma, delta^2 (and V) against the foot radius R, one curve per
# step angle. Gait and robot are the paper's (docs/model.md §1, §4); torso angle of Table 2 at R = 0.5.
name: fig08-stability
study: stability
reproduces: [fig08]
gait:
  torso_angle: -0.018          # absolute torso angle at impact [rad]
sweep:
  step_angle: [0.04, 0.12, 0.24, 0.40]        # angle between the legs at impact [rad]
  radius: {start: 0.0, stop: 1.0, num: 51}    # foot radius R [m]
