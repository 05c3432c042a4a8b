"""The full-order hybrid simulation, compiled: same physics, events and results as ``hybrid``.

``FastSimulator`` takes the arguments of ``hybrid.Simulator`` and keeps its contract (``run`` returns
the same ``SimulationResult`` with the same ``StepRecord`` fields, statuses, reasons and trajectory
columns; ``step`` serves ``analysis.floquet.step_map``). What differs is underneath: the closed loop
and a DOP853 integrator with scipy's coefficients and step-size control run as numba kernels
(``sim/fast_kernels.py``, compiled and cached by ``model.jit``), about a hundred times faster than
``solve_ivp`` calling Python.

Events are those of ``Simulator.step``: a guard phase until th3 has gone ``GUARD_FRACTION`` of the
way through the step, then touchdown (swing-foot height crossing zero downward); terminal everywhere:
th3' crossing zero upward (rocked_back), R_y crossing zero downward (lift_off), the friction cone
(slip, with finite friction), |th3| past pi/2 or the swing foot turning upward (no_touchdown), and the time budget.
An event's time is not read off an interpolant: the step is redone from its start with the step
size that puts the event function at zero (secant iteration to 1e-12 of its scale), so the
pre-impact state is a genuine eighth-order step.

Per-step statistics and trajectory samples come from the same equispaced instants as the reference,
evaluated on a Hermite interpolant of degree 11 through six neighbouring accepted steps (x and x' at
each), at least as accurate as DOP853's own dense output (no extra evaluations).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.jit import dop853_arrays, load_kernels
from .hybrid import (FLAT, GUARD_FRACTION, TRAJECTORY_COLUMNS, SimulationResult, Simulator, StepRecord,
                     failure_reason, ground_levels, scuff_reason)

__all__ = ["FastSimulator", "FastStep", "SimulationResult", "StepRecord", "TRAJECTORY_COLUMNS"]

_OUTCOMES = ("rocked_back", "lift_off", "slip", "touchdown", "no_touchdown", "no_touchdown", "no_touchdown",
             "integration_failed", "trip")


@dataclass
class FastStep:
    """The accepted steps of one integrated single-support phase (what ``pieces`` are in hybrid).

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
    """

    t: np.ndarray
    y: np.ndarray
    f: np.ndarray
    guard_index: int
    nfev: int
    _kernels: object = None

    def sol(self, t):
        """State(s) at time(s) t in [t[0], t[-1]], from the degree-11 Hermite interpolant of the nodes."""
        ts = np.atleast_1d(np.asarray(t, float))
        order = np.argsort(ts)
        out = np.empty((ts.size, 10))
        out[order] = self._kernels.interpolate(self.t, np.ascontiguousarray(self.y.T),
                                                np.ascontiguousarray(self.f.T), self.t.size, ts[order])
        return out[0] if np.ndim(t) == 0 else out.T


class FastSimulator(Simulator):
    """Compiled closed-loop hybrid simulator; the constructor is that of ``hybrid.Simulator``.

    Parameters
    ----------
    biped, path, gains, friction, rtol, atol, sample_rate, max_step_time, ground_tolerance, torque_free
        As ``hybrid.Simulator`` (rtol, atol: tolerances of the DOP853 integration).

    Notes
    -----
    The first simulator of a process loads the compiled kernels from the cache directory (about a
    second), or compiles them when the cache is cold (about 20 s, once per cache directory).
    """

    def __post_init__(self):
        super().__post_init__()
        self._kern, self.kernel_info = load_kernels()
        self._dop = dop853_arrays()
        path = self.path
        span = path.th3_i - path.th3_f
        k = self._kern
        settings = np.zeros(k.S_SIZE)
        settings[k.S_TORQUE_FREE] = 1.0 if self.torque_free else 0.0
        settings[k.S_FRICTION] = self.friction
        settings[k.S_MASS] = self.biped.total_mass
        settings[k.S_GRAVITY] = self.biped.robot.gravity
        settings[k.S_TH3_GUARD] = path.th3_i - GUARD_FRACTION * span
        settings[k.S_RTOL] = self.rtol
        settings[k.S_ATOL] = self.atol
        self._settings = settings
        self._p = np.ascontiguousarray(self.biped.p, float)
        self._coeffs = np.ascontiguousarray(path.coeffs, float)
        self._kp = np.ascontiguousarray(self.controller.kp, float)
        self._kd = np.ascontiguousarray(self.controller.kd, float)

    # --- closed loop ------------------------------------------------------------------------
    def closed_loop(self, q, dq):
        """(torques, q'', ground reaction) at a state, from the compiled kernel."""
        x = np.concatenate([np.asarray(q, float), np.asarray(dq, float)])
        return self._kern.closed_loop_outputs(x, self._p, self._coeffs, self._kp, self._kd, self._settings)

    def rhs(self, _t, x):
        self.nfev += 1
        _, ddq, _ = self.closed_loop(x[:5], x[5:])
        return np.concatenate([np.asarray(x[5:], float), ddq])

    # --- one step ------------------------------------------------------------------------------
    def _set_levels(self, levels):
        k, settings = self._kern, self._settings
        settings[k.S_TH3_GUARD] = levels.th3_arm(self.path)
        settings[k.S_LANDING] = levels.landing
        settings[k.S_BEHIND] = levels.behind
        settings[k.S_TRIP_CHECK] = 1.0 if levels.trip_checked else 0.0

    def _integrate(self, x0, t0, levels=FLAT):
        x0 = np.ascontiguousarray(x0, float)
        self._set_levels(levels)
        out = self._kern.integrate_step(x0, float(t0), float(t0) + self.max_step_time, self._p,
                                        self._coeffs, self._kp, self._kd, self._settings, *self._dop)
        code, n, node_t, node_x, node_f, guard, nfev = out
        self.nfev += nfev
        return code, n, node_t, node_x, node_f, guard, nfev

    def step(self, x0, t0=0.0, levels=None):
        """Integrate one single-support phase from x0 (step frame).

        Returns
        -------
        outcome : str
            ``"touchdown"`` or a failure reason.
        message : str
            Why the integration stopped when that is not an event (timeout, failure), else "".
        x_pre : ndarray (10,)
            The state at the end.
        pieces : list of one FastStep
            The accepted steps, for sampling (``pieces[-1].t[-1]`` is the end time, as in hybrid).
        """
        levels = FLAT if levels is None else levels
        code, n, node_t, node_x, node_f, guard, nfev = self._integrate(x0, t0, levels)
        piece = FastStep(node_t[:n], node_x[:n].T, node_f[:n].T, guard, nfev, self._kern)
        x_end = node_x[n - 1].copy()
        return _OUTCOMES[code], self._message(code, levels, x_end), x_end, [piece]

    def _message(self, code, levels, x_end):
        k = self._kern
        if code == k.OUT_TIMEOUT:
            return f"no touchdown within max_step_time = {self.max_step_time:g} s"
        if code == k.OUT_FAILED:
            return "Required step size is less than spacing between numbers."
        if code == k.OUT_TRIP:
            return levels.trip_reason(float(self.biped.swing_foot(x_end[:5])[1]))
        if code == k.EV_FOOT_RISES:
            return levels.rise_reason(float(self.biped.swing_foot(x_end[:5])[1]))
        return ""

    # --- many steps ----------------------------------------------------------------------------
    def run(self, q0, dq0, steps: int, record=True, ground=None) -> SimulationResult:
        """Simulate up to ``steps`` steps from a state just after an impact (step frame); the
        arguments are those of ``hybrid.Simulator.run``."""
        x = np.concatenate([np.asarray(q0, float), np.asarray(dq0, float)])
        t, x_origin, y_origin = 0.0, 0.0, 0.0
        records, blocks = [], []
        status, reason = "ok", ""
        biped = self.biped
        R = biped.robot.radius
        levels = FLAT
        for k in range(steps):
            levels = ground_levels(ground, k, levels)
            xi_start = self.xi(x[:5], x[5:])
            code, n, node_t, node_x, node_f, _guard, _ = self._integrate(x, t, levels)
            outcome = _OUTCOMES[code]
            x_pre = node_x[n - 1].copy()
            t_next = float(node_t[n - 1])
            stats, rows = self._statistics(node_t, node_x, node_f, n, k, x_origin, record)
            if rows is not None and len(rows):
                blocks.append(rows)
            failure = None
            if outcome != "touchdown":
                failure = outcome, failure_reason(outcome, self._message(code, levels, x_pre), x_pre)
            elif stats[3] < -self.ground_tolerance:
                failure = "trip", scuff_reason(stats[3])
            if failure is not None:
                status, reason = failure
                records.append(StepRecord(k, t, t_next - t, xi_start, math.nan, x_pre[4], x_pre[9],
                                          stats[0], stats[1], stats[2], "", x_origin, status, reason,
                                          levels.landing, y_origin))
                break
            q_pre, dq_pre = x_pre[:5], x_pre[5:]
            xi_pre = self.xi(q_pre, dq_pre)
            imp = biped.impact(q_pre, dq_pre, friction=self.friction)
            records.append(StepRecord(k, t, t_next - t, xi_start, xi_pre, q_pre[4], dq_pre[4],
                                      stats[0], stats[1], stats[2], imp.case, x_origin,
                                      "ok" if imp.admissible else "impact_inadmissible", imp.reason,
                                      levels.landing, y_origin))
            if not imp.admissible:
                status, reason = "impact_inadmissible", imp.reason
                break
            # new frame: the new contact point sits at -R th3_new, on the level just landed on
            contact_new = biped.swing_foot(q_pre)[0]
            x_origin += contact_new + R * imp.q[4]
            y_origin += levels.landing
            x = np.concatenate([imp.q, imp.dq])
            t = t_next
        trajectory = {}
        if record:
            rows = np.concatenate(blocks) if blocks else np.empty((0, len(TRAJECTORY_COLUMNS)))
            trajectory = {c: rows[:, i].copy() for i, c in enumerate(TRAJECTORY_COLUMNS)}
        return SimulationResult(records, trajectory, status, reason, (x[:5], x[5:]), self.nfev)

    def _statistics(self, node_t, node_x, node_f, n, k, x_origin, record):
        """(tracking, min R_y, max |R_x|/R_y, min swing height) over the step, and trajectory rows."""
        t_lo, t_hi = float(node_t[0]), float(node_t[n - 1])
        check_rate = max(self.sample_rate, 200.0)
        n_grid = max(int((t_hi - t_lo) * check_rate), 20)
        stride = max(1, int(round(check_rate / self.sample_rate))) if (record and self.sample_rate > 0) else 0
        stats, rows = self._kern.sample_step(node_t, node_x, node_f, n, t_lo, t_hi, n_grid, stride, k,
                                             x_origin, self._p, self._coeffs, self._kp, self._kd,
                                             self._settings)
        return stats, (rows if stride else None)
