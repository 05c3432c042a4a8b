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


def test_batch_rows_equal_the_per_point_rows():
    points = _points()
    batch = stability_batch(points)
    statuses = set()
    for (robot, gait), got in zip(points, batch):
        want = run_point(robot, gait)["stability"][0]
        assert set(got) <= set(want)  # the wave-1 columns; the stance limits are run_point's only
        statuses.add((want["status"], want.get("case")))
        for key, value in ((k, want[k]) for k in got):
            if isinstance(value, float) and not (isinstance(value, bool)):
                if math.isnan(value):
                    assert math.isnan(got[key]), key
                    continue
                rtol = 1e-9 if key != "xi_c" else 1e-9 / max(1e-3, abs(1.0 - want["delta2"]))
                assert abs(got[key] - value) <= rtol * max(abs(value), 1e-6), (key, got[key], value)
            else:
                assert got[key] == value, key
    # the grid really crosses several regions
    assert len(statuses) >= 3, statuses


def test_finite_friction_is_refused_not_answered_with_the_no_slip_impact():
    import pytest

    with pytest.raises(ValueError, match="finite friction"):
        stability_batch([(RobotParams(radius=0.5), GaitParams(friction=0.6))])


def test_empty_batch():
    assert stability_batch([]) == []
