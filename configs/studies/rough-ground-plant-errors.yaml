# Walking on rough ground with a plant that is not the controller's model: the plant's torso,
# thigh and shank masses (and inertias) drawn per walk (relative standard deviation mass_std), the
# measured th3 and rates offset per step (sensor_std), and the actuators saturated (torque_limit:
# knees [N], hips [N m]; the paper's gait at R = 0.5 peaks at ~375 N and ~17 N m). The Markov chain
# cannot hold the per-walk plant or the per-step offsets: its columns are null and markov_note says
# why. Monte Carlo only; the controller's own model beside the plant costs about twice the tracked
# loop: ~3-5 min on a loaded 2-core machine (53-97 s per radius). Scale up with runs and max_steps.
name: rough-ground-plant-errors
study: terrain
terrain:
  height_std: 0.004                 # [m]
  mass_std: 0.05                    # [-]
  sensor_std: 0.002                 # [rad, m/s, rad/s]
  torque_limit: [300.0, 15.0]       # [N, N m]
  runs: 40
  max_steps: 150
  seed: 2022
sweep:
  radius: [0.0, 0.5, 0.8]
