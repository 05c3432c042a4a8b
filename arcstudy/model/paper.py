"""The paper's numbers that are not a parameter's default, each declared once.

A module of its own, so that the model's hashed sources (``model/params.py``, whose declarations
the derivation depends on) do not change with them.
"""

#: The paper's common cyclic xi, xi_c(th3_f), of Table 2 and Figs 8-12 [(kg m^2/s)^2]: the one home of
#: the number (studies calibrate to it by default; docs/model.md §8).
PAPER_XI_C = 16.27
#: The paper robot's nominal foot radius, at which its reference walking speed is taken [m].
PAPER_SPEED_RADIUS = 0.5
#: ``calibrate_speed: paper``: the paper robot's average speed on its calibrated cycle (Table 1's
#: robot and gait at PAPER_SPEED_RADIUS, xi_c = PAPER_XI_C; D73), resolved by the study that
#: calibrates (``arcstudy.analysis.speed.speed_target``), not when a config is composed.
PAPER_SPEED = "paper"
