# Paper Fig. 9: V and delta^2 - 1 against the foot radius R at step angle 0.24: stable below the
# leg length at impact (0.8 m), neutral at it, unstable (or no cycle) above; R runs to 1.4 m so
# that side is visible.
name: fig09-stability
study: stability
reproduces: [fig09]
gait:
  step_angle: 0.24             # angle between the legs at impact [rad]
  torso_angle: -0.018          # absolute torso angle at impact [rad]
sweep:
  radius: {start: 0.0, stop: 1.4, num: 71}    # foot radius R [m]
