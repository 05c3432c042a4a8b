"""Calibration to a walking speed: the analytic speed of the cycle against the full simulation."""

from __future__ import annotations

import numpy as np
import pytest
from test_model import OTHER_ROBOT

from arcstudy.analysis.calibration import CalibrationError
from arcstudy.analysis.limits import cycle_energy
from arcstudy.analysis.speed import calibrate_torso_for_speed, cycle_speed, paper_speed, step_duration
from arcstudy.control.tracking import Gains
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.sim.hybrid import cycle_start_state, simulator_class
from arcstudy.studies.common import prepare


@pytest.mark.parametrize("robot, speed", [(RobotParams(radius=0.5), 0.35), (OTHER_ROBOT.replace(radius=0.3), 0.3)],
                         ids=["paper", "heavy-torso"])
def test_calibrated_speed_is_the_simulated_speed(robot, speed):
    """Step length / simulated step time on the cycle = the target, to the integrator's tolerance.

    The simulation integrates the full 10-state closed loop with impacts, an independent route
    to the map's quadrature of I_sigma / sqrt(2 xi); on the cycle the step repeats, so every step
    walks at the cycle's speed. Measured: 4e-14 (paper robot) and 2e-12 (heavy torso) relative;
    1e-9 leaves room for the integrator's tolerance (1e-10) and event location.
    """
    g = prepare(robot, GaitParams(), calibrate_speed=speed)
    assert g.calibrated and np.isclose(cycle_speed(g.biped, g.path, g.map), speed, rtol=1e-9)
    sim = simulator_class("fast")(g.biped, g.path, gains=Gains.critically_damped(50.0), rtol=1e-10, atol=1e-10,
                                  sample_rate=0)
    result = sim.run(*cycle_start_state(g.biped, g.path, g.map.xi_c), 3, record=False)
    assert result.status == "ok", result.reason
    origins = np.array([s.x_origin for s in result.steps])
    durations = np.array([s.duration for s in result.steps])
    lengths = np.diff(origins)
    np.testing.assert_allclose(lengths / durations[:-1], speed, rtol=1e-9)
    np.testing.assert_allclose(durations, step_duration(g.map, g.map.xi_c), rtol=1e-9)


def test_spectral_duration_matches_the_trapezoid_of_the_energy_study():
    """Two quadratures of the same integral (48 Chebyshev nodes vs 4001-point trapezoid): measured
    1e-8 relative, the trapezoid's O(h^2) error; 1e-7 allowed."""
    g = prepare(RobotParams(radius=0.2), GaitParams(), calibrate_xi=16.27)
    energy = cycle_energy(g.biped, g.path, g.map, g.map.xi_c)
    assert step_duration(g.map, g.map.xi_c) == pytest.approx(energy["duration"], rel=1e-7)
    assert step_duration(g.map, 0.5 * g.map.xi_min) == np.inf  # below the basin: the step is not completed


def test_paper_speed_is_the_paper_cycle_and_calibrating_to_it_gives_table2s_angle():
    """At R = 0.5 m, calibrating to the paper robot's own speed recovers its xi_c = 16.27 torso angle."""
    speed = paper_speed()
    by_xi = prepare(RobotParams(radius=0.5), GaitParams(), calibrate_xi=16.27)
    assert speed == pytest.approx(cycle_speed(by_xi.biped, by_xi.path, by_xi.map), rel=1e-12)
    torso = calibrate_torso_for_speed(RobotParams(radius=0.5), GaitParams(), speed)
    assert torso == pytest.approx(by_xi.gait.torso_angle, abs=1e-9)


def test_unreachable_speed_is_a_calibration_error():
    with pytest.raises(CalibrationError, match="m/s"):
        calibrate_torso_for_speed(RobotParams(radius=0.5), GaitParams(), 50.0)
