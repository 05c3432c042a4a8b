# An optimised gait on MuJoCo's plant (issue 24): the cost-of-transport optimum of
# configs/beyond-paper/radius-choice-paper.yaml (mu = 0.6 at both feet) at point K (0..3: R = 0, 0.25,
# 0.5, 0.75), with gait.friction 0.6 in both the rigid simulation and MuJoCo. Needs that sweep's
# output first (make report writes it to out/report/); another point: --set gait.path.point=K.
name: soft-contact-optimized
study: soft_contact
gait:
  path: {from: ../../out/report/radius-choice-paper/optimize.parquet, point: 2}
  friction: 0.6              # Coulomb coefficient at the feet, both engines [-]
soft_contact:
  steps: 6
