# Table 2: the torso angle at impact that gives every cycle xi_c = 16.27.
name: table02-calibration
study: calibration
reproduces: [table02]
calibration:
  xi_c: 16.27
sweep:
  radius: {start: 0.0, stop: 0.8, num: 9}
