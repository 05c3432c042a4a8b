"""The batched stability rows (``studies.stability_batch``) against the per-point route
(``studies.stability.run_point``), which is the study's: the same design and quadrature, summed in
another order, so equal to round-off. Tolerance 1e-9 relative (measured ~1e-13 on the map's
coefficients; xi_c = V / (1 - delta2) amplifies it near delta2 = 1, hence the looser bound there),
and the same status, case and impact case everywhere, on a grid that crosses the stable, unstable,
no-cycle and inadmissible regions of Figs 8-9.
"""

import math

import numpy as np

from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.studies.stability import run_point
from arcstudy.studies.stability_batch import stability_batch


def _points():
    points = []
    for radius in np.linspace(0.0, 1.4, 8):
        for step_angle in np.linspace(0.04, 0.6, 7):
            for torso in (-0.018, 0.2):
                points.append((RobotParams(radius=float(radius)),
                               GaitParams(step_angle=float(step_angle), torso_angle=torso)))
    return points


def _impact_points():
    """Gaits whose impact takes every branch of the no-slip Coulomb impact: both feet held, the
    trailing foot lifting, two consistent pairs, the landing foot bouncing off, no consistent pair
    (steep final slopes of the stance knee, large torso angles)."""
    return [(RobotParams(radius=radius), GaitParams(step_angle=step, torso_angle=torso, final_slopes=(slope, 0.0, 0.0, 0.0)))
            for radius in (0.0, 0.5, 1.2) for step in (0.05, 0.3, 0.7) for torso in (-0.3, 0.0, 0.4)
            for slope in (-2.0, 0.0, 3.0)]


def test_batch_impacts_follow_the_coulomb_impact_at_infinite_friction():
    _, modes = _assert_batch_equals_run_point(_impact_points())
    assert {"stick/stick", "stick/lift", "lift/stick"} <= {m for m, _ in modes}, modes
    assert {("stick/lift", 2), ("stick/stick", 0)} <= modes, modes


def test_batch_rows_equal_the_per_point_rows():
    statuses, _ = _assert_batch_equals_run_point(_points())
    # the grid really crosses several regions
    assert len(statuses) >= 3, statuses


def _assert_batch_equals_run_point(points):
    """Every row of the batch against run_point's; returns the (status, case) and (impact_modes,
    impact_solutions) pairs met."""
    batch = stability_batch(points)
    modes = set()
    statuses = set()
    for (robot, gait), got in zip(points, batch):
        want = run_point(robot, gait)["stability"][0]
        assert set(got) == set(want)  # every column of run_point without the (opt-in) stance limits
        statuses.add((want["status"], want.get("case")))
        modes.add((want["impact_modes"], want["impact_solutions"]))
        for key, value in ((k, want[k]) for k in got):
            if key.startswith("friction_") and want["impact_modes"].startswith("lift"):
                continue  # the landing foot bounces: both impulses are 0 to round-off (1e-16 N s), |Ix|/Iy is 0/0
            if isinstance(value, float) and not (isinstance(value, bool)):
                if math.isnan(value) or math.isinf(value):
                    assert got[key] == value or math.isnan(got[key]) and math.isnan(value), (key, got[key], value)
                    continue
                rtol = 1e-9 if key != "xi_c" else 1e-9 / max(1e-3, abs(1.0 - want["delta2"]))
                # the crest's th3 is an angle on a step of ~0.1-1 rad: near th3 = 0 its error is absolute
                floor = abs(want["th3_i"] - want["th3_f"]) if key == "th3_crest" else 1e-6
                assert abs(got[key] - value) <= rtol * max(abs(value), floor), (key, got[key], value)
            else:
                assert got[key] == value, key
    return statuses, modes


def test_finite_friction_is_refused_not_answered_with_the_no_slip_impact():
    import pytest

    with pytest.raises(ValueError, match="finite friction"):
        stability_batch([(RobotParams(radius=0.5), GaitParams(friction=0.6))])


def test_empty_batch():
    assert stability_batch([]) == []
