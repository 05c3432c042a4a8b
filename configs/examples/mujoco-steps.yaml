# The paper's gait at R = 0.25 on MuJoCo's plant (issue 24), over a 5 mm step up and, two steps
# later, a 5 mm step down: the steps are boxes placed from the rigid simulation's footholds
# (docs/decisions/D152). The simulation table is the rigid study's (xi against the map, per step).
name: mujoco-steps
study: simulation
robot: {radius: 0.25}
simulation:
  engine: mujoco
  steps: 6
  ground: [0.005, 0.0, -0.005]   # landing heights, one per step, relative to the stance ground [m]
  sample_rate: 100               # trajectory samples [Hz]
  mujoco:                        # MuJoCo's plant; these are the defaults
    timestep: 0.0001             # [s]
    solref: [0.002, 1.0]         # contact time constant [s], damping ratio [-]
    control_rate: 1000           # the controller's ticks [Hz]
