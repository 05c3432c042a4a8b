"""The reference integrator: the closed loop in Python, one step by ``scipy.integrate.solve_ivp``.

DOP853 with terminal, direction-aware events, in two phases (D14): until th3 reaches the arming
angle with no touchdown test (the swing foot leaves the ground at the start of a step and grazes
it), then until the swing foot's lowest point comes down to the landing level. Slow (Python calls
every right-hand side) and plain: the compiled integrator (``sim.fast``) is checked against it.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from ..model.biped import B
from .outcomes import TH3_LIMIT


class _NotFinite(Exception):
    """The closed loop returned NaN or inf (raised through ``solve_ivp``, caught by ``_phase``)."""


class _Constant:
    """A piece that never started: one instant, the state it was given (``OdeResult``'s ``.t``,
    ``.y``, ``.sol``)."""

    def __init__(self, t0, x0):
        self.t, self.y = np.array([float(t0)]), np.asarray(x0, float).reshape(10, 1)

    def sol(self, t):
        return self.y[:, 0].copy() if np.ndim(t) == 0 else np.repeat(self.y, np.size(t), axis=1)


class ScipyIntegrator:
    """Integrates single-support phases of one simulator's closed loop.

    Parameters
    ----------
    biped, path, controller
        The simulator's robot, reference path and ``TrackingController``.
    friction : float
        Coulomb coefficient (inf: no slip test) [-].
    rtol, atol : float
        DOP853 tolerances.
    torque_free : bool
        Apply no torques.
    """

    name = "reference"

    def __init__(self, biped, path, controller, friction, rtol, atol, torque_free):
        self.biped, self.path, self.controller = biped, path, controller
        self.friction, self.rtol, self.atol, self.torque_free = friction, rtol, atol, torque_free
        self.nfev = 0

    def impact(self, q, dq):
        """``Biped.impact`` with the simulator's friction at both feet."""
        return self.biped.impact(q, dq, friction=self.friction)

    def xi(self, x) -> float:
        """xi = sigma^2 / 2 at the state x [(kg m^2/s)^2]."""
        return 0.5 * float(self.biped.momentum_row(x[:5]) @ x[5:]) ** 2

    def closed_loop(self, q, dq):
        """(torques, q'', ground reaction) at a state: the controller, then the plant."""
        D = self.biped.mass_matrix(q)
        H = self.biped.bias(q, dq)
        torques = np.zeros(4) if self.torque_free else self.controller.torques(q, dq, D, H)[0]
        ddq = np.linalg.solve(D, B @ torques - H)
        return torques, ddq, self.biped.ground_reaction(q, dq, ddq)

    def rhs(self, _t, x):
        self.nfev += 1
        q, dq = x[:5], x[5:]
        _, ddq, _ = self.closed_loop(q, dq)
        out = np.concatenate([dq, ddq])
        if not np.all(np.isfinite(out)):
            # solve_ivp would shrink the step on a NaN error estimate forever when its step size is
            # NaN too: end the step, as the compiled integrator does (``fast_kernels.integrate_step``)
            raise _NotFinite
        return out

    def _events(self, phase, levels):
        biped = self.biped
        landing = levels.landing
        events = {}

        def rock_back(_t, x):
            return x[9]
        rock_back.terminal, rock_back.direction = True, 1
        events["rocked_back"] = rock_back

        def lift_off(_t, x):
            return self.closed_loop(x[:5], x[5:])[2][1]
        lift_off.terminal, lift_off.direction = True, -1
        events["lift_off"] = lift_off

        if math.isfinite(self.friction):
            def slip(_t, x):
                r = self.closed_loop(x[:5], x[5:])[2]
                return self.friction * r[1] - abs(r[0])
            slip.terminal, slip.direction = True, -1
            events["slip"] = slip

        def beyond_range(_t, x):
            return TH3_LIMIT - abs(x[4])
        beyond_range.terminal, beyond_range.direction = True, -1
        events["no_touchdown"] = beyond_range

        if phase == "guard":
            th3_arm = levels.th3_arm(self.path)

            def guard(_t, x):
                return x[4] - th3_arm
            guard.terminal, guard.direction = True, -1
            events["guard"] = guard
        else:
            def touchdown(_t, x):
                return biped.swing_foot(x[:5])[1] - landing
            touchdown.terminal, touchdown.direction = True, -1
            events["touchdown"] = touchdown

            # a lowest point above the landing level: on this path the foot does not come down
            def foot_rises(_t, x):
                return biped.swing_foot_velocity(x[:5], x[5:])[1]
            foot_rises.terminal, foot_rises.direction = True, 1
            events["no_touchdown_rising"] = foot_rises
        return events

    def _phase(self, t0, x0, phase, t_bound, levels):
        events = self._events(phase, levels)
        names = list(events)
        try:
            sol = solve_ivp(self.rhs, (t0, t_bound), x0, method="DOP853", rtol=self.rtol, atol=self.atol,
                            events=[events[n] for n in names], dense_output=True)
        except _NotFinite:  # what was integrated of the phase is lost: the piece is its start
            return _Constant(t0, x0), "integration_failed"
        if sol.status == -1:
            return sol, "integration_failed"
        if sol.status == 0:
            return sol, "no_touchdown"
        fired = [n for n, te in zip(names, sol.t_events) if len(te)]
        return sol, "no_touchdown" if fired[0] == "no_touchdown_rising" else fired[0]

    def integrate(self, x0, t0, t_bound, levels):
        """One single-support phase from x0 at t0 until its outcome or t_bound.

        Returns
        -------
        outcome : str
            A name of ``sim.outcomes.OUTCOMES``.
        x_end : ndarray (10,)
        pieces : list of OdeResult
            The phases integrated (``.t``, ``.sol``), for sampling.
        """
        x0 = np.asarray(x0, float)
        if not np.all(np.isfinite(x0)):  # solve_ivp would raise: a state that is not finite ends the step
            return "integration_failed", x0.copy(), [_Constant(t0, x0)]
        pieces = []
        sol, outcome = self._phase(t0, x0, "guard", t_bound, levels)
        pieces.append(sol)
        if outcome == "guard":
            if levels.trip_checked and self.biped.swing_foot(sol.y[:5, -1])[1] < levels.landing:
                return "trip", sol.y[:, -1], pieces
            sol, outcome = self._phase(sol.t[-1], sol.y[:, -1], "touch", t_bound, levels)
            pieces.append(sol)
        return outcome, sol.y[:, -1], pieces

    def statistics(self, pieces, grid, stride, step_index, x_origin, levels):
        """Per-step statistics on the instants of ``grid`` and trajectory rows (every ``stride``-th
        instant and the last; ``stride`` 0: none), as ``fast_kernels.sample_step``.

        Returns
        -------
        (tracking, min_normal_force, max_friction_ratio, clearance), rows (m, 26) or None
        """
        t_lo, t_hi, n = grid
        ts = np.linspace(t_lo, t_hi, n + 1)
        tracking, min_ry, max_ratio, min_height = 0.0, math.inf, 0.0, math.inf
        guard_end = pieces[0].t[-1]
        biped = self.biped
        R = biped.robot.radius
        rows = []
        for j, ti in enumerate(ts):
            sol = pieces[0] if (ti <= guard_end or len(pieces) == 1) else pieces[1]
            xi = sol.sol(ti)
            q, dq = xi[:5], xi[5:]
            e, _ = self.controller.errors(q, dq)
            tracking = max(tracking, float(np.max(np.abs(e))))
            torques, ddq, reaction = self.closed_loop(q, dq)
            min_ry = min(min_ry, float(reaction[1]))
            if reaction[1] > 0:
                max_ratio = max(max_ratio, abs(reaction[0]) / reaction[1])
            height = biped.swing_foot(q)[1]
            # skip the first instants, where the old stance foot leaves the ground from height 0,
            # and the touchdown instant itself
            if 0 < j < n:
                min_height = min(min_height, float(height) - levels.under(q[4]))
            if stride and (j % stride == 0 or j == n):
                com = biped.com(q)
                rows.append((ti, step_index, *q, *dq, *torques, com[0] + x_origin, com[1],
                             -R * q[4] + x_origin, reaction[0], reaction[1], height, *e))
        return (tracking, min_ry, max_ratio, min_height), (np.array(rows, float) if stride else None)
