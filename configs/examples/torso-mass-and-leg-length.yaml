# Does the stability edge stay at R = leg length for another robot? Sweep the torso mass and the
# leg length with dotted and bare keys; the edge should move with leg_length, not with the mass.
study: stability
robot:
  torso: {mass: 25.0}
sweep:
  leg_length: [0.7, 0.8, 0.9]                 # [m]
  torso.mass: [10.0, 25.0]                    # [kg]
  radius: {start: 0.0, stop: 1.2, num: 25}    # [m]
