# Every key of a stability config, at its default (see docs/config.md for types, ranges, units).
# Run:  arcstudy sweep configs/examples/stability-full.yaml --out out/examples
study: stability
reproduces: []                 # the paper figures it reproduces, e.g. [fig08] (the report draws those)
robot:
  radius: 0.5                  # foot radius R [m], >= 0
  leg_length: 0.8              # leg length at impact [m]
  gravity: 9.81                # [m s^-2]
  torso: {mass: 15.0, inertia: 0.3, com: 0.1}     # [kg], [kg m^2], hip -> CoM [m]
  thigh: {mass: 1.0, inertia: 0.01, com: 0.2}
  shank: {mass: 1.0, inertia: 0.05, com: 0.4}
gait:
  step_angle: 0.24             # angle between the legs at impact [rad], > 0
  torso_angle: -0.018          # absolute torso angle at impact [rad]
  final_slopes: [-1.959028, -1.024e-5, 0.2013856, -0.476356]
  stance_extension: 0.01       # [m]
  swing_retraction: 0.02       # [m]
  torso_mid_ratio: 1.1         # [-]
  friction: null               # Coulomb coefficient [-]; null = no limit (the need is reported)
run:
  workers: 2                   # --workers overrides
sweep:
  radius: {start: 0.0, stop: 1.0, num: 21}
  step_angle: [0.04, 0.12, 0.24, 0.40]
