"""Brent's bracketing root finder, step for step the one of ``scipy.optimize.brentq``.

The calibration of a gait (``analysis.calibration``, ``analysis.speed``) finds a torso angle by
Brent's method in every point of a simulating sweep. Importing ``scipy.optimize`` for it cost
each sweep worker ~0.4 s of CPU of its start (issue 26, D262). This is the same algorithm
(inverse quadratic interpolation or secant inside the bracket, bisection when a step would not
shrink it enough), with the same floating-point operations in the same order, so that it gives
scipy's roots bitwise (``tests/test_roots.py`` compares them).
"""

from __future__ import annotations

import math
from collections.abc import Callable

#: scipy.optimize.brentq's defaults: absolute and relative tolerance, iterations.
XTOL = 2e-12
RTOL = 4 * 2.220446049250313e-16
MAXITER = 100


def _value(f: Callable[[float], float], x: float) -> float:
    y = float(f(x))
    if math.isnan(y):
        raise ValueError(f"The function value at x={x:f} is NaN; solver cannot continue.")
    return y


def brentq(f: Callable[[float], float], a: float, b: float, xtol: float = XTOL, rtol: float = RTOL,
           maxiter: int = MAXITER) -> float:
    """A root of ``f`` in [a, b], where f(a) and f(b) differ in sign, to within
    ``xtol + rtol * |root|`` (scipy's ``brentq(f, a, b, xtol=, rtol=, maxiter=)``).

    Raises
    ------
    ValueError
        f(a) and f(b) have the same sign, a value is NaN, or a tolerance is out of range.
    RuntimeError
        No convergence in ``maxiter`` iterations.
    """
    if xtol <= 0:
        raise ValueError(f"xtol too small ({xtol:g} <= 0)")
    if rtol < RTOL:
        raise ValueError(f"rtol too small ({rtol:g} < {RTOL:g})")
    if maxiter < 0:
        raise ValueError("maxiter must be greater than or equal to zero")
    x_prev, x_now = float(a), float(b)
    f_prev, f_now = _value(f, x_prev), _value(f, x_now)
    if f_prev == 0:
        return x_prev
    if f_now == 0:
        return x_now
    if math.copysign(1.0, f_prev) == math.copysign(1.0, f_now):
        raise ValueError("f(a) and f(b) must have different signs")
    x_far = f_far = step_prev = step = 0.0  # the bracket's other end, and the last two steps
    for _ in range(maxiter):
        if f_prev != 0 and f_now != 0 and math.copysign(1.0, f_prev) != math.copysign(1.0, f_now):
            x_far, f_far = x_prev, f_prev
            step_prev = step = x_now - x_prev
        if abs(f_far) < abs(f_now):  # the best estimate is the end with the smaller |f|
            x_prev, x_now, x_far = x_now, x_far, x_now
            f_prev, f_now, f_far = f_now, f_far, f_now
        delta = (xtol + rtol * abs(x_now)) / 2
        half = (x_far - x_now) / 2
        if f_now == 0 or abs(half) < delta:
            return x_now
        if abs(step_prev) > delta and abs(f_now) < abs(f_prev):
            if x_prev == x_far:  # two points: secant
                trial = -f_now * (x_now - x_prev) / (f_now - f_prev)
            else:  # three points: inverse quadratic interpolation
                d_prev = (f_prev - f_now) / (x_prev - x_now)
                d_far = (f_far - f_now) / (x_far - x_now)
                trial = -f_now * (f_far * d_far - f_prev * d_prev) / (d_far * d_prev * (f_far - f_prev))
            bound = abs(step_prev) if abs(step_prev) < 3 * abs(half) - delta else 3 * abs(half) - delta
            if 2 * abs(trial) < bound:  # a short enough step
                step_prev, step = step, trial
            else:
                step_prev = step = half
        else:
            step_prev = step = half
        x_prev, f_prev = x_now, f_now
        if abs(step) > delta:
            x_now += step
        else:
            x_now += delta if half > 0 else -delta
        f_now = _value(f, x_now)
    raise RuntimeError(f"Failed to converge after {maxiter} iterations, value is {x_now}")
