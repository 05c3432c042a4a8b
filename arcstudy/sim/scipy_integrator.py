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

from scipy.optimize import brentq

from ..model.biped import B
from .outcomes import TH3_LIMIT, start_margins

#: Interior instants of each accepted step at which the contact inequalities are sampled between its
#: ends, as the compiled kernel's ``N_DIP`` (``kernels.step.contact_dips``).
N_DIP = 4


def hermite_state(t0, x0, f0, t1, x1, f1, t):
    """The quintic Hermite of q through (q, q', q'') at both ends, at t: the state [q, q'] and its
    derivative [q', q''] (``kernels.dop853.hermite_accelerations``)."""
    h = t1 - t0
    s = (t - t0) / h
    s2, s3 = s * s, s * s * s
    s4, s5 = s3 * s, s3 * s2
    q0, v0, a0 = x0[:5], x0[5:], f0[5:]
    q1, v1, a1 = x1[:5], x1[5:], f1[5:]
    b = (1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5, s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5,
         0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5, 10.0 * s3 - 15.0 * s4 + 6.0 * s5,
         -4.0 * s3 + 7.0 * s4 - 3.0 * s5, 0.5 * s3 - s4 + 0.5 * s5)
    d = (-30.0 * s2 + 60.0 * s3 - 30.0 * s4, 1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4,
         s - 4.5 * s2 + 6.0 * s3 - 2.5 * s4, 30.0 * s2 - 60.0 * s3 + 30.0 * s4,
         -12.0 * s2 + 28.0 * s3 - 15.0 * s4, 1.5 * s2 - 4.0 * s3 + 2.5 * s4)
    c = (-60.0 * s + 180.0 * s2 - 120.0 * s3, -36.0 * s + 96.0 * s2 - 60.0 * s3,
         1.0 - 9.0 * s + 18.0 * s2 - 10.0 * s3, 60.0 * s - 180.0 * s2 + 120.0 * s3,
         -24.0 * s + 84.0 * s2 - 60.0 * s3, 3.0 * s - 12.0 * s2 + 10.0 * s3)
    hh = h * h

    def combine(w, scale):
        return (w[0] * q0 + h * w[1] * v0 + hh * w[2] * a0 + w[3] * q1 + h * w[4] * v1 + hh * w[5] * a1) / scale
    q, dq, ddq = combine(b, 1.0), combine(d, h), combine(c, hh)
    return np.concatenate([q, dq]), np.concatenate([dq, ddq])


def dip_bracket(margin, t0, t1, g0, g1):
    """The earliest bracket of [t0, t1] where ``margin(t)`` (sampled on the step's quintic Hermite)
    goes to or below zero, positive at both ends: N_DIP interior samples, then the parabola through
    the lowest one and its neighbours (``kernels.step.contact_dips``). (a, b) or None."""
    step = (t1 - t0) / (N_DIP + 1)
    vals = [g0]
    for j in range(1, N_DIP + 1):
        v = margin(t0 + j * step)
        if not v > 0.0:
            return t0 + (j - 1) * step, t0 + j * step
        vals.append(v)
    vals.append(g1)
    j = 1 + int(np.argmin(vals[1:N_DIP + 1]))
    before, low, after = vals[j - 1], vals[j], vals[j + 1]
    curvature = before - 2.0 * low + after
    if not (low <= before and low <= after and curvature > 0.0):
        return None
    at = t0 + (j + 0.5 * (before - after) / curvature) * step
    if not margin(at) > 0.0:
        return t0 + (j - 1) * step, at
    return None


class _Truncated:
    """A phase cut short at ``t_end`` (a contact inequality's root between two accepted steps)."""

    def __init__(self, sol, t_end):
        keep = sol.t < t_end
        self.t = np.append(sol.t[keep], t_end)
        self.y = np.column_stack([sol.y[:, keep], sol.sol(t_end)])
        self.sol = sol.sol
        self.status = 1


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
            # NaN too: end the step, as the compiled integrator does (``kernels.step.integrate_step``)
            raise _NotFinite
        return out

    def _margins(self, x, dx=None):
        """(R_y, mu R_y - |R_x|) at the state x [N]: from the closed loop, or with dx = [q', q'']
        given (an interpolant's); the second is +1 with infinite friction."""
        q, dq = x[:5], x[5:]
        r = self.closed_loop(q, dq)[2] if dx is None else self.biped.ground_reaction(q, dq, dx[5:])
        return r[1], (self.friction * r[1] - abs(r[0]) if math.isfinite(self.friction) else 1.0)

    def _first_dip(self, sol):
        """(time, outcome) of the earliest root of a contact inequality (lift_off, slip) between two
        accepted steps of ``sol`` that a sign change at their ends does not show, or None; the
        root is found on the dense output (``kernels.step.integrate_step`` does the same)."""
        kinds = ((0, "lift_off"),) + (((1, "slip"),) if math.isfinite(self.friction) else ())
        ts, ys = sol.t, sol.y
        fs = [np.concatenate([y[5:], self.closed_loop(y[:5], y[5:])[1]]) for y in ys.T]
        gs = [self._margins(y) for y in ys.T]
        for i in range(len(ts) - 1):
            found = []
            for k, name in kinds:
                if not (gs[i][k] > 0.0 and gs[i + 1][k] > 0.0):
                    continue

                def sampled(t, k=k, i=i):
                    x, dx = hermite_state(ts[i], ys[:, i], fs[i], ts[i + 1], ys[:, i + 1], fs[i + 1], t)
                    return self._margins(x, dx)[k]

                bracket = dip_bracket(sampled, ts[i], ts[i + 1], gs[i][k], gs[i + 1][k])
                if bracket is None:
                    continue

                def exact(t, k=k):
                    return self._margins(sol.sol(t))[k]
                a, b = bracket
                fa = gs[i][k] if a == ts[i] else exact(a)
                fb = exact(b)
                if not fa > 0.0:
                    a, b, fa, fb = ts[i], a, gs[i][k], fa
                elif not fb <= 0.0:
                    continue
                root = b if fb == 0.0 else brentq(exact, a, b, xtol=1e-15, rtol=1e-15)
                found.append((root, name))
            if found:
                return min(found)
        return None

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
        dip = self._first_dip(sol)
        if dip is not None:
            return _Truncated(sol, dip[0]), dip[1]
        if sol.status == -1:
            return sol, "integration_failed"
        if sol.status == 0:
            return sol, "no_touchdown"
        fired = [n for n, te in zip(names, sol.t_events) if len(te)]
        return sol, "no_touchdown" if fired[0] == "no_touchdown_rising" else fired[0]

    def _start_failure(self, x0):
        """The outcome of a limit that already fails at the step's first instant (D330), or None.

        ``solve_ivp``'s events see crossings only: a normal force below zero just after the impact,
        a ground reaction outside the friction cone, th3' > 0 or |th3| past pi/2 would never cross,
        and the step would go on. Checked in the order lift_off, slip, rocked_back, no_touchdown.
        """
        q, dq = x0[:5], x0[5:]
        margins = start_margins(q, dq, self.closed_loop(q, dq)[2], self.friction)
        return next((outcome for outcome, margin in margins.items() if margin < 0.0), None)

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
        failed = self._start_failure(x0)
        if failed is not None:  # the step ends where it starts, as the compiled kernel's START_CHECKS
            return failed, x0.copy(), [_Constant(t0, x0)]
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
        instant and the last; ``stride`` 0: none), as ``kernels.run.sample_step``.

        Returns
        -------
        (tracking, min_normal_force, max_friction_ratio, clearance, below_time), rows (m, 26) or None
        """
        t_lo, t_hi, n = grid
        ts = np.linspace(t_lo, t_hi, n + 1)
        tracking, min_ry, max_ratio, min_height, below, previous = 0.0, math.inf, 0.0, math.inf, 0.0, math.nan
        step = (t_hi - t_lo) / n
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
                over = float(height) - levels.under(q[4])
                min_height = min(min_height, over)
                if j > 1 and (over < 0.0 or previous < 0.0):  # as kernels.run.sample_step
                    if over < 0.0 and previous < 0.0:
                        below += step
                    elif over < 0.0:
                        below += step * over / (over - previous)
                    else:
                        below += step * previous / (previous - over)
                previous = over
            if stride and (j % stride == 0 or j == n):
                com = biped.com(q)
                rows.append((ti, step_index, *q, *dq, *torques, com[0] + x_origin, com[1],
                             -R * q[4] + x_origin, reaction[0], reaction[1], height, *e))
        return (tracking, min_ry, max_ratio, min_height, below), (np.array(rows, float) if stride else None)
