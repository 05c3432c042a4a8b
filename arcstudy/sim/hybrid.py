"""Full-order hybrid simulation of the controlled biped (five DoF, impacts, leg swap).

``Simulator`` runs the hybrid loop: it integrates a single-support phase, checks the swing foot's
clearance, applies the impact map and moves the frame to the new stance foot, step after step. The
loop lives once, in the compiled kernel ``run_steps`` (``sim/kernels/run.py``; docs/decisions
D311): every run of the fast engine, the studies' engine, goes through it, in one call, or one
step per call where a step controller chooses each step's path (``analysis.stepping``).
``Simulator.reference_run`` is the independent reference: the same sequence written in Python over
an integrator's single-step calls, which the scipy reference engine (``engine="reference"``,
``sim.scipy_integrator``: ``solve_ivp`` calling the closed loop in Python) runs on, and which the
tests run against ``run_steps``. Each step is integrated in two phases: until th3 reaches the arming angle
(``GUARD_FRACTION`` of the step, or th3 = 0 on a step up), with no touchdown test (the swing foot
leaves the ground at the start of a step and grazes it); then until the swing foot's lowest point
comes down to the level it lands on. Step k may land on ground ``h_k`` above its stance foot's
(``run(..., ground=...)``, ``sim.ground``); the frame moves with the stance foot.

What a real robot would run into ends the run with a named outcome (``sim.outcomes``): a failed run
is a result (``SimulationResult.status``), never an exception. ``rocked_back`` (th3' reverses: the
step is not completed), ``lift_off`` (vertical ground reaction <= 0, found between the integrator's
samples too), ``fell_forward`` (the same, or |th3| past pi/2, with the stance leg past the cycle's
step end th3_f), ``slip`` (friction cone left, finite friction only), ``trip`` (the swing foot
below the level it is about to land on at th3 = 0: it strikes the riser ahead), ``scuff`` (the
swing foot below the ground under or behind it during the step, deeper than ``ground_tolerance``,
the studies' ``scuff_tolerance``), ``no_touchdown`` (none within ``max_step_time``,
|th3| past pi/2, or the swing foot turning upward above its level), ``impact_inadmissible``, and
``integration_failed`` (the model broke down). With a drop's edge at an x (``edge``, fast engine):
``off_edge`` (the stance foot rolled past the upper tread's edge before the impact) and ``dig`` (the
foot leaving the upper tread went into it before passing its edge).

Disturbances (``run``'s and ``walks``' ``push``, ``noise``, ``plant``; ``torque_limit``): a horizontal
impulse at the hip at each step's start (the trailing foot, still at the ground then, takes a normal
impulse where the push would drive it into the ground), sensor offsets on the measured th3 and rates held through
each step, a plant whose parameters differ from the controller's model, and saturated torques. The
push works in both loops; the others need the compiled one (fast engine, no step controller).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..control.reference import Q_H, Q_TH3, ReferencePath, configuration, path_inertia
from ..control.tracking import Gains, TrackingController
from ..model.biped import CONTACT_MODES, LEGACY_CASES, Biped
from .ground import FLAT, GUARD_FRACTION, GroundLevels, ground_levels
from .outcomes import OK, OUTCOMES, fell_forward, fell_forward_reason, not_finite_reason, reason, scuff_reason

__all__ = ["DEFAULT_ATOL", "DEFAULT_RTOL", "ENGINES", "GUARD_FRACTION", "GROUND_TOLERANCE", "GroundLevels",
           "SimulationResult", "Simulator", "StepRecord", "TRAJECTORY_COLUMNS", "cycle_start_state",
           "simulator_class"]

#: Depth the swing foot may dip below the ground before it counts as scuffing [m].
GROUND_TOLERANCE = 1e-6
#: Default integration tolerances (DOP853); the map agreement tests need 1e-10.
DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-10
#: Engines by name.
ENGINES = ("fast", "reference")
#: Rate of the instants the per-step statistics are taken on, at least [Hz].
CHECK_RATE = 200.0
#: ``run_steps``' stride that asks for no statistics but the clearance (and no trajectory).
NO_STATISTICS = -1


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
    #: Deepest dip of the swing foot below the ground under it during the step (0: none) [m].
    scuff_depth: float = 0.0
    #: How long the swing foot was below the ground under it during the step [s].
    scuff_duration: float = 0.0


@dataclass
class SimulationResult:
    """Per-step records, the sampled trajectory and how the run ended."""

    steps: list
    trajectory: dict
    status: str
    reason: str
    final_state: tuple = None
    rhs_evaluations: int = 0
    #: The step controller's log, one entry per step begun (``analysis.stepping``); [] without one.
    control: list = field(default_factory=list)

    @property
    def success(self) -> bool:
        return self.status == OK


def _integrator(engine: str):
    if engine == "reference":
        from .scipy_integrator import ScipyIntegrator  # imports scipy.integrate (~1 s): only when asked for

        return ScipyIntegrator
    if engine == "fast":
        from .fast import CompiledIntegrator  # imports numba: only when asked for
        return CompiledIntegrator
    raise ValueError(f"unknown simulation engine {engine!r}; expected one of {', '.join(ENGINES)}")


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
        Depth the swing foot may dip below the ground under it (a graze) before the run stops as
        ``scuff`` [m]; the studies' ``scuff_tolerance``.
    torque_free : bool
        Apply no torques (the unforced robot: for checking conservation of energy).
    engine : {"fast", "reference"}
        The integrator: the compiled kernels (the default, the studies'), or scipy's ``solve_ivp``
        on the Python closed loop, the independent reference engine of the tests, ~600 times
        slower (its runs take ``reference_run``).
    step_at_a_time : bool
        Run the compiled loop one step per ``run_steps`` call even without a step controller (as a
        controlled run does); the same run bit for bit (``tests/test_compiled_loop.py``).
    step_control : StepController, optional
        Chooses the path of each step at the start and after each impact (``analysis.stepping``:
        re-timed paths, event feedback); the compiled loop then runs one step per call.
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
    engine: str = "fast"
    step_at_a_time: bool = False
    step_control: object = None
    #: Where a drop's lower level begins: "swing_crossing" (th3 = 0, D30), "trailing_contact" (the
    #: stance foot's contact at the impact) or a distance ahead of the stance foot's foothold [m].
    edge: object = "swing_crossing"
    #: Saturation of the plant's torques: None, one limit, or four [N, N, N m, N m] (knees, hips).
    torque_limit: object = None

    def __post_init__(self):
        self.controller = TrackingController(self.biped, self.path, self.gains)
        self.integrator = _integrator(self.engine)(self.biped, self.path, self.controller, self.friction,
                                                   self.rtol, self.atol, self.torque_free)
        if self.edge != "swing_crossing" or self.torque_limit is not None:
            if not hasattr(self.integrator, "set_edge"):
                raise ValueError("an edge other than swing_crossing and torque_limit need the fast engine")
        if self.edge != "swing_crossing":
            k = self.integrator.kernels
            if self.edge == "trailing_contact":
                self.integrator.set_edge(k.EDGE_TRAILING_CONTACT)
            else:
                self.integrator.set_edge(k.EDGE_DISTANCE, float(self.edge))

    def _compiled_only(self, noise, plant) -> bool:
        """Whether the run needs the compiled loop (an edge, a torque limit, sensor noise, another
        plant); raises where it cannot have it."""
        needed = (self.edge != "swing_crossing" or self.torque_limit is not None or noise is not None
                  or plant is not None)
        if needed and (self.step_control is not None or not hasattr(self.integrator, "run_steps")):
            raise ValueError("an edge other than swing_crossing, torque_limit, sensor noise and another plant "
                             "need the compiled step loop (fast engine, no step controller)")
        return needed

    def _disturbance(self, steps, push, noise, plant):
        """The compiled loop's (disturb rows, plant, controller vector) of one run."""
        disturb = None
        if push is not None or noise is not None:
            disturb = np.zeros((steps, 7))
            if push is not None:
                disturb[:len(push), 0] = np.asarray(push, float)[:steps]
            if noise is not None:
                disturb[:len(noise), 1:] = np.asarray(noise, float)[:steps]
        control = None
        if self.torque_limit is not None or noise is not None or plant is not None:
            control = self.integrator.disturbed_gains(
                self.torque_limit, None if (plant is None and noise is None) else self.biped.p)
        plant_args = None
        if plant is not None:
            plant_args = (np.ascontiguousarray(plant.vector(), float), plant.total_mass)
        return disturb, plant_args, control

    def _push(self, x, impulse: float) -> float:
        """``kernels.biped.apply_push`` in Python: q' += D^-1 J_x^T P at the state x (in place), then,
        where that drives the trailing foot into the ground (J_n q' < 0), the ground's normal
        impulse there, q' += D^-1 J_n^T lambda with lambda = -J_n q' / (J_n D^-1 J_n^T); returns
        lambda [N s] (0 where the foot rises)."""
        q = x[:5]
        mass = self.biped.mass_matrix(q)
        jx = np.array(self.biped.gen.hip_jacobian(q, self.biped.p)).reshape(2, 5)[0]
        x[5:] += np.linalg.solve(mass, jx * impulse)
        jn = np.array(self.biped.gen.swing_foot_jacobian(q, self.biped.p)).reshape(2, 5)[1]
        vn = float(jn @ x[5:])
        if not vn < 0.0:
            return 0.0
        response = np.linalg.solve(mass, jn)
        lam = -vn / float(jn @ response)
        x[5:] += lam * response
        return lam

    @property
    def nfev(self) -> int:
        """Closed-loop evaluations so far."""
        return self.integrator.nfev

    @nfev.setter
    def nfev(self, value: int):
        self.integrator.nfev = value

    def closed_loop(self, q, dq):
        """(torques, q'', ground reaction) at a state: the controller, then the plant."""
        return self.integrator.closed_loop(q, dq)

    def rhs(self, t, x):
        """[q', q''] of the closed loop."""
        return self.integrator.rhs(t, x)

    def use_path(self, path: ReferencePath) -> None:
        """Track ``path`` from now on (the tracking controller and the compiled kernels' arguments).

        The integrator keeps the designed path for its events: the touchdown test arms where the
        designed step arms it (a re-timed step that starts further back would arm it before its
        swing foot has passed its highest point, docs/decisions D185)."""
        if path is self.controller.path:
            return
        self.controller.path = path
        if hasattr(self.integrator, "use_path"):
            self.integrator.use_path(path)

    def xi(self, q, dq):
        """xi = sigma^2 / 2, sigma = angular momentum about the stance contact point."""
        return 0.5 * float(self.biped.momentum_row(q) @ dq) ** 2

    # --- one step ------------------------------------------------------------------------------
    def step(self, x0, t0=0.0, levels=None):
        """Integrate one single-support phase from x0 (step frame).

        Parameters
        ----------
        x0 : array_like (10,)
            State just after the previous impact.
        t0 : float
            Start time [s].
        levels : GroundLevels, optional
            The ground the swing foot leaves and lands on (default: level).

        Returns
        -------
        outcome : str
            ``"touchdown"`` or a failure (a name of ``sim.outcomes.OUTCOMES``).
        message : str
            Why the step ended, in words ("" for touchdown).
        x_end : ndarray (10,)
            The state at the end.
        pieces : list
            The integrated phases (``.t``, ``.sol(t)``), for sampling.
        """
        levels = FLAT if levels is None else levels
        outcome, x_end, pieces = self.integrator.integrate(x0, t0, t0 + self.max_step_time, levels)
        message = ""
        if outcome != "touchdown":
            outcome, message = self._named(outcome, x_end, pieces[-1].t[-1] - t0, levels)
        return outcome, message, x_end, pieces

    def _named(self, outcome: str, x_end, duration: float, levels) -> tuple[str, str]:
        """(name, reason) of a step the integrator ended without touchdown: its outcome, or
        ``fell_forward`` where the stance leg was past the cycle's step end (``outcomes.fell_forward``)."""
        why = reason(outcome, x_end, duration, self.max_step_time, float(self.biped.swing_foot(x_end[:5])[1]),
                     levels)
        th3 = float(x_end[4])
        if fell_forward(outcome, th3, self.path.th3_f, duration, self.max_step_time):
            return "fell_forward", fell_forward_reason(why, th3, self.path.th3_f)
        return outcome, why

    # --- many steps ----------------------------------------------------------------------------
    def run(self, q0, dq0, steps: int, record=True, ground=None, push=None, noise=None, plant=None) -> SimulationResult:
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
        push : sequence of float, optional
            A horizontal impulse at the hip at step k's start [N s] (0 past the list).
        noise : array_like (steps, 6), optional
            Step k's sensor offsets on the measured th3 and the five rates, held through the step.
        plant : RobotParams, optional
            The plant, when it is not the controller's model (``biped``).
        """
        x = np.concatenate([np.asarray(q0, float), np.asarray(dq0, float)])
        if not np.all(np.isfinite(x)):
            return self._refused(x)
        self._compiled_only(noise, plant)
        if not hasattr(self.integrator, "run_steps"):  # the scipy reference engine has no compiled loop
            return self.reference_run(q0, dq0, steps, record, ground, push)
        return self._run_compiled(x, steps, record, ground, self._disturbance(steps, push, noise, plant))

    def reference_run(self, q0, dq0, steps: int, record=True, ground=None, push=None) -> SimulationResult:
        """``run`` by the reference step loop: the hybrid loop written in Python over the
        integrator's single-step calls (``integrate``, ``statistics``, ``impact``), the step
        controller's choices between them. The scipy reference engine's runs take it; with the fast
        engine it is the independent check of ``run_steps`` (the same kernels sequenced in Python:
        the same run bit for bit, ``tests/test_compiled_loop.py``) and the bench's split of a step
        into its kernels. No study calls it. Sensor noise, another plant, torque limits and an edge
        other than ``swing_crossing`` exist in the compiled loop only.
        """
        x = np.concatenate([np.asarray(q0, float), np.asarray(dq0, float)])
        if not np.all(np.isfinite(x)):
            return self._refused(x)
        if self.edge != "swing_crossing" or self.torque_limit is not None:
            raise ValueError("an edge other than swing_crossing and torque_limit need the compiled step loop")
        control = self.step_control
        if control is not None:
            self.use_path(control.start(x[:5], x[5:], _height(ground, 0)))
        t, x_origin, y_origin = 0.0, 0.0, 0.0
        records, blocks = [], []
        status, why = OK, ""
        levels = FLAT
        R = self.biped.robot.radius
        for k in range(steps):
            levels = ground_levels(ground, k, levels)
            if push is not None and k < len(push) and push[k] != 0.0:
                self._push(x, float(push[k]))
            xi_start = self.integrator.xi(x)
            outcome, message, x_end, pieces = self.step(x, t, levels)
            stats, rows = self._statistics(pieces, k, x_origin, record, levels)
            if rows is not None and len(rows):
                blocks.append(rows)
            tracking, min_ry, max_ratio, clearance, below = stats
            depth = max(0.0, -clearance) if math.isfinite(clearance) else 0.0
            t_end = pieces[-1].t[-1]
            failure = None
            if outcome != "touchdown":
                failure = outcome, message
            elif clearance < -self.ground_tolerance:
                failure = "scuff", scuff_reason(clearance, below, self.ground_tolerance)
            if failure is not None:
                status, why = failure
                records.append(StepRecord(k, t, t_end - t, xi_start, math.nan, x_end[4], x_end[9], tracking,
                                          min_ry, max_ratio, "", x_origin, status, why, levels.landing, y_origin,
                                          depth, below))
                break
            q_pre, dq_pre = x_end[:5], x_end[5:]
            xi_pre = self.integrator.xi(x_end)
            imp = self.integrator.impact(q_pre, dq_pre)
            records.append(StepRecord(k, t, t_end - t, xi_start, xi_pre, q_pre[4], dq_pre[4], tracking, min_ry,
                                      max_ratio, imp.case, x_origin, OK if imp.admissible else "impact_inadmissible",
                                      imp.reason, levels.landing, y_origin, depth, below))
            if not imp.admissible:
                status, why = "impact_inadmissible", imp.reason
                break
            # new frame: the new contact point sits at -R th3_new, on the level just landed on
            contact_new = self.biped.swing_foot(q_pre)[0]
            x_origin += contact_new + R * imp.q[4]
            y_origin += levels.landing
            x = np.concatenate([imp.q, imp.dq])
            t = t_end
            if control is not None and k + 1 < steps:
                self.use_path(control.after_impact(imp.q, imp.dq, _height(ground, k + 1), xi_pre=xi_pre,
                                                   landed=levels.landing))
        trajectory = {}
        if record:
            rows = np.concatenate(blocks) if blocks else np.empty((0, len(TRAJECTORY_COLUMNS)))
            trajectory = _trajectory(rows)
        return SimulationResult(records, trajectory, status, why, (x[:5], x[5:]), self.nfev,
                                list(control.log) if control is not None else [])

    def walks(self, q0, dq0, ground, push=None, noise=None, plants=None) -> tuple[np.ndarray, list]:
        """Walks from one state, each ending as ``run(q0, dq0, steps, record=False,
        ground=ground[w])`` ends, ``steps = ground.shape[1]``: the Monte Carlo's walks.

        The fast engine runs each walk as one ``run_steps`` call with no statistics but the scuff
        test's clearance and builds no step records (what a walk's outcome needs, and the same
        steps and outcomes); the reference engine one ``run`` each.

        Parameters
        ----------
        q0, dq0 : array_like (5,)
            State just after an impact (step frame) [m, m, rad, rad, rad] and its rates.
        ground : array_like (n_walks, steps)
            Walk w's step k lands on flat ground at height ``ground[w, k]`` above its stance foot [m].
        push : array_like (n_walks, steps), optional
            Walk w's impulse at the hip at step k's start [N s].
        noise : array_like (n_walks, steps, 6), optional
            Walk w's sensor offsets per step (th3 and the five rates).
        plants : sequence of RobotParams, optional
            Walk w's plant (the controller keeps ``biped``).

        Returns
        -------
        completed : ndarray (n_walks,) of int
            Steps each walk completed without a fall (all ``steps`` when it did not fall).
        status : list of str
            "ok", or the outcome of the step that ended the walk.
        """
        ground = np.atleast_2d(np.asarray(ground, float))
        steps = ground.shape[1]
        completed, status = np.empty(len(ground), int), []
        self._compiled_only(noise, plants)
        if self.step_control is not None or not hasattr(self.integrator, "run_steps"):
            for w, heights in enumerate(ground):
                result = self.run(q0, dq0, steps, record=False, ground=list(heights),
                                  push=None if push is None else push[w])
                ok = sum(1 for rec in result.steps if rec.status == OK)
                completed[w] = steps if result.status == OK else ok
                status.append(result.status)
            return completed, status
        x = np.concatenate([np.asarray(q0, float), np.asarray(dq0, float)])
        check_rate, _ = self._stride(False)
        k_ = self.integrator.kernels
        ends = {k_.END_IMPACT: "impact_inadmissible", k_.END_SCUFF: "scuff", k_.END_DIG: "dig",
                k_.END_OFF_EDGE: "off_edge"}
        for w, heights in enumerate(ground):
            disturb, plant, control = self._disturbance(
                steps, None if push is None else push[w], None if noise is None else noise[w],
                None if plants is None else plants[w])
            n, floats, ints, x_end, _, _ = self.integrator.run_steps(x, steps, heights, self.max_step_time, check_rate,
                                                                     NO_STATISTICS, self.ground_tolerance, disturb,
                                                                     plant, control)
            end = ints[n - 1, k_.I_END]
            completed[w] = steps if end == k_.END_NEXT else n - 1
            name = OK if end == k_.END_NEXT else ends.get(end) or OUTCOMES[ints[n - 1, k_.I_OUTCOME]]
            if fell_forward(name, float(x_end[4]), self.path.th3_f, floats[n - 1, k_.R_DURATION], self.max_step_time):
                name = "fell_forward"  # as _named names it in run
            status.append(name)
        return completed, status

    def _refused(self, x) -> SimulationResult:
        """The run from a state that is not finite (as scipy's ``solve_ivp`` refuses one): one
        ``integration_failed`` step that never started, nothing integrated."""
        why = not_finite_reason(x)
        record = StepRecord(0, 0.0, 0.0, math.nan, math.nan, float(x[4]), float(x[9]), math.nan, math.nan,
                            math.nan, "", 0.0, "integration_failed", why)
        return SimulationResult([record], {}, "integration_failed", why, (x[:5], x[5:]), self.nfev)

    def _stride(self, record) -> tuple:
        """(rate of the statistics' instants [Hz], every how many of them a trajectory row is; 0: none)."""
        check_rate = max(self.sample_rate, CHECK_RATE)
        stride = max(1, int(round(check_rate / self.sample_rate))) if (record and self.sample_rate > 0) else 0
        return check_rate, stride

    def _run_compiled(self, x, steps, record, ground, disturbance=(None, None, None)) -> SimulationResult:
        """``run`` by the compiled step loop ``run_steps``: in one call, or one step per call (a
        step controller's choices between them, ``step_at_a_time``), the carry passing where the
        run stands from one call to the next; only the reasons in words are made here, for the
        step that ended the run."""
        check_rate, stride = self._stride(record)
        control = self.step_control
        k_ = self.integrator.kernels
        carry = self.integrator.new_carry()
        settings = (ground, self.max_step_time, check_rate, stride, self.ground_tolerance, *disturbance)
        if control is None and not self.step_at_a_time:
            n, floats, ints, x_end, x_last, rows = self.integrator.run_steps(x, steps, *settings, carry=carry)
        else:
            if control is not None:
                self.use_path(control.start(x[:5], x[5:], _height(ground, 0)))
            parts, x_last = [], x
            for k in range(steps):
                part = self.integrator.run_steps(x_last, 1, *settings, carry=carry)
                parts.append(part)
                if part[2][0, k_.I_END] != k_.END_NEXT:
                    break
                x_last = part[4]
                if control is not None and k + 1 < steps:
                    self.use_path(control.after_impact(x_last[:5], x_last[5:], _height(ground, k + 1),
                                                       xi_pre=part[1][0, k_.R_XI_PRE], landed=_height(ground, k)))
            n, x_end = len(parts), parts[-1][3]
            floats, ints, rows = (np.concatenate([part[c] for part in parts]) for c in (1, 2, 5))
        k_ = self.integrator.kernels
        records = []
        status, why = OK, ""
        levels = FLAT
        for k in range(n):
            levels = ground_levels(ground, k, levels)
            f, i = floats[k], ints[k]
            end = i[k_.I_END]
            case, step_status, step_reason = "", OK, ""
            if end == k_.END_NEXT:
                modes = (CONTACT_MODES[i[k_.I_LANDING_MODE]], CONTACT_MODES[i[k_.I_TRAILING_MODE]])
                case = LEGACY_CASES.get(modes, "/".join(modes))
            elif end == k_.END_IMPACT:
                imp = self.integrator.impact(x_end[:5], x_end[5:])
                case, step_status, step_reason = imp.case, "impact_inadmissible", imp.reason
            elif end == k_.END_SCUFF:
                step_status, step_reason = "scuff", scuff_reason(f[k_.R_CLEARANCE], f[k_.R_BELOW], self.ground_tolerance)
            elif end == k_.END_DIG:
                step_status, step_reason = "dig", (
                    f"the swing foot went {-f[k_.R_TREAD]:.2e} m into the upper tread it leaves before passing "
                    f"its edge (scuff_tolerance {self.ground_tolerance:.2g} m)")
            elif end == k_.END_OFF_EDGE:
                step_status, step_reason = "off_edge", (
                    f"the stance foot's contact at the impact (x = {-self.biped.robot.radius * f[k_.R_TH3_PRE]:.4f} m) "
                    f"is past the upper tread's edge (x = {f[k_.R_EDGE]:.4f} m): it rolled off the tread")
            else:
                step_status, step_reason = self._named(OUTCOMES[i[k_.I_OUTCOME]], x_end, f[k_.R_DURATION], levels)
            if end != k_.END_NEXT:
                status, why = step_status, step_reason
            records.append(StepRecord(k, f[k_.R_T_START], f[k_.R_DURATION], f[k_.R_XI_START], f[k_.R_XI_PRE],
                                      f[k_.R_TH3_PRE], f[k_.R_DTH3_PRE], f[k_.R_TRACKING], f[k_.R_MIN_RY],
                                      f[k_.R_MAX_RATIO], case, f[k_.R_X_ORIGIN], step_status, step_reason,
                                      levels.landing, f[k_.R_Y_ORIGIN],
                                      max(0.0, -f[k_.R_CLEARANCE]) if math.isfinite(f[k_.R_CLEARANCE]) else 0.0,
                                      f[k_.R_BELOW]))
        trajectory = _trajectory(rows) if record else {}
        return SimulationResult(records, trajectory, status, why, (x_last[:5], x_last[5:]), self.nfev,
                                list(control.log) if control is not None else [])

    def _statistics(self, pieces, k, x_origin, record, levels):
        """Tracking error, ground reaction extremes and swing-foot clearance over a step (on
        ``max(sample_rate, CHECK_RATE)`` instants, at least 20), and its trajectory rows."""
        t_lo, t_hi = pieces[0].t[0], pieces[-1].t[-1]
        check_rate, stride = self._stride(record)
        n = max(int((t_hi - t_lo) * check_rate), 20)
        return self.integrator.statistics(pieces, (t_lo, t_hi, n), stride, k, x_origin, levels)


TRAJECTORY_COLUMNS = (
    ["t", "step"] + [f"q_{n}" for n in ("l1", "l2", "th1", "th2", "th3")]
    + [f"dq_{n}" for n in ("l1", "l2", "th1", "th2", "th3")]
    + ["torque_knee1", "torque_knee2", "torque_hip1", "torque_hip2"]
    + ["com_x", "com_y", "contact_x", "reaction_x", "reaction_y", "swing_height"]
    + ["err_h1", "err_h2", "err_h3", "err_h4"]
)


def _height(ground, k: int) -> float:
    """The level step k lands on (0 past the list) [m]: what a controller with preview knows."""
    return float(ground[k]) if ground is not None and k < len(ground) else 0.0


def _trajectory(rows) -> dict:
    """The trajectory's columns from its rows (m, len(TRAJECTORY_COLUMNS))."""
    return {c: rows[:, i].copy() for i, c in enumerate(TRAJECTORY_COLUMNS)}


def simulator_class(engine: str = "fast"):
    """A constructor of ``Simulator`` with the given engine (``"fast"`` or ``"reference"``)."""
    if engine not in ENGINES:
        raise ValueError(f"unknown simulation engine {engine!r}; expected one of {', '.join(ENGINES)}")

    def make(*args, **kwargs) -> Simulator:
        return Simulator(*args, engine=engine, **kwargs)
    return make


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
