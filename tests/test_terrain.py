"""Rough ground: step-height limits, Monte Carlo walks and the Markov chain of the step map.

The checks go through independent routes: the step-height study's limits against plain
simulation-study runs on a one-step ground profile; the chain (one-step simulations on a mesh,
then linear algebra) against the Monte Carlo walks (many-step simulations, then statistics); the
GSN's decay against the analytic map's delta2.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from arcstudy.declare import as_rows
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.sim.hybrid import cycle_start_state
from arcstudy.studies.simulation import point as simulation
from arcstudy.studies.step_height import point as step_height
from arcstudy.studies.terrain import point as terrain
from arcstudy.studies.step_height.tables import STEP_HEIGHT
from arcstudy.studies.terrain.tables import TERRAIN, TERRAIN_RUNS, TERRAIN_SURVIVAL
from arcstudy.studies.terrain.mesh import build_mesh
from arcstudy.studies.simulation.options import SimulationOptions
from arcstudy.studies.step_height.options import StepHeightOptions
from arcstudy.studies.terrain.options import TerrainOptions



@pytest.mark.parametrize("radius", [0.0, 0.5])
def test_a_single_step_through_simulation_matches_step_height_on_both_sides_of_each_limit(radius):
    options = StepHeightOptions(survive_steps=10, tolerance=2e-4)
    row = step_height.run_point(RobotParams(radius=radius), GaitParams(), options)["step_height"][0]
    assert row["status"] == "ok"
    for limit, failure, sign in ((row["step_down_max"], row["step_down_failure"], -1.0),
                                 (row["step_up_max"], row["step_up_failure"], +1.0)):
        assert failure != "ok", "both limits lie below max_height for the paper's robot"
        # just inside the limit (it survives) and one tolerance beyond the bracket (it falls, by the
        # named fall): what the simulation study gives for a one-step ground profile
        for height, expected in ((sign * limit, "ok"), (sign * (limit + 2 * options.tolerance), failure)):
            sim_options = SimulationOptions(steps=1 + options.survive_steps, sample_rate=0.0, ground=(height,),
                                            rtol=options.rtol, atol=options.atol)
            rows = as_rows(simulation.run_point(RobotParams(radius=radius), GaitParams(), sim_options)["simulation"])
            assert rows[-1]["status"] == expected, (height, rows[-1]["reason"])


def test_step_up_limit_is_the_swing_foot_clearance_at_mid_step(gaits):
    # A trip is defined at th3 = 0 (the swing foot below the level it is about to land on), and on
    # the path the foot's height there is the design's clearance: the step-up limit is that height
    # to the bisection tolerance, whatever the radius.
    g = gaits(0.5)
    clearance = float(g.biped.swing_foot(g.path.q(0.0))[1])
    options = StepHeightOptions(survive_steps=5, tolerance=1e-4)
    row = step_height.run_point(RobotParams(radius=0.5), GaitParams(), options)["step_height"][0]
    assert row["step_up_failure"] == "trip"
    assert abs(row["step_up_max"] - clearance) <= 2e-4


def test_pre_impact_xi_and_landing_height_determine_the_next_step(gaits):
    """The chain's reduced state: from a state of a Monte Carlo walk, rebuilt as (xi, h) only (a
    level step with the xi that lands on h with that xi), the next step ends with the walk's xi to
    1e-6 relative: the tracking errors of earlier impacts have died out by touchdown."""
    from scipy.optimize import brentq

    g = gaits(0.0)
    sim = step_height.make_simulator(g, TerrainOptions(rtol=1e-10, atol=1e-10))
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    heights = np.random.default_rng(3).normal(0.0, 0.005, 12)
    walk = sim.run(q0, dq0, len(heights), record=False, ground=list(heights))
    assert walk.status == "ok"
    for k in (2, 5, 9):
        xi_k, h_k, h_next = walk.steps[k].xi_pre, heights[k], heights[k + 1]

        def landing(xi_start, h_k=h_k, xi_k=xi_k):
            q, dq = cycle_start_state(g.biped, g.path, xi_start)
            result = sim.run(q, dq, 1, record=False, ground=[h_k])
            if not result.success:  # too slow (rocked back) or too fast (lifted off)
                return xi_k if result.status == "lift_off" else -xi_k
            return result.steps[0].xi_pre - xi_k
        xi_start = brentq(landing, 0.5 * xi_k, 2.5 * xi_k, xtol=1e-10)
        q, dq = cycle_start_state(g.biped, g.path, xi_start)
        rebuilt = sim.run(q, dq, 2, record=False, ground=[h_k, h_next])
        assert rebuilt.steps[1].xi_pre == pytest.approx(walk.steps[k + 1].xi_pre, rel=1e-6)


def test_gsn_responses_decay_at_the_analytic_maps_delta2(gaits):
    # After the disturbed step the robot is back on the path, so the xi response is the zero
    # dynamics' and shrinks by delta2 per step (analytic map vs full simulation; 1e-3 measured
    # 2e-5 at R = 0.5 with 1 mm steps, the rest is the map's curvature).
    g = gaits(0.5)
    sim = step_height.make_simulator(g, TerrainOptions())
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    up = sim.run(q0, dq0, 8, record=False, ground=[1e-3])
    down = sim.run(q0, dq0, 8, record=False, ground=[-1e-3])
    response = np.array([a.xi_pre - b.xi_pre for a, b in zip(up.steps, down.steps)])
    ratios = response[2:] / response[1:-1]
    assert ratios == pytest.approx(g.map.delta2, rel=1e-3)
    sens = terrain.gait_sensitivity(sim, q0, dq0, g.map.xi_c, g.map.delta2, 1e-3, 20)
    assert sens["gsn_xi"] <= sens["gsn"] and sens["gsn"] > 0


@pytest.fixture(scope="module")
def rough_point():
    """R = 0.5 on level ground and two roughnesses whose MFPT lies between 20 and 2000 steps (a
    drop of 9 mm lifts the next stance foot off at once, D330: 3 and 4 mm are 3 and 2.25 sigma)."""
    options = TerrainOptions(height_std=(0.0, 0.003, 0.004), runs=40, max_steps=300, seed=7, mesh_xi=11,
                             mesh_heights=9, cache_mesh=False)
    return options, terrain.run_point(RobotParams(radius=0.5), GaitParams(), options)


@pytest.mark.slow
def test_level_ground_never_falls(rough_point):
    options, tables = rough_point
    flat = [r for r in as_rows(tables["terrain_runs"]) if r["height_std"] == 0.0]
    assert len(flat) == options.runs
    assert all(r["censored"] and r["steps"] == options.max_steps for r in flat)


@pytest.mark.slow
def test_markov_chain_agrees_with_monte_carlo_and_mfpt_falls_with_roughness(rough_point):
    options, tables = rough_point
    rows = {r["height_std"]: r for r in tables["terrain"]}
    for std in (0.003, 0.004):
        row = rows[std]
        assert 20 <= row["mfpt_mc"] <= 2000
        widened_low = row["mfpt_mc"] - 1.25 * (row["mfpt_mc"] - row["mfpt_mc_low"])
        widened_high = row["mfpt_mc"] + 1.25 * (row["mfpt_mc_high"] - row["mfpt_mc"])
        assert widened_low <= row["mfpt_markov"] <= widened_high, row
        # the quasi-stationary relation of Byl & Tedrake, within the chain's own transient
        assert row["mfpt_markov"] == pytest.approx(1 / (1 - row["lambda2"]), rel=0.05)
    assert math.isinf(rows[0.0]["mfpt_mc"]) and rows[0.0]["falls"] == 0
    assert rows[0.0]["mfpt_mc"] > rows[0.003]["mfpt_mc"] > rows[0.004]["mfpt_mc"]
    assert rows[0.003]["mfpt_markov"] > rows[0.004]["mfpt_markov"]


@pytest.mark.slow
def test_rows_conform_to_the_declared_tables(rough_point):
    _, tables = rough_point
    declared = {t.name: t for t in (TERRAIN, TERRAIN_RUNS, TERRAIN_SURVIVAL)}
    for name, rows in tables.items():
        if isinstance(rows, list):
            for row in rows:
                declared[name].conform(row)
        else:
            declared[name].conform_columns(rows)
    row = step_height.run_point(RobotParams(radius=0.8), GaitParams(), StepHeightOptions(survive_steps=2,
                                tolerance=2e-3))["step_height"][0]
    STEP_HEIGHT.conform(row)


def test_runs_do_not_depend_on_how_many_are_drawn():
    # Run r's stream is keyed by (seed, point, roughness, r): the first runs of a longer experiment
    # are the runs of a shorter one.
    few = TerrainOptions(height_std=0.004, runs=2, max_steps=5, markov=False)
    more = TerrainOptions(height_std=0.004, runs=4, max_steps=5, markov=False)
    a = as_rows(terrain.run_point(RobotParams(radius=0.5), GaitParams(), few)["terrain_runs"])
    b = as_rows(terrain.run_point(RobotParams(radius=0.5), GaitParams(), more)["terrain_runs"])
    heights = [terrain.draw_heights(terrain.run_stream(0, 1, 0, r), 0.004, "normal", 5) for r in range(2)]
    assert not np.allclose(heights[0], heights[1])
    assert [r["steps"] for r in a] == [r["steps"] for r in b[:2]]


def test_mesh_cache_gives_back_what_was_simulated(gaits, tmp_path, monkeypatch):
    monkeypatch.setenv("ARCSTUDY_CACHE_DIR", str(tmp_path))
    g = gaits(0.5)
    options = TerrainOptions(mesh_tolerance=5e-3)
    sim = step_height.make_simulator(g, options)
    xi_starts, heights = np.array([15.0, 17.0]), np.array([-0.01, 0.0, 0.02])
    fresh = build_mesh(sim, g, options, xi_starts, heights, use_cache=True)
    assert len(list((tmp_path / "terrain-mesh").rglob("state-*.npz"))) == 6
    cached = build_mesh(sim, g, options, xi_starts, heights, use_cache=True)
    for name in ("xi", "next_xi", "edges"):
        np.testing.assert_array_equal(getattr(fresh, name), getattr(cached, name))
    assert (fresh.failure == cached.failure).all()


@pytest.mark.slow
def test_sweeps_write_the_tables_and_the_report_draws_them(tmp_path):
    # End to end on a tiny scale: both studies through the sweep runner (parquet with inf, NaN and
    # bool columns), then the report's generic figures and captions for both result directories.
    from arcstudy.report.build import build_report
    from arcstudy.report.figures import figures_for
    from arcstudy.sweep import parse_config, run_sweep

    configs = [
        parse_config({"name": "tiny-step-height", "study": "step_height", "sweep": {"radius": [0.0, 0.5]},
                      "step_height": {"survive_steps": 2, "tolerance": 4e-3}}),
        parse_config({"name": "tiny-terrain", "study": "terrain", "sweep": {"radius": [0.5]},
                      "terrain": {"height_std": [0.0, 0.02], "runs": 3, "max_steps": 6, "markov": False}}),
    ]
    folders = []
    for config in configs:
        result = run_sweep(config, tmp_path, workers=1, progress=False)
        assert result.ok, result.status_counts
        folders.append(result.out_dir)
    terrain_table = run_sweep(configs[1], tmp_path, workers=1, progress=False).read_table()
    assert list(terrain_table["height_std"]) == [0.0, 0.02]
    assert math.isinf(terrain_table["mfpt_mc"].iloc[0]) and math.isnan(terrain_table["mfpt_markov"].iloc[1])
    for folder, study in zip(folders, ("step_height", "terrain")):
        assert figures_for({"name": folder.name, "study": study}), study
    html = build_report(folders, tmp_path / "report.html").read_text()
    assert "Walking on rough ground" in html
    assert "could not be drawn" not in html and "could not be computed" not in html


def test_record_keeps_every_step_of_every_walk_and_they_add_up_to_the_runs():
    """``record: true`` writes ``terrain_steps``; off (the default) there is no such table. Each
    walk's steps agree with its run row: as many ok steps as steps completed, and the last step's
    status is the fall that ended the walk (two routes through the same walks)."""
    options = TerrainOptions(height_std=0.012, runs=6, max_steps=40, markov=False, seed=3, record=True)
    tables = terrain.run_point(RobotParams(radius=0.5), GaitParams(), options)
    assert "terrain_steps" not in terrain.run_point(RobotParams(radius=0.5), GaitParams(),
                                                    options.model_copy(update={"record": False}))
    steps = as_rows(tables["terrain_steps"])
    for run in as_rows(tables["terrain_runs"]):
        walk = [row for row in steps if row["run"] == run["run"]]
        assert [row["step"] for row in walk] == list(range(len(walk)))
        assert sum(row["step_status"] == "ok" for row in walk) == run["steps"]
        assert walk[-1]["step_status"] == run["failure"]
        assert len({row["ground_height"] for row in walk}) > 1  # the landing heights were drawn
    assert any(not run["censored"] for run in as_rows(tables["terrain_runs"]))


def test_the_mesh_cache_key_covers_the_simulators_code():
    """A cached mesh is the full simulation's: its key hashes the simulator, model, control and
    analysis code (the kernels included), not only the mesh module. Since the studies became
    packages, ``Path(__file__).parent.parent`` was ``arcstudy/studies``, whose ``sim`` etc. do not
    exist: every mesh cached before a kernel change was reused after it (D303)."""
    from arcstudy.studies.terrain import mesh

    package = Path(mesh.__file__).resolve().parents[2]
    names = {path.relative_to(package).as_posix() for path in mesh.source_files()}
    for folder in ("sim", "model", "control", "analysis"):
        assert any(n.startswith(folder + "/") for n in names), folder
    kernels = {p.relative_to(package).as_posix() for p in (package / "sim").rglob("*.py") if "kernel" in p.name}
    assert kernels and kernels <= names
    assert "studies/terrain/mesh.py" in names
