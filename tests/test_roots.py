"""``analysis.roots.brentq`` against ``scipy.optimize.brentq``: the same roots, bitwise, on smooth,
steep, flat, discontinuous and one-sided problems, and on the calibration's own function."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq as scipy_brentq

from arcstudy.analysis.roots import brentq


def _problems():
    rng = np.random.default_rng(26)
    for _ in range(150):  # cubics with a root in the bracket
        c = rng.normal(size=4)
        a, b = sorted(rng.uniform(-3.0, 3.0, size=2))
        def f(x, c=c):
            return ((c[0] * x + c[1]) * x + c[2]) * x + c[3]

        if f(a) * f(b) < 0:
            yield f, a, b
    yield math.cos, 0.0, 3.0
    yield (lambda x: math.exp(x) - 2.0), -5.0, 5.0
    yield (lambda x: (x - 0.3) ** 9), -1.0, 2.0  # flat at its root: many bisections
    yield (lambda x: math.atan(1e6 * (x - 0.1234))), -1.0, 1.0  # steep
    yield (lambda x: 1.0 if x > 0.4 else -1.0), 0.0, 1.0  # a jump, no root: the bracket shrinks to it
    yield (lambda x: math.tan(x)), 1.0, 2.0  # a pole: converges onto it, as scipy does


def _outcome(solve, f, a, b, **tolerances):
    """The root, or the type of the exception raised (no convergence in 100 iterations)."""
    try:
        return solve(f, a, b, **tolerances)
    except (RuntimeError, ValueError) as exc:
        return type(exc).__name__


@pytest.mark.parametrize("xtol, rtol", [(2e-12, 4 * np.finfo(float).eps), (1e-12, 4 * np.finfo(float).eps),
                                        (1e-6, 1e-10)])
def test_the_roots_are_scipys_bitwise(xtol, rtol):
    count = 0
    for f, a, b in _problems():
        ours = _outcome(brentq, f, a, b, xtol=xtol, rtol=rtol)
        assert ours == _outcome(scipy_brentq, f, a, b, xtol=xtol, rtol=rtol), (a, b)
        count += isinstance(ours, float)
    assert count > 60


def test_the_calibrations_root_is_scipys_bitwise():
    """The function the gait calibration solves (V / (1 - delta2) - xi_c over the torso angle)."""
    from arcstudy.analysis import calibration
    from arcstudy.model.biped import Biped
    from arcstudy.model.params import GaitParams, RobotParams

    biped, gait = Biped(RobotParams(radius=0.5)), GaitParams()

    def miss(torso):
        V, d2 = calibration._cycle_terms(biped, gait.replace(torso_angle=float(torso)))
        return V / (1.0 - d2) - 16.27

    a, b = -0.2, 0.2
    assert miss(a) * miss(b) < 0
    assert brentq(miss, a, b, xtol=1e-12) == scipy_brentq(miss, a, b, xtol=1e-12)


def test_bad_input_is_refused_as_scipy_does():
    with pytest.raises(ValueError, match="different signs"):
        brentq(lambda x: x * x + 1.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="NaN"):
        brentq(lambda x: math.nan, -1.0, 1.0)
    with pytest.raises(RuntimeError, match="converge"):
        brentq(lambda x: (x - 0.3) ** 9, -1.0, 2.0, maxiter=10)
    with pytest.raises(RuntimeError, match="converge"):
        scipy_brentq(lambda x: (x - 0.3) ** 9, -1.0, 2.0, maxiter=10)
