# Does the foot still matter under feedback? (issue 21): on the same random ground, per foot radius
# and roughness, the fixed path, the re-timed path, deadbeat event feedback on the middle torso angle
# (proprioceptive and with preview of the next step's height) and a library of two gaits on their
# designed paths switched by the Markov chain's optimal policy (proprioceptive and preview). The
# smallest run that still has both roughnesses, three radii and every controller, each MFPT by the
# chain (3 x 3 mesh) and by 6 walks of at most 25 steps: 33 s of CPU cold with 2 workers (111 s wall
# on the shared 2-core host at load ~11, where the previous size took 53 s of CPU and 149 s at load
# ~8; D255); the meshes are cached after. The chain is coarse and the intervals wide:
# configs/examples/feedback-foot-radius-large.yaml is the same comparison with more radii, walks and
# mesh nodes, the run to draw conclusions from.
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
  runs: 6
  max_steps: 25
  seed: 2021
  mesh_xi: 3
  mesh_heights: 3
  gsn_steps: 3
sweep:
  radius: [0.0, 0.5, 0.8]
