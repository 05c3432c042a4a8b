"""The ``control:`` section made physics: the step controller of a designed gait, its feasible
parameter range, and what the studies that walk report about it.

``step_controller(g, control)`` is what every walking study attaches to its simulator; None (no
section, or ``phase: fixed`` without feedback) leaves the simulator exactly as it was, so the
tables of a config without ``control:`` are what they were.
"""

from __future__ import annotations

import math

import numpy as np

from ..analysis.limits import stance_limits
from ..analysis.poincare import poincare_map
from ..control.retiming import retimed_path
from ..analysis.stepping import UNITS, EventLaw, StepController, parameter_value

SOLVER_SETTINGS = {
    "retiming": "quartic (or the gait's degree) in the phase s from the actual post-impact th3 to th3_f; "
                "kept as designed within 1e-7 of the designed start",
    "deadbeat": "secant iteration on the re-timed path's analytic map, 24 Chebyshev nodes, to 1e-9 of xi_c",
    "feasible_range": "21 values across +-span; the contiguous run around the designed value whose cyclic "
                      "path keeps the friction, normal-force, clearance and torque limits",
}

#: Slack of the limits that the designed path meets only by its own value [-; 1e-2 of it in m].
SLACK = 1e-6
#: Values of the parameter tried for the feasible range [-].
RANGE_SAMPLES = 21


def controller_name(control) -> str:
    """``fixed``, ``renormalised`` or ``event`` (the ``controller`` column)."""
    if control is None or not control.active:
        return "fixed"
    return "event" if control.event is not None else control.phase


def information(control) -> str:
    """``none``, ``proprioceptive`` or ``preview`` (the ``information`` column)."""
    if control is None or control.event is None:
        return "none"
    return "preview" if control.event.preview else "proprioceptive"


def _cycle_path(controller: StepController, value: float):
    """The cyclic path with the parameter at ``value``: re-timed from the designed start state of
    the gait with that value (for a middle parameter, the designed gait's)."""
    end = controller.end(value)
    designed = end.designed
    return retimed_path(end, designed.th3_i, designed.conditions["h_i"], designed.conditions["s_i"])


def feasible_range(controller: StepController, event, xi_c: float, given=None) -> tuple[float, float]:
    """The values of the (one) parameter whose cyclic path keeps ``event``'s limits (each no tighter
    than the designed path's own value), the contiguous run of ``RANGE_SAMPLES`` values across
    ``event.span`` around the designed value that contains it, intersected with ``given`` (default
    ``event.bounds``)."""
    p0 = controller.nominal_value
    biped = controller.biped
    given = event.bounds if given is None else given
    lo, hi = p0 - event.span, p0 + event.span
    if given is not None:
        lo, hi = max(lo, given[0]), min(hi, given[1])
    if not lo < p0 < hi:
        return (min(lo, p0), max(hi, p0)) if given is None else (given[0], given[1])

    def demands(value):
        try:
            path = _cycle_path(controller, value)
            if path is None:
                return None
            # the step from xi_c: what the feedback asks of the path near the cycle
            lim = stance_limits(biped, path, poincare_map(biped, path), xi_c, points=101,
                                            clearance_points=21)
        except (ValueError, np.linalg.LinAlgError):
            return None
        return lim.friction_ratio, lim.normal_force, lim.clearance, float(np.max(lim.max_torques))

    own = demands(p0)
    if own is None:
        return p0, p0
    friction = max(event.friction, own[0]) if event.friction is not None else math.inf
    normal = min(event.min_normal_force, own[1])
    clearance = min(event.clearance, own[2])
    torque = max(event.torque_max, own[3]) if event.torque_max is not None else math.inf

    def feasible(value):
        d = demands(value)
        # the designed path's own values pass (SLACK: the round-off of re-designing it)
        return (d is not None and d[0] <= friction + SLACK and d[1] >= normal - SLACK and d[2] >= clearance - SLACK * 1e-2
                and d[3] <= torque * (1 + SLACK))

    values = np.linspace(lo, hi, RANGE_SAMPLES)
    low, high = p0, p0
    for v in values[values < p0][::-1]:
        if not feasible(float(v)):
            break
        low = float(v)
    for v in values[values > p0]:
        if not feasible(float(v)):
            break
        high = float(v)
    return low, high


def step_controller(g, control, friction: float | None = None) -> StepController | None:
    """The step controller of the designed gait ``g`` for the ``control:`` section (None: none)."""
    if control is None or not control.active or (control.phase == "fixed" and control.event is None):
        return None  # a library on the designed paths: its walks' simulator switches paths itself
    mu = g.gait.friction if friction is None else friction
    if control.event is None:
        return StepController(g.biped, g.gait, g.path, None, mu)
    event = control.event
    if isinstance(event.parameter, str):
        law = EventLaw(event.parameter, event.law, event.gain, event.preview, (-math.inf, math.inf), g.map.xi_c)
        unbounded = StepController(g.biped, g.gait, g.path, law, mu)
        bounds = feasible_range(unbounded, event, g.map.xi_c)
    else:  # each parameter's range with the others at their designed values: a box (D251)
        bounds = []
        for k, name in enumerate(event.names):
            law = EventLaw(name, "deadbeat", 1.0, False, (-math.inf, math.inf), g.map.xi_c)
            bounds.append(feasible_range(StepController(g.biped, g.gait, g.path, law, mu), event, g.map.xi_c,
                                         event.bounds_of(k)))
        bounds = tuple(bounds)
    law = EventLaw(event.parameter, event.law, event.gain, event.preview, bounds, g.map.xi_c)
    return StepController(g.biped, g.gait, g.path, law, mu)


def log_columns(log: list, n: int) -> dict:
    """Per-step columns of a run's controller log (``n`` steps; NaN/False past the log)."""
    pad = [{"retimed": False, "parameter": math.nan, "saturated": False, "xi_predicted": math.nan}] * max(0, n - len(log))
    rows = (log + pad)[:n]
    return {"retimed": [bool(r["retimed"]) for r in rows], "parameter": [float(r["parameter"]) for r in rows],
            "saturated": [bool(r["saturated"]) for r in rows],
            "xi_predicted": [float(r["xi_predicted"]) for r in rows]}


#: Trajectory rate of a walk whose actuator work is measured [Hz] (the rate of the step statistics'
#: instants, so the walk is the same run as without recording).
WORK_RATE = 200.0
#: The energy measure a walk's ``cost_of_transport`` is (D142: the mechanical cost of transport of
#: the walking literature, the optimiser's default objective).
WALK_MEASURE = "positive_work"
#: The works a walk sums over its completed steps (``analysis.energy.work_measures``' keys) [J].
WALK_WORKS = ("work_total_power", "work_actuator_abs", "work_positive", "work_negative", "work_positive_credited",
              "work_electrical")


def walk_work(sim, q0, dq0, heights, actuators=None) -> tuple[object, dict, float, int]:
    """One walk, its actuator work measured: (result, every energy measure's work summed over its
    completed steps [J], distance the stance foot advanced over them [m], steps measured).

    The works are the energy study's measures (``analysis.energy.sampled_works``: total power,
    per-actuator absolute, positive and negative work, electrical with ``actuators``' motors, NaN
    without), integrated by trapezoids within each step of the trajectory sampled at ``WORK_RATE``;
    no regeneration credited."""
    from ..analysis.energy import sampled_works
    rate = sim.sample_rate
    sim.sample_rate = WORK_RATE
    try:
        result = sim.run(q0, dq0, len(heights), record=True, ground=list(heights))
    finally:
        sim.sample_rate = rate
    tr = result.trajectory
    done = [rec.step for rec in result.steps if rec.status == "ok"]
    works = dict.fromkeys(WALK_WORKS, 0.0)
    if len(done) < 2 or not tr:
        return result, {k: math.nan for k in WALK_WORKS}, math.nan, 0
    rates = np.array([tr[f"dq_{c}"] for c in ("l1", "l2", "th1", "th2")])
    torques = np.array([tr[f"torque_{j}"] for j in ("knee1", "knee2", "hip1", "hip2")])
    measured = done[:-1]  # the step lengths: between the origins of consecutive steps
    for k in measured:
        sel = np.flatnonzero(tr["step"] == k)
        if sel.size > 1:
            step = sampled_works(tr["t"][sel], rates[:, sel], torques[:, sel], actuators)
            for name in WALK_WORKS:
                works[name] += float(step[name])
    origins = {rec.step: rec.x_origin for rec in result.steps}
    distance = origins[measured[-1] + 1] - origins[measured[0]]
    return result, works, float(distance), len(measured)


class ControlTally:
    """The event law's values and the actuator work over many walks: the ``terrain`` table's
    control and energy columns."""

    def __init__(self, weight: float = math.nan, actuators=None):
        self.values, self.saturated = [], 0
        self.works, self.distance, self.steps = dict.fromkeys(WALK_WORKS, 0.0), 0.0, 0
        self.weight = weight  # M g [N]
        self.actuators = actuators  # the electrical measure's motors (None: work_electrical NaN)

    def add_work(self, works: dict, distance: float, steps: int) -> None:
        if steps and all(math.isfinite(works[k]) for k in WALK_WORKS if k != "work_electrical"):
            for name in WALK_WORKS:
                self.works[name] += works[name]
            self.distance += distance
            self.steps += steps

    def add(self, controller) -> None:
        """The log of the walk ``controller`` (a StepController or None) has just run."""
        if controller is None or controller.law is None:
            return
        self.values += [entry["parameter"] for entry in controller.log]
        self.saturated += sum(1 for entry in controller.log if entry["saturated"])

    def energy_columns(self) -> dict:
        """Every measure's work per completed step [J], its cost of transport over the distance walked
        [-], ``cost_of_transport`` (``WALK_MEASURE``'s) and ``energy_measure``; NaN without a step."""
        from ..analysis.energy import cost_columns

        if not (self.steps and self.distance > 0):
            nan = {name: math.nan for name in ENERGY_COLUMNS}
            return {**nan, "energy_measure": WALK_MEASURE}
        per_step = {name: value / self.steps for name, value in self.works.items()}
        return cost_columns(per_step, self.weight, self.distance / self.steps, WALK_MEASURE)

    def columns(self, control) -> dict:
        values = np.asarray(self.values, float)
        values = values[np.isfinite(values)]
        event = control is not None and control.event is not None
        return {"controller": controller_name(control), "information": information(control),
                **self.energy_columns(),
                "parameter_low": float(values.min()) if event and values.size else math.nan,
                "parameter_high": float(values.max()) if event and values.size else math.nan,
                "saturated_share": self.saturated / len(self.values) if event and self.values else math.nan}


#: The walks' energy columns of the ``terrain`` table (``ControlTally.energy_columns``).
ENERGY_COLUMNS = ("work_total_power", "work_actuator_abs", "work_positive", "work_negative", "work_electrical",
                  "cot_total_power", "cot_actuator_abs", "cot_positive_work", "cot_electrical", "cost_of_transport")


def compare_controllers(run_point, robot, gait, options) -> dict:
    """The terrain study for each controller of a ``control:`` list, its tables concatenated, every
    row naming its ``controller`` and ``information``."""
    from ..declare import as_rows
    from .common import reusing_designs

    merged: dict = {}
    with reusing_designs():  # the point's gait (and a library's) calibrated once for all the controllers
        runs = [(control, run_point(robot, gait, options.model_copy(update={"control": control})))
                for control in options.control]
    for control, tables in runs:
        label = {"controller": controller_name(control), "information": information(control)}
        if control.library is not None:
            label = {}  # the library's rows name their controllers themselves
        for name, table in tables.items():
            merged.setdefault(name, []).extend({**row, **label, **({} if "controller" in row else label)}
                                               for row in as_rows(table))
    return merged


def parameter_unit(control) -> str:
    """The unit of the (first) event parameter, the one the tables' parameter columns hold."""
    return UNITS[control.event.names[0]] if control is not None and control.event is not None else "-"


__all__ = ["ControlTally", "walk_work", "controller_name", "feasible_range", "information", "log_columns", "parameter_value", "step_controller"]


# --- the closed loop's step-to-step multipliers (the stability study) ----------------------------------

def _closed_step(controller: StepController, xi_pre: float, value: float | None = None) -> tuple[float, float]:
    """(next pre-impact xi, the parameter chosen) by the analytic map, from the pre-impact ``xi_pre``
    at the end of a step whose parameter was ``value`` (default: the designed one), on level ground."""
    from ..sim.hybrid import cycle_start_state

    end = controller.nominal_end if value is None else controller.end(value)
    q, dq = cycle_start_state(controller.biped, end.designed, xi_pre)
    if controller.law is None:
        return controller.predict(controller.nominal_end, q, dq), math.nan
    chosen, _, _ = controller.choose(q, dq, 0.0)
    return controller.predict(controller.end(chosen), q, dq), chosen


def closed_loop_multipliers(controller: StepController, xi_c: float, eps: float = 1e-4) -> dict:
    """Eigenvalues of the closed loop's step-to-step map at the cycle, by the analytic map.

    The state is the pre-impact xi and, for parameters of the final conditions (which move the
    impact that starts the next step), the last step's parameters p: the map (xi_k, p_k) ->
    (xi_k+1, p_k+1) is differentiated by central differences. For a middle parameter p_k does not
    act on the next step and the second eigenvalue is 0.

    Returns
    -------
    dict
        ``closed_loop_map`` (the multiplier of xi, d xi_k+1 / d xi_k) and ``closed_loop_parameter``
        (the largest other eigenvalue of the (1 + n) x (1 + n) map, n parameters; NaN without an
        event law) [-].
    """
    h = eps * xi_c
    up, p_up = _closed_step(controller, xi_c + h)
    down, p_down = _closed_step(controller, xi_c - h)
    d_xi = (up - down) / (2 * h)
    if controller.law is None:
        return {"closed_loop_map": d_xi, "closed_loop_parameter": math.nan}
    p0 = np.atleast_1d(np.asarray(controller.nominal_value, float))
    n = p0.size
    J = np.zeros((1 + n, 1 + n))
    J[0, 0] = d_xi
    J[1:, 0] = (np.atleast_1d(p_up) - np.atleast_1d(p_down)) / (2 * h)
    for k in range(n):
        dp = 1e-4 * max(1.0, abs(p0[k]))
        a, b = p0.copy(), p0.copy()
        a[k] += dp
        b[k] -= dp
        xi_a, p_a = _closed_step(controller, xi_c, _as_value(controller, a))
        xi_b, p_b = _closed_step(controller, xi_c, _as_value(controller, b))
        J[0, 1 + k] = (xi_a - xi_b) / (2 * dp)
        J[1:, 1 + k] = (np.atleast_1d(p_a) - np.atleast_1d(p_b)) / (2 * dp)
    eig = np.linalg.eigvals(J)
    eig = eig[np.argsort(-np.abs(eig))]
    k = int(np.argmin(np.abs(eig - d_xi)))  # the eigenvalue that is xi's (J is near triangular)
    others = np.delete(eig, k)
    return {"closed_loop_map": float(np.real(eig[k])),
            "closed_loop_parameter": float(np.real(others[int(np.argmax(np.abs(others)))]))}


def _as_value(controller: StepController, values: np.ndarray):
    """A parameter vector as the controller takes it: a float for one parameter, a tuple for several."""
    return tuple(float(v) for v in values) if controller.many else float(values[0])


def simulated_multiplier(sim, controller: StepController, path, xi_c: float, eps: float = 1e-3) -> float:
    """d xi_1 / d xi_0 of the full simulation with the controller: one step from the post-impact
    states of pre-impact xi_c (1 +- eps) on the designed path [-]; NaN if either step falls."""
    from ..sim.hybrid import cycle_start_state

    out = []
    for sign in (1.0, -1.0):
        q, dq = cycle_start_state(controller.biped, path, xi_c * (1 + sign * eps))
        run = sim.run(q, dq, 1, record=False)
        out.append(run.steps[0].xi_pre if run.success else math.nan)
    return (out[0] - out[1]) / (2 * eps * xi_c)


def simulated_parameter_multiplier(sim, controller: StepController, path, xi_c: float, eps: float = 1e-2,
                                   steps: int = 6) -> float:
    """The parameter's closed-loop eigenvalue in the full simulation [-]: the median ratio of
    successive deviations of the (first) parameter from its designed value along a run from pre-impact
    xi_c (1 + eps), over the steps after the first (xi is then on the cycle, so the deviations follow
    the parameter's own mode). 0 for a middle parameter (the deviations vanish after one step: no
    mode); NaN without an event law or if the run falls."""
    from ..analysis.stepping import MIDDLE_PARAMETERS
    from ..sim.hybrid import cycle_start_state

    if controller.law is None:
        return math.nan
    q, dq = cycle_start_state(controller.biped, path, xi_c * (1 + eps))
    run = sim.run(q, dq, steps, record=False)
    if not run.success:
        return math.nan
    p0 = np.atleast_1d(np.asarray(controller.nominal_value, float))[0]
    deviation = np.array([entry["parameter"] for entry in run.control], float) - p0
    first = abs(deviation[1]) if deviation.size > 1 else 0.0
    if all(name in MIDDLE_PARAMETERS for name in controller.law.names) or not first > 0:
        return 0.0
    ratios = [deviation[k + 1] / deviation[k] for k in range(1, deviation.size - 1)
              if abs(deviation[k]) > 1e-6 * first and abs(deviation[k]) > 1e-12]
    return float(np.median(ratios)) if ratios else 0.0


def basin_parameter_range(controller: StepController, low: float, high: float, samples: int = 15) -> dict:
    """The event law's values over the basin [low, high] of pre-impact xi (the closed loop's:
    ``closed_loop_lower_edge``, ``closed_loop_upper_edge``), each from the designed cycle's
    post-impact state; the first parameter's, with several."""
    from ..sim.hybrid import cycle_start_state

    if controller.law is None:
        return {"parameter_low": math.nan, "parameter_high": math.nan, "saturated_share": math.nan}
    values, saturated = [], 0
    for xi in np.geomspace(low, high, samples):  # as dense in log xi on both sides of xi_c
        q, dq = cycle_start_state(controller.biped, controller.path, float(xi))
        p, sat, _ = controller.choose(q, dq, 0.0)
        values.append(p[0] if controller.many else p)  # the first parameter, as the tables' columns
        saturated += bool(sat)
    return {"parameter_low": float(min(values)), "parameter_high": float(max(values)),
            "saturated_share": saturated / samples}


def closed_loop_basin(controller: StepController, g) -> tuple[float, float, str]:
    """(lower edge, upper edge, what sets the upper) of the basin of the loop closed by ``controller``
    (pre-impact xi) [(kg m^2/s)^2]; the upper edge starts from the open loop's."""
    from ..analysis.cycle import path_profile, upper_edge

    xi_max, _ = upper_edge(g.biped, g.map, path_profile(g.biped, g.path, g.map), friction=g.gait.friction)
    high, why = closed_loop_upper_edge(controller, g.map, xi_max, g.gait.friction)
    return closed_loop_lower_edge(controller, g.map), high, why


def stability_columns(g, control) -> dict:
    """The stability table's closed-loop columns of the designed gait ``g`` under ``control``: the
    multipliers on the map and in the full simulation, the basin of the closed loop and the event
    law's values over it."""
    from ..sim.hybrid import Simulator

    controller = step_controller(g, control)
    if controller is None or not math.isfinite(g.map.xi_c):
        return {}
    sim = Simulator(g.biped, g.path, friction=g.gait.friction, sample_rate=0.0, engine="fast",
                    step_control=controller, max_step_time=60.0)
    low, high, _ = closed_loop_basin(controller, g)
    # the law's values just inside the edges (at an edge the step barely completes or keeps contact)
    inside = (low * 1.001 if low > 0 else 1e-3 * g.map.xi_c,
              high * 0.999 if math.isfinite(high) else 2.0 * g.map.xi_c)
    out = {"controller": controller_name(control), **closed_loop_multipliers(controller, g.map.xi_c),
           "closed_loop_sim": simulated_multiplier(sim, controller, g.path, g.map.xi_c),
           "closed_loop_sim_parameter": simulated_parameter_multiplier(sim, controller, g.path, g.map.xi_c),
           "xi_min_closed": low, "xi_max_closed": high, **basin_parameter_range(controller, *inside)}
    if controller.law is not None:
        out["feasible_low"], out["feasible_high"] = controller.law.bounds[0] if controller.many else controller.law.bounds
    return out


# --- the basin under feedback (the basin study) ----------------------------------------------------------

def _controlled_step(controller: StepController, xi_pre: float):
    """(the path, post-impact state q, dq) of the step after pre-impact ``xi_pre`` under the
    controller: re-timed from the designed cycle's post-impact state, its parameter feedback-chosen."""
    from ..control.retiming import retime
    from ..sim.hybrid import cycle_start_state

    q, dq = cycle_start_state(controller.biped, controller.path, xi_pre)
    end = controller.nominal_end
    if controller.law is not None:
        end = controller.end(controller.choose(q, dq, 0.0)[0])
    path, _ = retime(end, q, dq)
    return path, q, dq


def completes_step(controller: StepController, xi_pre: float) -> tuple[bool, float]:
    """(whether the step after pre-impact ``xi_pre`` completes, its pre-impact xi) under the
    controller, by the analytic map of the step's re-timed, feedback-chosen path: xi(th3) must stay
    positive over the whole step (the lower edge of docs/model.md §5, for that path)."""
    from ..analysis.poincare import zero_dynamics

    path, q, dq = _controlled_step(controller, xi_pre)
    zd = zero_dynamics(controller.biped, path)
    xi_plus = 0.5 * float(controller.biped.momentum_row(q) @ dq) ** 2
    along = zd.xi(np.linspace(path.th3_i, path.th3_f, 241), xi_plus)
    return bool(np.all(along > 0)), float(along[-1])


def keeps_contact(controller: StepController, xi_pre: float, friction: float = math.inf) -> tuple[bool, str]:
    """(whether the step after pre-impact ``xi_pre`` keeps the stance foot on the ground, what it
    breaks: ``lift_off`` or ``slip``) under the controller: the ground reaction along the step's
    re-timed, feedback-chosen path, R = a + b xi(th3) with xi(th3) that path's from the measured
    post-impact xi (the upper edge of docs/model.md §5, ``analysis.cycle.upper_edge``, for that path)."""
    from ..analysis.cycle import ground_reaction_coefficients, path_profile

    path, q, dq = _controlled_step(controller, xi_pre)
    biped = controller.biped
    try:
        pm = poincare_map(biped, path)
    except (ValueError, np.linalg.LinAlgError):
        return False, "lift_off"
    prof = path_profile(biped, path, pm)
    (ax, bx), (ay, by) = ground_reaction_coefficients(prof, biped.total_mass, biped.robot.gravity)
    xi_plus = 0.5 * float(biped.momentum_row(q) @ dq) ** 2
    xi = pm.zd.xi(prof.th3, xi_plus)
    normal, tangential = ay + by * xi, ax + bx * xi
    if np.any(normal <= 0):
        return False, "lift_off"
    if math.isfinite(friction) and np.any(np.abs(tangential) > friction * normal):
        return False, "slip"
    return True, ""


def closed_loop_upper_edge(controller: StepController, pm, xi_max_open: float, friction: float = math.inf,
                           tolerance: float = 1e-4) -> tuple[float, str]:
    """The largest pre-impact xi whose next step keeps contact under the controller (``keeps_contact``,
    bisected to relative ``tolerance`` from xi_c up) [(kg m^2/s)^2], and what breaks above it; (inf, "")
    when nothing breaks below 20 times the open loop's edge (or 20 xi_c)."""
    low = pm.xi_c
    ok, why = keeps_contact(controller, low, friction)
    if not ok:
        return low, why
    high = xi_max_open if math.isfinite(xi_max_open) else 2.0 * pm.xi_c
    limit = 20.0 * high
    while True:
        ok, why = keeps_contact(controller, high, friction)
        if not ok:
            break
        low, high = high, 1.5 * high
        if high > limit:
            return math.inf, ""
    reason = why
    while high - low > tolerance * high:
        mid = 0.5 * (low + high)
        ok, why = keeps_contact(controller, mid, friction)
        if ok:
            low = mid
        else:
            high, reason = mid, why
    return low, reason


def closed_loop_lower_edge(controller: StepController, pm, tolerance: float = 1e-4) -> float:
    """The smallest pre-impact xi whose next step completes under the controller (bisected between
    1e-6 xi_c and the open loop's edge, relative ``tolerance``) [(kg m^2/s)^2]; the open loop's
    ``xi_min`` when the controller does not lower it, 0 when even 1e-6 xi_c completes."""
    high = max(pm.xi_min, 1e-6) * (1 + 1e-3)
    if not completes_step(controller, high)[0]:
        return pm.xi_min
    low = 1e-6 * max(pm.xi_c, 1.0)
    if completes_step(controller, low)[0]:
        return 0.0  # no edge: every step from a pre-impact xi down to 1e-6 xi_c completes
    while high - low > tolerance * high:
        mid = 0.5 * (low + high)
        low, high = (low, mid) if completes_step(controller, mid)[0] else (mid, high)
    return high


def closed_loop_fate(controller: StepController, xi0: float, xi_c: float, xi_max: float, max_steps: int,
                     tol: float = 1e-6) -> tuple[str, int, float]:
    """``basin.iterate_map`` for the controlled loop: (fate, steps, final xi) by the analytic map of
    each step's feedback-chosen path."""
    xi = xi0
    for k in range(max_steps):
        if xi >= xi_max:
            return "lifts_off", k, xi
        if abs(xi - xi_c) <= tol * xi_c:
            return "converges", k, xi
        ok, xi = completes_step(controller, xi)
        if not ok:
            return "rocks_back", k, xi
    return "diverges", max_steps, xi
