"""The batched stability rows (``studies.stability.batch``) against the per-point route
(``studies.stability.point.run_point``), which is the study's: the same design and quadrature, summed in
another order, so equal to round-off. Tolerance 1e-9 relative (measured ~1e-13 on the map's
coefficients; xi_c = V / (1 - delta2) amplifies it near delta2 = 1, hence the looser bound there),
and the same status, case and impact case everywhere, on a grid that crosses the stable, unstable,
no-cycle and inadmissible regions of Figs 8-9.

The impact's ratios (``friction_*``, ``stance_impulse_share``) are compared at the scale of the
impulses they are made of, not as ratios: |Ix|/Iy with a small Iy amplifies the impulses' round-off
(1e-9 relative on the largest impulse is ~1e-7 on a ratio of 49, which one x86-64 CPU reached and
another did not), so each ratio's tolerance is the 1e-9 x max|I| error of its impulses carried
through the ratio.
"""

import math

import numpy as np

from arcstudy.control.reference import design_reference
from arcstudy.model.biped import Biped
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.studies.stability.point import run_point
from arcstudy.studies.stability.batch import stability_batch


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
    points = _impact_points()
    _, modes, compared = _assert_batch_equals_run_point(points)
    assert {"stick/stick", "stick/lift", "lift/stick"} <= {m for m, _ in modes}, modes
    assert {("stick/lift", 2), ("stick/stick", 0)} <= modes, modes
    # the ratios were compared, not waved through as undetermined
    assert min(compared.values()) >= len(points) // 3, compared


def test_batch_rows_equal_the_per_point_rows():
    statuses, _, _ = _assert_batch_equals_run_point(_points())
    # the grid really crosses several regions
    assert len(statuses) >= 3, statuses


def _assert_batch_equals_run_point(points):
    """Every row of the batch against run_point's; returns the (status, case) and (impact_modes,
    impact_solutions) pairs met, and per impulse ratio the number of rows that compared it."""
    batch = stability_batch(points)
    modes = set()
    statuses = set()
    compared = {}  # ratio column -> how many rows compared it with a finite tolerance
    for (robot, gait), got in zip(points, batch):
        want = run_point(robot, gait)["stability"][0]
        assert set(got) == set(want)  # every column of run_point without the (opt-in) stance limits
        statuses.add((want["status"], want.get("case")))
        modes.add((want["impact_modes"], want["impact_solutions"]))
        ratio_tolerance = _ratio_tolerances(design_reference(Biped(robot), gait).impact.impulses)
        for key, value in ((k, want[k]) for k in got):
            if key.startswith("friction_") and want["impact_modes"].startswith("lift"):
                continue  # the landing foot bounces: both impulses are 0 to round-off (1e-16 N s), |Ix|/Iy is 0/0
            if isinstance(value, float) and not (isinstance(value, bool)):
                if math.isnan(value) or math.isinf(value):
                    assert got[key] == value or math.isnan(got[key]) and math.isnan(value), (key, got[key], value)
                    continue
                if key in ratio_tolerance:
                    assert abs(got[key] - value) <= ratio_tolerance[key], (key, got[key], value, ratio_tolerance[key])
                    compared[key] = compared.get(key, 0) + math.isfinite(ratio_tolerance[key])
                    continue
                rtol = 1e-9 if key != "xi_c" else 1e-9 / max(1e-3, abs(1.0 - want["delta2"]))
                # the crest's th3 is an angle on a step of ~0.1-1 rad: near th3 = 0 its error is absolute
                floor = abs(want["th3_i"] - want["th3_f"]) if key == "th3_crest" else 1e-6
                assert abs(got[key] - value) <= rtol * max(abs(value), floor), (key, got[key], value)
            else:
                assert got[key] == value, key
    return statuses, modes, compared


def _ratio_tolerances(impulses, rtol=1e-9):
    """How far each impulse ratio of a row may move when every impulse component moves by
    eps = rtol x max|I| (the impulse scale) [-]: |Ix|/Iy by eps (1 + |Ix|/Iy) / (Iy - eps), and the
    stance share Iy1 / (Iy1 + Iy2) by 2 eps / (|Iy1 + Iy2| - 2 eps). A foot released by the impact
    has no impulse and does not count in ``friction_required``; inf where a denominator is within
    round-off of 0 (the ratio is undetermined there)."""
    eps = rtol * float(np.max(np.abs(impulses)))

    def of_foot(ix, iy):
        return eps * (1.0 + abs(ix) / iy) / (iy - eps) if iy > 2.0 * eps else math.inf

    (ix1, iy1), (ix2, iy2) = impulses
    trailing, landing = of_foot(ix1, iy1), of_foot(ix2, iy2)
    held = [tol for tol, foot in ((trailing, impulses[0]), (landing, impulses[1])) if np.any(foot != 0.0)]
    total = abs(iy1 + iy2)
    return {"friction_trailing": trailing, "friction_landing": landing,
            "friction_required": max(held, default=0.0),
            "stance_impulse_share": 2.0 * eps / (total - 2.0 * eps) if total > 4.0 * eps else math.inf}


def test_finite_friction_is_refused_not_answered_with_the_no_slip_impact():
    import pytest

    with pytest.raises(ValueError, match="finite friction"):
        stability_batch([(RobotParams(radius=0.5), GaitParams(friction=0.6))])


def test_empty_batch():
    assert stability_batch([]) == []
