"""Full-order hybrid simulation of the controlled biped (five DoF, impacts, leg swap).

Each step is integrated with ``scipy.integrate.solve_ivp`` in two phases: first until th3 has gone
``GUARD_FRACTION`` of the way through the step, with no touchdown event (the swing foot leaves the
ground at the start of a step and grazes it); then until the swing foot's lowest point comes down
to the level it lands on (a terminal event with direction). Step k may land on ground ``h_k`` above
its stance foot's (``run(..., ground=...)``, ``GroundLevels``); the frame moves with the stance
foot. What a real robot would run into ends the run with a named reason; a failed run is a result
(``SimulationResult.status``), never an exception.

Failure reasons: ``rocked_back`` (th3' reverses: the step is not completed), ``lift_off`` (vertical
ground reaction <= 0), ``slip`` (friction cone left, finite friction only), ``trip`` (the swing foot
below the level it is about to land on at th3 = 0, or below the ground under it during the step),
``no_touchdown`` (none within ``max_step_time``, |th3| past pi/2, or the swing foot turning upward
above its level), ``impact_inadmissible``, and ``integration_failed`` (the model broke down).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from ..control.reference import Q_H, Q_TH3, ReferencePath, configuration, path_inertia
from ..control.tracking import Gains, TrackingController
from ..model.biped import B, Biped

GUARD_FRACTION = 0.3
#: |th3| past which a step without touchdown is given up as ``no_touchdown`` [rad].
TH3_LIMIT = 0.5 * math.pi
#: Depth the swing foot may dip below the ground before it counts as scuffing [m].
GROUND_TOLERANCE = 1e-6
#: Default integration tolerances (DOP853); the map agreement tests need 1e-10.
DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-10


@dataclass
class StepRecord:
    """One simulated step. Angles in rad, speeds in rad/s, xi in (kg m^2/s)^2, times in s."""

    step: int
    t_start: float
    duration: float
    xi_start: float
    xi_pre: float
    th3_pre: float
    dth3_pre: float
    tracking_error: float
    min_normal_force: float
    max_friction_ratio: float
    impact_case: str
    x_origin: float
    status: str
    reason: str = ""
    #: Height of the level this step lands on, relative to its stance foot's ground [m].
    ground_height: float = 0.0
    #: Height of this step's stance ground above the first step's [m] (x_origin's companion).
    y_origin: float = 0.0


@dataclass
class SimulationResult:
    """Per-step records, the sampled trajectory and how the run ended."""

    steps: list
    trajectory: dict
    status: str
    reason: str
    final_state: tuple = None
    rhs_evaluations: int = 0

    @property
    def success(self) -> bool:
        return self.status == "ok"


@dataclass
class Simulator:
    """Closed-loop hybrid simulator for one robot and designed reference path.

    Parameters
    ----------
    biped, path : Biped, ReferencePath
    gains : Gains
    friction : float
        Coulomb coefficient for the stance foot and the impacts (inf = no limit) [-].
    rtol, atol : float
        Tolerances of the DOP853 integration.
    sample_rate : float
        Trajectory samples per simulated second [Hz] (0 = record no trajectory).
    max_step_time : float
        A step that lasts longer is stopped as ``no_touchdown`` [s].
    ground_tolerance : float
        Depth the swing foot may dip below the ground before the run stops [m].
    torque_free : bool
        Apply no torques (the unforced robot: for checking conservation of energy).
    """

    biped: Biped
    path: ReferencePath
    gains: Gains = field(default_factory=Gains)
    friction: float = math.inf
    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    sample_rate: float = 200.0
    max_step_time: float = 10.0
    ground_tolerance: float = GROUND_TOLERANCE
    torque_free: bool = False

    def __post_init__(self):
        self.controller = TrackingController(self.biped, self.path, self.gains)
        self.nfev = 0

    # --- closed loop ------------------------------------------------------------------------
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
        return np.concatenate([dq, ddq])

    def xi(self, q, dq):
        """xi = sigma^2 / 2, sigma = angular momentum about the stance contact point."""
        return 0.5 * float(self.biped.momentum_row(q) @ dq) ** 2

    # --- one step ------------------------------------------------------------------------------
    def _events(self, phase, levels):
        path, biped = self.path, self.biped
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
            th3_arm = levels.th3_arm(path)

            def guard(_t, x):
                return x[4] - th3_arm
            guard.terminal, guard.direction = True, -1
            events["guard"] = guard
        else:
            def touchdown(_t, x):
                return biped.swing_foot(x[:5])[1] - landing
            touchdown.terminal, touchdown.direction = True, -1
            events["touchdown"] = touchdown

            def foot_rises(_t, x):
                return biped.swing_foot_velocity(x[:5], x[5:])[1]
            foot_rises.terminal, foot_rises.direction = True, 1
            events["foot_rises"] = foot_rises
        return events

    def _phase(self, t0, x0, phase, t_end, levels):
        events = self._events(phase, levels)
        names = list(events)
        sol = solve_ivp(self.rhs, (t0, t_end), x0, method="DOP853", rtol=self.rtol, atol=self.atol,
                        events=[events[n] for n in names], dense_output=True)
        if sol.status == -1:
            return sol, "integration_failed", sol.message
        if sol.status == 0:
            return sol, "no_touchdown", f"no touchdown within max_step_time = {self.max_step_time:g} s"
        fired = [n for n, te in zip(names, sol.t_events) if len(te)]
        return sol, fired[0], ""

    def step(self, x0, t0=0.0, levels=None):
        """Integrate one single-support phase from x0 (step frame).

        Parameters
        ----------
        x0 : array_like (10,)
            State just after the previous impact.
        t0 : float
            Start time [s].
        levels : GroundLevels, optional
            The ground the swing foot leaves and lands on (default: flat).

        Returns
        -------
        outcome : str
            ``"touchdown"`` or a failure reason.
        message : str
            Why the step stopped, when the outcome's name does not say it all (else "").
        x_pre : ndarray (10,)
            The state at the end.
        pieces : list of OdeSolution-bearing results, for sampling.
        """
        levels = FLAT if levels is None else levels
        t_end = t0 + self.max_step_time
        pieces = []
        sol, outcome, message = self._phase(t0, np.asarray(x0, float), "guard", t_end, levels)
        pieces.append(sol)
        if outcome == "guard":
            if levels.trip_checked:
                height = float(self.biped.swing_foot(sol.y[:5, -1])[1])
                if height < levels.landing:
                    return "trip", levels.trip_reason(height), sol.y[:, -1], pieces
            sol, outcome, message = self._phase(sol.t[-1], sol.y[:, -1], "touch", t_end, levels)
            pieces.append(sol)
            if outcome == "foot_rises":
                height = float(self.biped.swing_foot(sol.y[:5, -1])[1])
                outcome, message = "no_touchdown", levels.rise_reason(height)
        return outcome, message, sol.y[:, -1], pieces

    # --- many steps ----------------------------------------------------------------------------
    def run(self, q0, dq0, steps: int, record=True, ground=None) -> SimulationResult:
        """Simulate up to ``steps`` steps from a state just after an impact (step frame).

        Parameters
        ----------
        q0, dq0 : array_like (5,)
            State just after an impact [m, m, rad, rad, rad] and its rates.
        steps : int
            Steps to simulate.
        record : bool
            Sample the trajectory (at ``sample_rate``).
        ground : sequence of float, optional
            Step k lands on flat ground at height ``ground[k]`` above its stance foot's ground [m]
            (> 0 a step up); steps after the list land on level ground.
        """
        x = np.concatenate([np.asarray(q0, float), np.asarray(dq0, float)])
        t, x_origin, y_origin = 0.0, 0.0, 0.0
        records, samples = [], []
        status, reason = "ok", ""
        levels = FLAT
        for k in range(steps):
            levels = ground_levels(ground, k, levels)
            xi_start = self.xi(x[:5], x[5:])
            outcome, message, x_pre, pieces = self.step(x, t, levels)
            stats = self._step_statistics(pieces, k, x_origin, samples if record else None, levels)
            t_end = pieces[-1].t[-1]
            failure = None
            if outcome != "touchdown":
                failure = outcome, failure_reason(outcome, message, x_pre)
            elif stats["min_height"] < -self.ground_tolerance:
                failure = "trip", scuff_reason(stats["min_height"])
            if failure is not None:
                status, reason = failure
                records.append(StepRecord(k, t, t_end - t, xi_start, math.nan, x_pre[4], x_pre[9],
                                          stats["tracking"], stats["min_ry"], stats["max_ratio"], "",
                                          x_origin, status, reason, levels.landing, y_origin))
                break
            q_pre, dq_pre = x_pre[:5], x_pre[5:]
            xi_pre = self.xi(q_pre, dq_pre)
            imp = self.biped.impact(q_pre, dq_pre, friction=self.friction)
            records.append(StepRecord(k, t, t_end - t, xi_start, xi_pre, q_pre[4], dq_pre[4],
                                      stats["tracking"], stats["min_ry"], stats["max_ratio"], imp.case,
                                      x_origin, "ok" if imp.admissible else "impact_inadmissible",
                                      imp.reason, levels.landing, y_origin))
            if not imp.admissible:
                status, reason = "impact_inadmissible", imp.reason
                break
            # new frame: the new contact point sits at -R th3_new, on the level just landed on
            R = self.biped.robot.radius
            contact_new = self.biped.swing_foot(q_pre)[0]
            x_origin += contact_new + R * imp.q[4]
            y_origin += levels.landing
            x = np.concatenate([imp.q, imp.dq])
            t = t_end
        trajectory = _stack(samples) if record else {}
        return SimulationResult(records, trajectory, status, reason, (x[:5], x[5:]), self.nfev)

    def _step_statistics(self, pieces, k, x_origin, samples, levels=None):
        """Tracking error, ground reaction extremes and swing-foot clearance over a step.

        The clearance is the swing foot's height above the ground under it (``levels``), lowest
        over the step away from its two ends [m].
        """
        levels = FLAT if levels is None else levels
        t_lo, t_hi = pieces[0].t[0], pieces[-1].t[-1]
        check_rate = max(self.sample_rate, 200.0)
        n = max(int((t_hi - t_lo) * check_rate), 20)
        ts = np.linspace(t_lo, t_hi, n + 1)
        stride = max(1, int(round(check_rate / self.sample_rate))) if self.sample_rate > 0 else 0
        tracking, min_ry, max_ratio, min_height = 0.0, math.inf, 0.0, math.inf
        guard_end = pieces[0].t[-1]
        biped = self.biped
        R = biped.robot.radius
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
            if samples is not None and stride and (j % stride == 0 or j == n):
                com = biped.com(q)
                samples.append((ti, k, *q, *dq, *torques, com[0] + x_origin, com[1],
                                -R * q[4] + x_origin, reaction[0], reaction[1], height, *e))
        return {"tracking": tracking, "min_ry": min_ry, "max_ratio": max_ratio, "min_height": min_height}


_REASONS = {
    "lift_off": "the vertical ground reaction fell to zero: the stance foot lifts off",
    "slip": "the ground reaction left the friction cone: the stance foot slips",
    "no_touchdown": "|th3| passed pi/2 without touchdown",
}


def failure_reason(outcome: str, message: str, x_end) -> str:
    """The reason of a step that ended without touchdown, in words."""
    if message:
        return message
    if outcome == "rocked_back":
        return f"th3' reversed at th3 = {x_end[4]:.4f} rad: the step is not completed"
    return _REASONS.get(outcome, outcome)


def scuff_reason(clearance: float) -> str:
    return f"the swing foot went {-clearance:.2e} m below the ground"


@dataclass(frozen=True)
class GroundLevels:
    """The ground of one step, relative to its stance foot's ground [m].

    The swing foot leaves level ``takeoff`` (minus the previous step's height) and lands on level
    ``landing``. Up to th3 = 0 (the swing foot passing the stance leg, where the next level begins)
    it travels over the lower of the level it left and the stance level: after a step down the foot
    leaves the upper level over its edge, after a step up it comes from below (docs/decisions.md).
    """

    takeoff: float = 0.0
    landing: float = 0.0

    @property
    def behind(self) -> float:
        """Height of the ground under the swing foot while th3 > 0 [m]."""
        return min(self.takeoff, 0.0)

    @property
    def trip_checked(self) -> bool:
        """Landing above the ground the foot travels over: touchdown is armed at th3 = 0 at the
        earliest, and the foot must be above the landing level there (else ``trip``)."""
        return self.landing > self.behind

    def th3_arm(self, path) -> float:
        """th3 at which the touchdown test is switched on [rad]."""
        guard = path.th3_i - GUARD_FRACTION * (path.th3_i - path.th3_f)
        return min(guard, 0.0) if self.trip_checked else guard

    def under(self, th3: float) -> float:
        """Height of the ground under the swing foot at th3 [m]."""
        return self.behind if th3 > 0.0 else self.landing

    def rise_reason(self, height: float) -> str:
        return (f"the swing foot turned upward {height - self.landing:.3g} m above the level it is "
                f"about to land on ({self.landing:+.3g} m)")

    def trip_reason(self, height: float) -> str:
        return (f"at th3 = 0 the swing foot is {self.landing - height:.3g} m below the level it is "
                f"about to land on ({self.landing:+.3g} m)")


FLAT = GroundLevels()


def ground_levels(ground, k: int, previous: GroundLevels) -> GroundLevels:
    """The levels of step k: it lands on ``ground[k]`` (0 past the list) and leaves the level the
    previous step landed on (seen from the new stance foot, minus that step's height)."""
    landing = float(ground[k]) if ground is not None and k < len(ground) else 0.0
    takeoff = -previous.landing if k > 0 else 0.0
    if landing == 0.0 and takeoff == 0.0:
        return FLAT
    return GroundLevels(takeoff, landing)

TRAJECTORY_COLUMNS = (
    ["t", "step"] + [f"q_{n}" for n in ("l1", "l2", "th1", "th2", "th3")]
    + [f"dq_{n}" for n in ("l1", "l2", "th1", "th2", "th3")]
    + ["torque_knee1", "torque_knee2", "torque_hip1", "torque_hip2"]
    + ["com_x", "com_y", "contact_x", "reaction_x", "reaction_y", "swing_height"]
    + ["err_h1", "err_h2", "err_h3", "err_h4"]
)


def _stack(samples):
    if not samples:
        return {c: np.empty(0) for c in TRAJECTORY_COLUMNS}
    arr = np.array(samples, float)
    return {c: arr[:, i] for i, c in enumerate(TRAJECTORY_COLUMNS)}


def simulator_class(engine: str = "fast"):
    """``Simulator`` (scipy reference) or ``FastSimulator`` (numba), by name."""
    if engine == "reference":
        return Simulator
    if engine == "fast":
        from .fast import FastSimulator  # imports numba: only when asked for
        return FastSimulator
    raise ValueError(f"unknown simulation engine {engine!r}; expected 'fast' or 'reference'")


def cycle_start_state(biped: Biped, path: ReferencePath, xi_pre: float,
                      xi_scale: float = 1.0, h_error=None, dh_error=None):
    """A state just after impact on (or near) the path.

    Parameters
    ----------
    xi_pre : float
        Pre-impact xi of the previous step (e.g. the cycle's xi_c) [(kg m^2/s)^2].
    xi_scale : float
        Multiplies the post-impact xi (a speed perturbation) [-].
    h_error, dh_error : array_like (4,), optional
        Added to the outputs [rad, rad, m, m] and their rates, an off-path perturbation.
    """
    th3 = path.th3_i
    I_sigma = path_inertia(biped, path, th3)
    delta_sigma = I_sigma * path.delta_th3 / path_inertia(biped, path, path.th3_f)
    xi_start = xi_scale * delta_sigma ** 2 * xi_pre
    w = -math.sqrt(2.0 * xi_start) / I_sigma
    h = path.h(th3) + (np.zeros(4) if h_error is None else np.asarray(h_error, float))
    q = configuration(h, th3)
    dh = path.h(th3, 1) * w + (np.zeros(4) if dh_error is None else np.asarray(dh_error, float))
    dq = Q_H @ dh + Q_TH3 * w
    return q, dq
