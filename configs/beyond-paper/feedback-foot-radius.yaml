# Does the foot still matter under feedback? (issue 21): on the same random ground, per foot radius
# and roughness, the fixed path, the re-timed path, deadbeat event feedback on the middle torso angle
# (proprioceptive and with preview of the next step's height) and a library of two gaits switched by
# the Markov chain's optimal policy (proprioceptive and preview). The smallest run that still has
# both roughnesses, three radii and every controller: 187 s wall cold with 2 workers on the shared
# 2-core host at load ~4 (997 s at load ~16), above the one-minute aim (the controlled walks take the
# Python step loop); the meshes are cached after; configs/examples/feedback-foot-radius-large.yaml is the same comparison
# with more radii, walks and mesh nodes, the run to draw conclusions from.
name: feedback-foot-radius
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
  runs: 8
  max_steps: 40
  seed: 2021
  mesh_xi: 3
  mesh_heights: 4
  gsn_steps: 5
sweep:
  radius: [0.0, 0.5, 0.8]
