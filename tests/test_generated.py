"""The generated model is committed (``arcstudy/model/generated/``) and must be what the derivation
gives: ``codegen.generate_source`` reproduces each module byte for byte (after a change of the
derivation, ``python -m arcstudy.model.codegen`` rewrites them)."""

from __future__ import annotations

import pytest

from arcstudy.model import codegen


@pytest.mark.slow
@pytest.mark.parametrize("derivation", sorted(codegen.GENERATED))
def test_the_committed_generated_model_is_the_derivation_s_output(derivation):
    committed = codegen.generated_path(derivation).read_text()
    assert codegen.generate_source(derivation) == committed, (
        f"{codegen.generated_path(derivation)} is stale: run python -m arcstudy.model.codegen")


def test_the_kernels_flavour_reads_the_state_the_python_model_is_given():
    """``<name>_at(x, p, out, offset)`` (the compiled kernels' flavour) writes the same numbers as
    the Python model's ``<name>(q, dq, p)`` at the state x = [q, q'] (qe = x[:7]), at the offset."""
    import inspect

    import numpy as np

    from arcstudy.model.params import RobotParams

    gen, _ = codegen.load_generated()
    rng = np.random.default_rng(3)
    x = np.concatenate([[0.8, 0.75, 3.0, 3.3, 0.1], rng.normal(size=5)])
    p = RobotParams(radius=0.4).vector()
    groups = {"q": x[:5], "dq": x[5:], "qe": np.concatenate([x[:5], [0.2, 0.7]]), "p": p}
    checked = 0
    for name in gen.SHAPES:
        names = tuple(inspect.signature(getattr(gen, name)).parameters)
        expected = np.array(getattr(gen, name)(*(groups[a] for a in names)), float)
        state = groups["qe"] if "qe" in names else x
        out = np.full(expected.size + 3, np.nan)
        getattr(gen, f"{name}_at")(state, p, out, 3)
        assert np.all(np.isnan(out[:3])), name
        np.testing.assert_array_equal(out[3:], expected, err_msg=name)
        checked += 1
    assert checked == len(gen.SHAPES) >= 10
