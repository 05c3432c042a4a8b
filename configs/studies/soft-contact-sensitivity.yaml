# Sensitivity of the paper's gait on MuJoCo's plant (issue 24) at R = 0.5: contact stiffness
# (solref's time constant) at a fixed timestep, damping ratio, timestep at a fixed contact, and
# the impedance d0; each against the default (setting 0). Cycle, period, speed and delta2.
name: soft-contact-sensitivity
study: soft_contact
robot: {radius: 0.5}
soft_contact:
  steps: 8
  settings:
    - {}                                          # the default: timestep 1e-4 s, solref [0.002, 1]
    - {solref: [0.001, 1.0]}                      # stiffer
    - {solref: [0.005, 1.0]}                      # softer
    - {solref: [0.01, 1.0]}                       # much softer
    - {solref: [0.002, 0.5]}                      # under-damped
    - {solref: [0.002, 2.0]}                      # over-damped
    - {timestep: 0.00005}                         # finer step, same contact
    - {timestep: 0.0005, solref: [0.002, 1.0]}    # coarser step, same contact
    - {solimp: [0.99, 0.999, 0.001, 0.5, 2.0]}    # harder impedance
