"""Kernels Python calls at one state: the closed loop's outputs, the integrator's right-hand side,
and the benchmark's repeated evaluation (``bench.py``'s ``rhs_us``)."""

import numpy as np

from .biped import accelerations, closed_loop, ground_reaction, new_work
from .layout import S_GRAVITY, S_MASS, S_TORQUE_FREE, W_R, W_TAU
from .jit import kernel


@kernel
def closed_loop_outputs(x, p, coeffs, kp, kd, settings):
    """(torques, q'', (R_x, R_y)) at one state, for Python callers."""
    work = new_work()
    f = np.empty(10)
    closed_loop(x, p, coeffs, kp, kd, settings[S_TORQUE_FREE] != 0.0, work, f)
    ground_reaction(x, f, p, settings[S_MASS], settings[S_GRAVITY], work)
    return work[W_TAU:W_TAU + 4].copy(), f[5:].copy(), work[W_R:W_R + 2].copy()


@kernel
def repeat_closed_loop(x, p, coeffs, kp, kd, settings, repeats):
    """Evaluate the closed loop ``repeats`` times at slightly different states (for timing)."""
    work = new_work()
    f = np.empty(10)
    xs = x.copy()
    total = 0.0
    torque_free = settings[S_TORQUE_FREE] != 0.0
    for r in range(repeats):
        xs[9] = x[9] * (1.0 + 1e-9 * r)
        accelerations(xs, p, coeffs, kp, kd, torque_free, work, f)
        total += f[9]
    return total


@kernel
def integrator_rhs(x, p, coeffs, kp, kd, settings):
    """[q', q''] at one state as the integrator computes it (``accelerations``), for Python callers."""
    work = new_work()
    f = np.empty(10)
    accelerations(x, p, coeffs, kp, kd, settings[S_TORQUE_FREE] != 0.0, work, f)
    return f
