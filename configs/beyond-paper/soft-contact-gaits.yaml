# The paper's gaits on a soft-contact engine (issue 24): each calibrated gait (xi_c = 16.27) runs on
# MuJoCo's plant of the exported robot (arcstudy export) with the tool's own controller at 1 kHz,
# next to the rigid simulation and the analytic map: pre-impact xi, period, speed, and delta2 from
# the decay of a 10 % perturbation. MuJoCo's default settings here (simulation.mujoco in
# docs/config.md); configs/studies/soft-contact-*.yaml hold the convergence and sensitivity runs.
name: soft-contact-gaits
study: soft_contact
soft_contact:
  steps: 6                   # per run, nominal and perturbed [-]
  perturbation: 0.1          # the perturbed run starts from 1.1 xi_c [-]
sweep:
  radius: [0.0, 0.25, 0.5, 0.75]   # [m]
