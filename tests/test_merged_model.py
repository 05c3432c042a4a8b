"""The merged generated functions (``derivation.MERGED``, ``codegen._emit_merged``): one call that
returns several model functions' outputs, computing the sines and cosines they share once, must
give each output bitwise as its own function does (the kernels use them on the hot path: the
ground reaction at every accepted step and along it, the touchdown phase's events, D and H)."""

from __future__ import annotations

import inspect
import re

import numpy as np
import pytest

from arcstudy.model import derivation
from arcstudy.model.codegen import load_generated
from arcstudy.model.params import RobotParams

ROBOTS = [RobotParams(radius=0.0), RobotParams(radius=0.5),
          RobotParams(radius=1.1, torso_mass=22.0, torso_com=0.25, thigh_com=0.15, shank_com=0.3)]


def states(n, seed=3):
    rng = np.random.default_rng(seed)
    q = np.column_stack([rng.uniform(0.6, 1.0, n), rng.uniform(0.6, 1.0, n), np.pi + rng.uniform(-0.7, 0.7, n),
                         np.pi + rng.uniform(-0.7, 0.7, n), rng.uniform(-0.6, 0.6, n)])
    return q, rng.normal(0.0, 1.5, (n, 5))


def members_outputs(model, members, q, dq, p):
    out = []
    for name in members:
        args = tuple(inspect.signature(getattr(model, name)).parameters)
        values = {"q": tuple(q), "dq": tuple(dq), "p": p}
        out += list(getattr(model, name)(*(values[a] for a in args)))
    return out


@pytest.mark.parametrize("name", sorted(derivation.MERGED))
def test_each_output_of_a_merged_function_is_bitwise_its_own_functions(name):
    model, _ = load_generated()
    members = derivation.MERGED[name]
    assert model.SHAPES[name] == (sum(int(np.prod(model.SHAPES[m])) for m in members),)
    for robot in ROBOTS:
        p = tuple(robot.vector())
        for q, dq in zip(*states(40)):
            merged = list(getattr(model, name)(tuple(q), tuple(dq), p))
            expected = members_outputs(model, members, q, dq, p)
            assert len(merged) == len(expected)
            assert all(a == b for a, b in zip(merged, expected)), name  # exactly, not to a tolerance


@pytest.mark.parametrize("name", sorted(derivation.MERGED))
def test_a_merged_function_computes_the_shared_sines_and_cosines_once(name):
    model, _ = load_generated()

    def trig(fn):
        return len(re.findall(r"\b(?:sin|cos)\(", inspect.getsource(getattr(model, fn))))
    separate = sum(trig(m) for m in derivation.MERGED[name])
    assert trig(name) < separate
    assert trig(name) <= 10  # sin and cos of at most five distinct angles (th3, th1 - th3, the swing leg's...)

