# Convergence of MuJoCo's plant to the rigid model (issue 24's acceptance): the paper's gait at
# R = 0.5 on flat ground, the contact stiffened (solref's time constant) and the timestep shrunk
# together, from softer than the default to 10x stiffer. Mean pre-impact xi and step period of a
# nominal run against the rigid simulation's (xi_diff, period_diff). About 4 minutes on 2 cores.
name: soft-contact-convergence
study: soft_contact
robot: {radius: 0.5}
soft_contact:
  steps: 10
  perturb: false
  settings:
    - {timestep: 0.0005, solref: [0.01, 1.0]}
    - {timestep: 0.0002, solref: [0.004, 1.0]}
    - {timestep: 0.0001, solref: [0.002, 1.0]}    # the default
    - {timestep: 0.00005, solref: [0.001, 1.0]}
    - {timestep: 0.00002, solref: [0.0004, 1.0]}
