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
