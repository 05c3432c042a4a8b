# Passive walking side by side (paper §6.2-6.3): the Goswami et al. (1998) compass gait with
# circular-arc feet (l = 1 m, hip 10 kg, legs 5 kg at 0.5 m from the hip) on two slopes; speed
# and totter modes and the basin against R/l. The report draws it beside the controlled biped's
# delta^2 (fig08-stability) and basin (fig10-basin) on the same R/l axis.
name: passive-walking
study: passive
passive:
  basin: true
  basin_steps: 50
sweep:
  slope: [0.01, 0.002]                       # slope angle [rad]
  radius: {start: 0.0, stop: 0.95, num: 20}  # foot radius R [m] (l = 1 m): R/l = 0, 0.05, ..., 0.95
