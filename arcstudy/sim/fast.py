"""The compiled integrator: the same closed loop, events and statistics as ``scipy_integrator``, as
numba kernels.

The closed loop and a DOP853 integrator with scipy's coefficients and step-size control run as
numba kernels (``arcstudy.sim.kernels``, loaded and cached by ``sim.compile``), about a hundred
times faster than ``solve_ivp`` calling Python.

Events are those of the reference: a guard phase until th3 reaches the arming angle, then touchdown
(the swing foot's lowest point crossing the landing level downward); terminal everywhere: th3'
crossing zero upward (rocked_back), R_y crossing zero downward (lift_off), the friction cone (slip,
with finite friction), |th3| past pi/2 or the swing foot turning upward (no_touchdown), and the time
budget. An event's time is not read off an interpolant: the step is redone from its start with the
step size that puts the event function at zero (secant iteration to 1e-12 of its scale), so the
pre-impact state is a genuine eighth-order step.

Per-step statistics and trajectory samples come from the same equispaced instants as the reference,
evaluated on a Hermite interpolant of degree 11 through six neighbouring accepted steps (x and x' at
each), at least as accurate as DOP853's own dense output (no extra evaluations).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.biped import CONTACT_MODES, impact_result
from .compile import dop853_arrays, load_kernels
from .ground import FLAT, GUARD_FRACTION
from .outcomes import OUTCOMES


@dataclass
class FastStep:
    """The accepted steps of one integrated single-support phase (what a reference piece is).

    Attributes
    ----------
    t : ndarray (n,)
        Node times [s]; ``t[0]`` is the start, ``t[-1]`` the end of the step.
    y : ndarray (10, n)
        States at the nodes (as ``OdeSolution.y``).
    f : ndarray (10, n)
        Their time derivatives.
    guard_index : int
        Node where the touchdown phase began (-1 if it never did).
    nfev : int
        Closed-loop evaluations.
    kernels : module
        The compiled module (for ``sol``).
    """

    t: np.ndarray
    y: np.ndarray
    f: np.ndarray
    guard_index: int
    nfev: int
    kernels: object = None

    def sol(self, t):
        """State(s) at time(s) t in [t[0], t[-1]], from the degree-11 Hermite interpolant of the nodes."""
        ts = np.atleast_1d(np.asarray(t, float))
        order = np.argsort(ts)
        out = np.empty((ts.size, 10))
        out[order] = self.kernels.interpolate(self.t, np.ascontiguousarray(self.y.T),
                                              np.ascontiguousarray(self.f.T), self.t.size, ts[order])
        return out[0] if np.ndim(t) == 0 else out.T


def compiled_impact(biped, q, dq, friction=float("inf"), kernels=None):
    """``biped.impact(q, dq, friction)`` solved by the compiled kernel ``impact_coulomb``: the same
    mode pairs, order of preference and consistency tests, and the same ``ImpactResult`` (equal to
    round-off: Gaussian elimination with partial pivoting, as LAPACK's; ``tests/test_compiled_loop.py``).

    Parameters
    ----------
    biped : Biped
    q, dq : array_like (5,)
        Pre-impact state in the old single-support coordinates [m, rad; m/s, rad/s].
    friction : float or (float, float)
        Coulomb coefficient of both feet, or (landing, trailing) [-]; every landing mode is allowed.
    kernels : module, optional
        The compiled kernels (``load_kernels()`` when not given).
    """
    k = load_kernels()[0] if kernels is None else kernels
    mu_landing, mu_trailing = (float(friction),) * 2 if np.ndim(friction) == 0 else map(float, friction)
    x = np.concatenate([np.asarray(q, float), np.asarray(dq, float)])
    q_plus, dq_plus, dqe_plus = np.empty(5), np.empty(5), np.empty(7)
    impulses, velocities, held = np.empty((2, 2)), np.empty((2, 2)), np.empty((2, 2))
    pairs = np.empty((k.MAX_MODE_PAIRS, 2), np.int64)
    n_found, landing, trailing, found, before, after = k.impact_coulomb(
        x, np.ascontiguousarray(biped.p, float), mu_landing, mu_trailing, q_plus, dq_plus, dqe_plus,
        impulses, velocities, held, pairs)
    consistent = tuple((CONTACT_MODES[a], CONTACT_MODES[b]) for a, b in pairs[:n_found])
    return impact_result(q_plus, dq_plus, dqe_plus, impulses, velocities,
                         (CONTACT_MODES[landing], CONTACT_MODES[trailing]), consistent,
                         None if found else held, (mu_trailing, mu_landing), before, after)


class CompiledIntegrator:
    """Integrates single-support phases with the compiled kernels; the arguments are those of
    ``ScipyIntegrator``.

    Notes
    -----
    The first integrator of a process loads the compiled kernels from the cache directory (about a
    second), or compiles them when the cache is cold (about 20 s, once per cache directory).
    """

    name = "fast"

    def __init__(self, biped, path, controller, friction, rtol, atol, torque_free):
        self.biped, self.path = biped, path
        self.kernels, self.kernel_info = load_kernels()
        self.dop = dop853_arrays()
        k = self.kernels
        settings = np.zeros(k.S_SIZE)
        settings[k.S_TORQUE_FREE] = 1.0 if torque_free else 0.0
        settings[k.S_FRICTION] = friction
        settings[k.S_MASS] = biped.total_mass
        settings[k.S_GRAVITY] = biped.robot.gravity
        settings[k.S_TH3_GUARD] = path.th3_i - GUARD_FRACTION * (path.th3_i - path.th3_f)
        settings[k.S_RTOL] = rtol
        settings[k.S_ATOL] = atol
        #: The kernels' model and control arguments: p, coeffs, kp, kd, settings.
        self.arguments = (np.ascontiguousarray(biped.p, float), np.ascontiguousarray(path.coeffs, float),
                          np.ascontiguousarray(controller.kp, float), np.ascontiguousarray(controller.kd, float),
                          settings)
        self.nfev = 0

    def use_path(self, path):
        """Track ``path`` from now on (its coefficients in the kernels' arguments); the events keep
        ``self.path``, the designed path."""
        p, _, kp, kd, settings = self.arguments
        self.arguments = (p, np.ascontiguousarray(path.coeffs, float), kp, kd, settings)

    def impact(self, q, dq):
        """The impact at a pre-impact state with the simulator's friction at both feet, as
        ``Biped.impact(q, dq, friction)`` (``compiled_impact``)."""
        return compiled_impact(self.biped, q, dq, self.arguments[4][self.kernels.S_FRICTION], self.kernels)

    def xi(self, x) -> float:
        """xi = sigma^2 / 2 at the state x, from the compiled kernel (as ``run_steps`` computes it)."""
        return self.kernels.momentum_xi(np.ascontiguousarray(x, float), self.arguments[0], np.empty(5))

    def new_carry(self):
        """Where a run stands before its first step (``kernels.layout.C_*``): step 0, t = 0, the frame
        at the origin, level ground behind, no upper tread to leave."""
        carry = np.zeros(self.kernels.C_SIZE)
        carry[self.kernels.C_TREAD_X] = -np.inf
        return carry

    def run_steps(self, x0, steps, ground, max_step_time, check_rate, stride, ground_tolerance, disturb=None,
                  plant=None, control=None, carry=None):
        """``kernels.run.run_steps`` from x0 (step frame): ``steps`` steps of a run in one call,
        from where ``carry`` says the run stands (``new_carry()``, a run's start, by default; updated
        in place).

        ``disturb`` (rows per step: a push at the hip at the step's start [N s] and six sensor
        offsets), ``plant`` (the plant's parameter vector, its total mass) and ``control`` (the
        disturbed controller vector, ``disturbed_gains``) are the disturbances (none by default).
        Returns the kernel's (n, floats, ints, x_end, x, rows); adds its evaluations to ``nfev``.
        """
        ground = np.zeros(0) if ground is None else np.ascontiguousarray(ground, float).ravel()
        disturb = np.zeros((0, 7)) if disturb is None else np.ascontiguousarray(disturb, float).reshape(-1, 7)
        p, coeffs, kp, kd, settings = self.arguments
        if plant is not None:
            p, mass = plant
            settings = settings.copy()
            settings[self.kernels.S_MASS] = mass
        if control is not None:
            kp = control
        n, floats, ints, x_end, x, rows, nfev = self.kernels.run_steps(
            np.ascontiguousarray(x0, float), int(steps), ground, float(max_step_time), float(check_rate),
            int(stride), float(ground_tolerance), FLAT.th3_arm(self.path), p, coeffs, kp, kd, settings, *self.dop,
            disturb, self.new_carry() if carry is None else carry)
        self.nfev += nfev
        return n, floats, ints, x_end, x, rows

    def disturbed_gains(self, torque_limit=None, model=None):
        """The controller vector of a disturbed closed loop (``kernels.layout``' K_* offsets): the gains,
        the mode (1: torque limits alone, 2: the controller's own model at measured states), the four
        torque limits (inf: none), room for the sensor offsets, the controller's model (default: the
        plant's, ``biped.p``)."""
        k = self.kernels
        kp = self.arguments[2]
        limits = np.full(4, np.inf) if torque_limit is None else np.broadcast_to(np.asarray(torque_limit, float), 4)
        mode = 1.0 if model is None else 2.0
        model = self.arguments[0] if model is None else np.asarray(model, float)
        vector = np.concatenate([kp, [mode], limits, np.zeros(6), model])
        assert vector.size == k.K_MODEL + model.size
        return np.ascontiguousarray(vector)

    def set_edge(self, mode: int, distance: float = 0.0) -> None:
        """Where a drop's lower level begins (``kernels.layout.EDGE_*``; ``distance`` for EDGE_DISTANCE) [m]."""
        settings = self.arguments[4]
        settings[self.kernels.S_EDGE_MODE] = float(mode)
        settings[self.kernels.S_EDGE_DISTANCE] = float(distance)

    def closed_loop(self, q, dq):
        """(torques, q'', ground reaction) at a state, from the compiled kernel."""
        x = np.concatenate([np.asarray(q, float), np.asarray(dq, float)])
        return self.kernels.closed_loop_outputs(x, *self.arguments)

    def rhs(self, _t, x):
        self.nfev += 1
        _, ddq, _ = self.closed_loop(x[:5], x[5:])
        return np.concatenate([np.asarray(x[5:], float), ddq])

    def repeat_closed_loop(self, x, repeats: int) -> float:
        """Evaluate the compiled closed loop ``repeats`` times near x (for timing)."""
        return self.kernels.repeat_closed_loop(np.ascontiguousarray(x, float), *self.arguments, repeats)

    def _set_levels(self, levels):
        k, settings = self.kernels, self.arguments[4]
        settings[k.S_TH3_GUARD] = levels.th3_arm(self.path)
        settings[k.S_LANDING] = levels.landing
        settings[k.S_BEHIND] = levels.behind
        settings[k.S_TRIP_CHECK] = 1.0 if levels.trip_checked else 0.0

    def integrate(self, x0, t0, t_bound, levels):
        """One single-support phase from x0 at t0 until its outcome or t_bound (as
        ``ScipyIntegrator.integrate``); the pieces are one ``FastStep``."""
        self._set_levels(levels)
        code, n, node_t, node_x, node_f, guard, nfev = self.kernels.integrate_step(
            np.ascontiguousarray(x0, float), float(t0), float(t_bound), *self.arguments, *self.dop)
        self.nfev += nfev
        piece = FastStep(node_t[:n], node_x[:n].T, node_f[:n].T, guard, nfev, self.kernels)
        return OUTCOMES[code], node_x[n - 1].copy(), [piece]

    def statistics(self, pieces, grid, stride, step_index, x_origin, levels):
        """As ``ScipyIntegrator.statistics``, by ``kernels.run.sample_step`` (the levels are those
        of the last ``integrate``)."""
        piece = pieces[0]
        t_lo, t_hi, n_grid = grid
        y, f = np.ascontiguousarray(piece.y.T), np.ascontiguousarray(piece.f.T)
        stats, rows = self.kernels.sample_step(piece.t, y, f, piece.t.size, t_lo, t_hi, n_grid, stride,
                                               step_index, x_origin, *self.arguments)
        return stats, (rows if stride else None)
