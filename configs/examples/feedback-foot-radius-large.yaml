# The large run of configs/beyond-paper/feedback-foot-radius.yaml (hours on 2 cores): does the foot
# still matter under feedback? (issue 21) On the same random ground, per foot radius and roughness,
# the fixed path, the re-timed path, deadbeat event feedback on the middle torso angle
# (proprioceptive and with preview of the next step's height) and a library of two gaits on their
# designed paths switched by the Markov chain's optimal policy (proprioceptive and preview), with
# six radii, 100 walks of up to 300 steps and a 9 x 7 mesh.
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
