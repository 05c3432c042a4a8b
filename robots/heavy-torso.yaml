# A heavier, taller robot than the paper's: a 22 kg torso carrying its CoM 0.25 m above the hip,
# 0.9 m legs with heavier thighs (2.5 kg) and lighter shanks (0.7 kg). It is the second robot the
# model and map tests check their invariants on, and the one whose stability edge sits 0.079 m
# above the leg length at the smallest step angle (docs/decisions.md, D11).
#
# Use:  make report ROBOT=robots/heavy-torso.yaml      (every paper study for this robot)
#       arcstudy robot robots/heavy-torso.yaml
#
# No calibrate_speed: its studies calibrate the torso angle to the paper robot's average walking
# speed on its calibrated cycle (R = 0.5 m, xi_c = 16.27), so that both robots walk equally fast.
# Add `calibrate_speed: 0.4` (m/s) to choose another speed.

leg_length: 0.9      # hip to leg tip at impact [m]
# radius: not set, the paper's 0.5 m (the studies sweep it anyway)

torso:
  mass: 22.0         # m_T [kg]
  inertia: 0.8       # I_T about its own CoM [kg m^2] (a 22 kg link about 0.66 m tall)
  com: 0.25          # S: hip -> torso CoM, up the torso [m]

thigh:
  mass: 2.5          # m_f [kg]
  inertia: 0.03      # I_f [kg m^2]
  com: 0.15          # f: hip -> thigh CoM, down the leg [m]

shank:
  mass: 0.7          # m_s, shank + foot [kg]
  inertia: 0.02      # I_s [kg m^2]
  com: 0.3           # s: leg tip -> shank CoM, up the leg [m]
