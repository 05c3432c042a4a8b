"""Gait switching on the controlled Markov chain (issue 21, part 3).

- value iteration on small chains whose optimal MFPT is known in closed form;
- the terrain study with a gait library at R = 0.5 on 1.5 cm roughness: on the chain, the policy over
  a library that contains the fixed gait is never worse than that gait, and preview never worse than
  proprioceptive; the Monte Carlo walks with the policy in the loop agree with the chain within
  their widened interval (as tests/test_terrain.py widens it).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcstudy.analysis.policy import policy_matrix, value_iteration
from arcstudy.declare import as_rows
from arcstudy.sweep.config import expand, parse_config


def _two_actions(p_fall):
    """One state; action b survives a step with 1 - p_fall[b] (one height node)."""
    T = np.zeros((len(p_fall), 1, 1, 1))
    for b, p in enumerate(p_fall):
        T[b, 0, 0, 0] = 1.0 - p
    return T


def test_value_iteration_finds_the_longer_walk():
    result = value_iteration(_two_actions([0.1, 0.05]), fixed=0)
    assert result.fixed_values[0] == pytest.approx(10.0)
    assert result.values[0] == pytest.approx(20.0) and result.policy[0] == 1
    # the fixed gait is kept when it is the best
    kept = value_iteration(_two_actions([0.02, 0.05]), fixed=0)
    assert kept.policy[0] == 0 and kept.values[0] == pytest.approx(50.0)


def test_preview_chooses_per_height_and_is_never_worse():
    # one state, two height nodes of probability 1/2 each; action 0 survives only the first,
    # action 1 only the second: without preview each survives a step with 1/2 (MFPT 2), with it 1
    T = np.zeros((2, 1, 2, 1))
    T[0, 0, 0, 0] = 0.5
    T[1, 0, 1, 0] = 0.5
    blind = value_iteration(T, fixed=0, information="proprioceptive")
    seeing = value_iteration(T, fixed=0, information="preview")
    assert blind.values[0] == pytest.approx(2.0)
    assert math.isinf(seeing.values[0])  # it never falls
    assert list(seeing.policy[0]) == [0, 1]
    assert np.allclose(policy_matrix(T, seeing.policy).sum(axis=1), 1.0)


def _library_rows(information):
    config = parse_config({
        "study": "terrain", "robot": {"radius": 0.5},
        "control": {"phase": "renormalised", "library": [{"swing_retraction": 0.04}, {"step_angle": 0.2}],
                    "information": information},
        "terrain": {"height_std": 0.015, "runs": 24, "max_steps": 80, "mesh_xi": 4, "mesh_heights": 4,
                    "gsn_steps": 5, "cache_mesh": False}})
    point = expand(config)[0]
    tables = config.spec.run(point.robot, point.gait, config.options)
    return {row["controller"]: row for row in as_rows(tables["terrain"])}, as_rows(tables["policy"])


@pytest.fixture(scope="module")
def library_runs():
    return {information: _library_rows(information) for information in ("proprioceptive", "preview")}


@pytest.mark.slow
def test_library_policy_orderings_on_the_chain(library_runs):
    for information, (rows, policy) in library_runs.items():
        fixed, library = rows["renormalised"], rows["library"]
        assert library["information"] == information and fixed["information"] == "none"
        assert library["mfpt_markov"] >= fixed["mfpt_markov"] * (1 - 1e-12)
        assert {row["gait"] for row in policy} <= {"fixed", "swing_retraction=0.04", "step_angle=0.2"}
        assert all(row["mfpt"] >= row["mfpt_fixed"] * (1 - 1e-9) for row in policy)
    blind = library_runs["proprioceptive"][0]["library"]["mfpt_markov"]
    seeing = library_runs["preview"][0]["library"]["mfpt_markov"]
    assert seeing >= blind * (1 - 1e-12)
    # the fixed gait alone is the same chain whatever the policy's information
    assert library_runs["preview"][0]["renormalised"]["mfpt_markov"] == pytest.approx(
        library_runs["proprioceptive"][0]["renormalised"]["mfpt_markov"], rel=1e-12)


@pytest.mark.slow
def test_monte_carlo_with_the_policy_agrees_with_the_chain(library_runs):
    for rows, _ in library_runs.values():
        for row in rows.values():
            assert row["falls"] > 0
            low = row["mfpt_mc"] - 1.25 * (row["mfpt_mc"] - row["mfpt_mc_low"])
            high = row["mfpt_mc"] + 1.25 * (row["mfpt_mc_high"] - row["mfpt_mc"])
            assert low <= row["mfpt_markov"] <= high, row


# --- a library gait from an optimize result folder (control.library[k].path) -------------------------

@pytest.fixture(scope="module")
def optimum_folder(tmp_path_factory):
    """One optimised point at R = 0.5 (the torso angle and stance extension free), run by the CLI."""
    from click.testing import CliRunner

    import yaml
    from arcstudy.cli import main

    folder = tmp_path_factory.mktemp("library-optimum")
    (folder / "opt.yaml").write_text(yaml.safe_dump({
        "name": "opt", "study": "optimize", "robot": {"radius": 0.5},
        "optimize": {"free": ["stance_extension", "torso_angle"], "friction": None, "clearance": 0.002,
                     "delta2_max": 0.999, "starts": 1, "simulate": False}}))
    result = CliRunner().invoke(main, ["sweep", str(folder / "opt.yaml"), "--out", str(folder / "out"), "--quiet",
                                       "--workers", "1"])
    assert result.exit_code == 0, result.output
    import pandas as pd

    row = pd.read_parquet(folder / "out" / "opt" / "optimize.parquet").iloc[0]
    assert row["status"] == "ok"
    return folder, row


@pytest.mark.slow
def test_a_library_gait_from_an_optimize_folder_runs(optimum_folder):
    """``library: [{path: {from: OUT/NAME, point: K}}]``: the entry is the optimum's gait (its torso angle
    kept, so the library's cycle is the optimum's: xi_c and delta2 of the library gait's analytic map
    equal the optimize study's to round-off), the study runs, and the policy over it is never worse than the
    fixed gait on the chain."""
    import yaml

    from arcstudy.studies.terrain.policy import library_gaits
    from arcstudy.sweep.compose import load_config

    folder, row = optimum_folder
    (folder / "lib.yaml").write_text(yaml.safe_dump({
        "name": "lib", "study": "terrain", "robot": {"radius": 0.5},
        "control": {"phase": "renormalised", "library": [{"path": {"from": "out/opt", "point": 0}}]},
        "terrain": {"height_std": 0.015, "runs": 4, "max_steps": 20, "mesh_xi": 3, "mesh_heights": 3,
                    "gsn_steps": 3, "cache_mesh": False}}))
    config = load_config(folder / "lib.yaml")
    (name, entry), = config.options.control.library_gaits()
    assert name == "optimum 0 of opt" and entry["torso_angle"] == row["torso_angle"]
    point = expand(config)[0]
    gaits, names = library_gaits(point.robot, point.gait, config.options)
    assert names == ["fixed", "optimum 0 of opt"]
    assert gaits[1].map.xi_c == pytest.approx(row["xi_c"], rel=1e-9)
    assert gaits[1].map.delta2 == pytest.approx(row["delta2"], rel=1e-9)
    assert gaits[1].gait.stance_extension == row["stance_extension"]
    assert abs(gaits[0].gait.stance_extension - row["stance_extension"]) > 1e-4  # not the fixed gait
    tables = config.spec.run(point.robot, point.gait, config.options)
    rows = {r["controller"]: r for r in as_rows(tables["terrain"])}
    assert rows["library"]["status"] == "ok"
    assert rows["library"]["mfpt_markov"] >= rows["renormalised"]["mfpt_markov"] * (1 - 1e-12)
    assert {r["gait"] for r in as_rows(tables["policy"])} <= {"fixed", "optimum 0 of opt"}


def test_bad_library_paths_are_config_errors(tmp_path):
    from arcstudy.sweep.compose import load_config
    from arcstudy.sweep.config import ConfigError
    import yaml

    for spec, key, words in (({"from": "nowhere", "point": 0}, "control.library[0].path.from", "no such file"),
                             ({"from": "x"}, "control.library[0].path", "expected {from:")):
        (tmp_path / "c.yaml").write_text(yaml.safe_dump({
            "study": "terrain", "control": {"phase": "renormalised", "library": [{"path": spec}]}}))
        with pytest.raises(ConfigError, match=key.replace("[", r"\[").replace("]", r"\]")) as err:
            load_config(tmp_path / "c.yaml")
        assert words in str(err.value)
    (tmp_path / "c.yaml").write_text(yaml.safe_dump({
        "study": "terrain", "control": [{"phase": "fixed"}, {"phase": "renormalised",
                                                             "library": [{"path": {"from": "x", "point": 0}}]}]}))
    with pytest.raises(ConfigError, match=r"control\[1\]\.library\[0\]\.path\.from"):
        load_config(tmp_path / "c.yaml")


@pytest.mark.slow
@pytest.mark.parametrize("radius", [0.0, 0.5, 0.8])
def test_a_library_on_the_designed_paths_contains_the_fixed_controller(radius):
    """With ``phase: fixed`` the library's first gait is the fixed controller itself: its row in the
    library run is the plain terrain study's (the same chain to round-off, the same walks). At each
    radius, on the chain, the policy is never worse than the fixed gait and preview never worse than
    proprioceptive, and Monte Carlo agrees with every chain MFPT within its widened interval."""
    library = {"phase": "fixed", "library": [{"swing_retraction": 0.04}]}
    # at R = 0.5 and 0.8 a drop of about 1 cm lifts the new stance foot off at once (D330), a window
    # of heights the mesh's start scan finds between its nodes (D410; before it, this test needed 25
    # height nodes: with 4 the chain said 26-35 steps against Monte Carlo's <= 7, D332)
    config = parse_config({
        "study": "terrain", "robot": {"radius": radius},
        "control": [{"phase": "fixed"}, {**library, "information": "proprioceptive"},
                    {**library, "information": "preview"}],
        "terrain": {"height_std": 0.015, "runs": 16, "max_steps": 60, "mesh_xi": 3, "mesh_heights": 9,
                    "gsn_steps": 3, "cache_mesh": False}})
    point = expand(config)[0]
    rows = as_rows(config.spec.run(point.robot, point.gait, config.options)["terrain"])
    plain, alone, blind, _, seeing = rows
    assert [r["controller"] for r in rows] == ["fixed", "fixed", "library", "fixed", "library"]
    assert (blind["information"], seeing["information"]) == ("proprioceptive", "preview")
    assert alone["mfpt_markov"] == pytest.approx(plain["mfpt_markov"], rel=1e-9)
    assert (alone["falls"], alone["steps_total"]) == (plain["falls"], plain["steps_total"])
    assert blind["mfpt_markov"] >= plain["mfpt_markov"] * (1 - 1e-12)
    assert seeing["mfpt_markov"] >= blind["mfpt_markov"] * (1 - 1e-12)
    for row in (plain, blind, seeing):
        low = row["mfpt_mc"] - 1.25 * (row["mfpt_mc"] - row["mfpt_mc_low"])
        high = row["mfpt_mc"] + 1.25 * (row["mfpt_mc_high"] - row["mfpt_mc"])
        assert low <= row["mfpt_markov"] <= high, row
