"""Never a hang: a state that is not finite ends a step, a cycle that cannot walk is a row, a mesh
that cannot be built says why; and the rough-ground studies calibrate as the robot file says.

The case these tests are built on: a robot with 1.0 m legs whose gait calibrated to xi_c = 16.27
has its lower basin edge xi_min above xi_c at R = 0 and 0.2 (it rocks back on its first level
step). The terrain study once meshed that cycle, put a NaN start state into the compiled
integrator, and never returned.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from arcstudy.analysis.speed import cycle_speed, paper_speed, speed_target
from arcstudy.control.tracking import Gains
from arcstudy.declare import as_rows
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.sim.ground import FLAT
from arcstudy.sim.hybrid import Simulator, cycle_start_state
from arcstudy.studies.basin import point as basin
from arcstudy.studies.simulation import point as simulation
from arcstudy.studies.step_height import point as step_height
from arcstudy.studies.terrain import point as terrain
from arcstudy.studies.common import PointFailure, prepare
from arcstudy.studies.basin.options import BasinOptions
from arcstudy.studies.simulation.options import SimulationOptions
from arcstudy.studies.step_height.options import StepHeightOptions
from arcstudy.studies.terrain.options import TerrainOptions
from conftest import REPO_ROOT, subprocess_env

#: The robot of the issue: 1.0 m legs, a 12 kg torso.
LONG_LEGS = RobotParams().replace(leg_length=1.0, torso_mass=12.0, torso_inertia=0.25, torso_com=0.15,
                                  thigh_mass=2.0, thigh_inertia=0.03, thigh_com=0.25,
                                  shank_mass=1.2, shank_inertia=0.06, shank_com=0.45)
LONG_LEGS_FILE = """\
leg_length: 1.0
torso: {mass: 12.0, inertia: 0.25, com: 0.15}
thigh: {mass: 2.0, inertia: 0.03, com: 0.25}
shank: {mass: 1.2, inertia: 0.06, com: 0.45}
"""

#: (engine, run by the reference step loop)
ENGINES = [("fast", False), ("fast", True), ("reference", True)]


@pytest.fixture(scope="module")
def long_legs_at_paper_xi():
    """The long-legged robot at R = 0.2 with the torso calibrated to xi_c = 16.27 (not to a speed)."""
    return prepare(LONG_LEGS.replace(radius=0.2), GaitParams(), calibrate_xi=16.27)


# --- the integrators ---------------------------------------------------------------------------------
@pytest.mark.parametrize(("engine", "reference_loop"), ENGINES)
def test_a_start_state_that_is_not_finite_is_integration_failed_in_both_engines(gaits, engine, reference_loop):
    g = gaits(0.5)
    sim = Simulator(g.biped, g.path, engine=engine, sample_rate=0.0)
    q0, dq0 = cycle_start_state(g.biped, g.path, math.nan)  # sqrt(2 NaN): th3' is NaN
    assert math.isnan(dq0[4])
    result = (sim.reference_run if reference_loop else sim.run)(q0, dq0, 3, record=False)
    assert result.status == "integration_failed"
    assert "not finite" in result.reason and "dth3" in result.reason
    assert [rec.status for rec in result.steps] == ["integration_failed"]
    # the integrators themselves, below the simulator's check: one step, ended at once
    x0 = np.concatenate([q0, dq0])
    outcome, x_end, pieces = sim.integrator.integrate(x0, 0.0, 10.0, FLAT)
    assert outcome == "integration_failed"
    assert len(pieces[-1].t) == 1 and math.isnan(x_end[9])


@pytest.mark.parametrize(("engine", "reference_loop"), ENGINES)
def test_a_closed_loop_that_is_not_finite_ends_the_step_in_both_engines(gaits, engine, reference_loop):
    # A finite start state on the path, but a gain that is NaN: every right-hand side is NaN, so the
    # first step size and every error estimate are too. Neither engine may try again forever.
    g = gaits(0.5)
    gains = Gains(kp=(math.nan, 2500.0, 2500.0, 2500.0), kd=(100.0,) * 4)
    sim = Simulator(g.biped, g.path, gains=gains, engine=engine, sample_rate=0.0)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c, h_error=(0.01, 0.0, 0.0, 0.0))
    result = (sim.reference_run if reference_loop else sim.run)(q0, dq0, 3, record=False)
    assert result.status == "integration_failed", result.reason
    assert len(result.steps) == 1
    assert result.rhs_evaluations < 1000


# --- a cycle that cannot walk ------------------------------------------------------------------------
def test_the_long_legged_robot_at_paper_xi_has_its_basin_edge_above_its_cycle(long_legs_at_paper_xi):
    # the premise of the issue's case (xi_min 20.33 against 16.27 at R = 0.2)
    g = long_legs_at_paper_xi
    assert g.map.xi_c == pytest.approx(16.27, rel=1e-6)
    assert g.map.xi_min > g.map.xi_c


@pytest.mark.parametrize(("run_point", "options", "table"), [
    (step_height.run_point, StepHeightOptions(calibrate_xi=16.27), "step_height"),
    (terrain.run_point, TerrainOptions(calibrate_xi=16.27, runs=3, max_steps=5), "terrain"),
    (basin.run_point, BasinOptions(calibrate_xi=16.27), "basin"),
    (simulation.run_point, SimulationOptions(calibrate_xi=16.27, steps=3), "simulation"),
])
def test_every_study_that_starts_from_a_cycle_that_rocks_back_gives_a_rocked_back_row(run_point, options, table):
    tables = run_point(LONG_LEGS.replace(radius=0.2), GaitParams(), options)
    rows = as_rows(tables[table])
    assert len(rows) == 1 and set(tables) == {table}
    assert rows[0]["status"] == "rocked_back"
    assert "xi_min" in rows[0]["reason"] and "16.27" in rows[0]["reason"]


def test_a_simulation_from_a_stated_xi_is_run_even_when_the_cycle_cannot_walk():
    # xi_pre given: the run does not start from the cycle, so it is simulated and says how it ended
    options = SimulationOptions(calibrate_xi=16.27, steps=2, xi_pre=30.0, sample_rate=0.0)
    rows = as_rows(simulation.run_point(LONG_LEGS.replace(radius=0.2), GaitParams(), options)["simulation"])
    assert rows[0]["xi_start"] > 0 and rows[0]["status"] in ("ok", "rocked_back")


def test_the_markov_chain_of_a_cycle_that_cannot_walk_is_refused(long_legs_at_paper_xi):
    # the optimize study's MFPT goes through cycle_chain
    with pytest.raises(PointFailure) as caught:
        terrain.cycle_chain(long_legs_at_paper_xi, TerrainOptions(calibrate_xi=None), 0.01)
    assert caught.value.status == "rocked_back"


def test_the_mesh_refuses_grids_it_cannot_build(gaits, long_legs_at_paper_xi):
    from dataclasses import replace

    options = TerrainOptions()
    # a level step from the cycle that does not complete: no height grid can be bracketed
    g = long_legs_at_paper_xi
    sim = step_height.make_simulator(g, options)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    with pytest.raises(PointFailure) as caught:
        terrain.mesh_grids(sim, g, options, q0, dq0, 0.1)
    assert caught.value.status == "no_mesh" and "rocked_back" in caught.value.reason
    # a basin edge above xi_c (a map that says so, on a gait that walks): the xi range misses xi_c
    g = gaits(0.5)
    g = replace(g, map=replace(g.map, xi_min=1.2 * g.map.xi_c))
    sim = step_height.make_simulator(g, options)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    with pytest.raises(PointFailure) as caught:
        terrain.mesh_grids(sim, g, options, q0, dq0, 0.1)
    assert caught.value.status == "no_mesh" and "does not contain xi_c" in caught.value.reason


@pytest.mark.slow
def test_the_issues_reproduction_finishes_with_named_outcomes(tmp_path):
    """rough-ground-terrain at R = 0.2 with the 1.0 m-leg robot file (no calibrate_speed: the
    paper robot's speed), through the CLI with one worker: it ran for more than 15 minutes before.
    Sized down (runs, steps, mesh) to stay a test; the mesh's grids are the same kind."""
    robot = tmp_path / "long-legs.yaml"
    robot.write_text(LONG_LEGS_FILE)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "arcstudy.cli", "sweep", str(REPO_ROOT / "configs/beyond-paper/rough-ground-terrain.yaml"),
               "--robot", str(robot), "--workers", "1", "--quiet", "--out", str(out),
               "--set", "sweep.radius=[0.0, 0.2]", "--set", "terrain.runs=4", "--set", "terrain.max_steps=30",
               "--set", "terrain.mesh_xi=5", "--set", "terrain.mesh_heights=4", "--set", "terrain.cache_mesh=false",
               "--set", "terrain.height_std=[0.0, 0.012]"]
    done = subprocess.run(command, env=subprocess_env(), capture_output=True, text=True, timeout=900)
    assert done.returncode in (0, 1), done.stderr
    table = pd.read_parquet(out / "rough-ground-terrain" / "terrain.parquet")
    assert set(table["radius"]) == {0.0, 0.2}
    assert table["status"].isin(["ok", "rocked_back", "no_cycle", "no_mesh", "calibration_failed"]).all()
    rough = table[table["height_std"] == 0.012]
    assert (rough["status"] == "ok").all(), rough[["radius", "status", "reason"]]
    # at the robot's speed the cycle walks: level ground never falls, the chain is built
    flat = table[table["height_std"] == 0.0]
    assert (flat["falls"] == 0).all()
    assert (rough["mfpt_markov"] > 1).all() and np.isfinite(rough["mfpt_markov"]).all()
    assert (rough["mesh_states"] > 0).all()


# --- each study calibrates as its robot file says --------------------------------------------------
HEAVY = REPO_ROOT / "robots" / "heavy-torso.yaml"


@pytest.fixture(scope="module")
def heavy_configs():
    """The rough-ground configs composed with robots/heavy-torso.yaml (which states no speed)."""
    from arcstudy.sweep.compose import load_composed

    return {name: load_composed(REPO_ROOT / "configs/beyond-paper" / f"{name}.yaml", robot_file=HEAVY)
            for name in ("rough-ground-step-height", "rough-ground-terrain")}


def test_the_rough_ground_studies_calibrate_the_heavy_torso_robot_to_its_speed_and_walk_level_ground(heavy_configs):
    speed = paper_speed()
    for name, config in heavy_configs.items():
        options = config.options  # the paper robot's speed, named and resolved by the studies (D194)
        assert options.calibrate_speed == "paper", name
        assert speed_target(options.calibrate_speed) == pytest.approx(speed, rel=1e-12), name
    terrain_options = heavy_configs["rough-ground-terrain"].options.model_copy(
        update={"height_std": (0.0,), "runs": 2, "max_steps": 60, "markov": False})
    step_options = heavy_configs["rough-ground-step-height"].options.model_copy(
        update={"max_height": 0.01, "tolerance": 0.005})
    for radius in (0.0, 0.2):
        robot_r = _heavy_robot(heavy_configs["rough-ground-terrain"], radius)
        g = prepare(robot_r, GaitParams(), calibrate_speed=speed)
        assert cycle_speed(g.biped, g.path, g.map) == pytest.approx(speed, rel=1e-6)
        rows = terrain.run_point(robot_r, GaitParams(), terrain_options)["terrain"]
        assert rows[0]["status"] == "ok", rows[0]["reason"]
        assert rows[0]["torso_angle"] == pytest.approx(g.gait.torso_angle, abs=1e-12)
        assert rows[0]["falls"] == 0, "a walk fell on level ground"
        row = step_height.run_point(robot_r, GaitParams(), step_options)["step_height"][0]
        assert row["status"] == "ok", row["reason"]  # survives 1 + 30 level steps first
        assert row["torso_angle"] == pytest.approx(g.gait.torso_angle, abs=1e-12)


def _heavy_robot(config, radius: float) -> RobotParams:
    """The config's robot (the heavy-torso file's) at foot radius ``radius``."""
    from arcstudy.sweep.config import expand

    point = expand(config)[0]
    assert point.robot.torso_mass == 22.0  # the file's, not the paper's
    return point.robot.replace(radius=radius)
