# The large run of configs/beyond-paper/feedback-foot-radius.yaml (hours on 2 cores).
# Does the foot still matter under feedback? (issue 21): on the same random ground, per foot radius
# and roughness, the fixed path, the re-timed path, deadbeat event feedback on the middle torso angle
# (proprioceptive and with preview of the next step's height) and a library of two gaits switched by
# the Markov chain's optimal policy (proprioceptive and preview). Sized for `make report` (a few
# minutes cold on 2 cores, the meshes cached after); configs/examples/feedback-foot-radius-large.yaml
# is the same comparison with more radii, walks and mesh nodes.
name: feedback-foot-radius-large
study: terrain
control:
  - {phase: fixed}
  - {phase: renormalised}
  - {phase: renormalised, event: {parameter: torso_mid, law: deadbeat}}
  - {phase: renormalised, event: {parameter: torso_mid, law: deadbeat, preview: true}}
  - {phase: fixed, library: [{swing_retraction: 0.04}], information: proprioceptive}
  - {phase: fixed, library: [{swing_retraction: 0.04}], information: preview}
terrain:
  height_std: [0.010, 0.015]   # [m]
  runs: 100
  max_steps: 300
  seed: 2021
  mesh_xi: 9
  mesh_heights: 7
  gsn_steps: 20
sweep:
  radius: [0.0, 0.2, 0.4, 0.5, 0.6, 0.8]
