"""Optimised reference paths: the best gait for one robot under friction, force, clearance, torque
and speed limits, from the analytic map and the along-path evaluation only (no simulation).

The design variables are parameters of the reference path (``GaitParams``), scaled to [0, 1] by
their bounds. The cycle is imposed rather than found: every quantity is evaluated at a pre-impact
``xi_pre`` (the target xi_c, or a variable inside a range) and the equality
``V - (1 - delta2) xi_pre = 0`` makes it the map's fixed point. This keeps every function defined
and smooth where the map has no cycle, so the solver can cross such regions.

Solver: ``scipy.optimize.minimize`` (SLSQP or trust-constr) with forward-difference gradients of
the objective and every constraint (one evaluation per variable, shared through a cache), from
several starts (the given design, then seeded perturbations of it).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize, nnls

from ..control.reference import design_reference
from ..model.biped import Biped
from ..model.paper import PAPER_XI_C
from ..model.params import MAX_PATH_DEGREE, PATH_OUTPUTS, GaitParams, RobotParams
from ..sim.ground import GUARD_FRACTION
from .cycle import upper_edge
from .energy import measure_work
from .limits import node_profile, stance_limits
from .mfpt_surrogate import surrogate_mfpt
from .poincare import poincare_map

#: Path parameters that may vary: group name -> [(variable name, GaitParams field, index, low, high)].
#: The bounds are wide boxes around the paper's design (eq. 59) that keep the quartic path sane.
FREE_GROUPS = {
    "final_slopes": [
        ("final_slope_h1", "final_slopes", 0, -5.0, 1.0),
        ("final_slope_torso", "final_slopes", 1, -2.0, 2.0),
        ("final_slope_l1", "final_slopes", 2, -1.0, 1.0),
        ("final_slope_l2", "final_slopes", 3, -3.0, 3.0),
    ],
    "stance_extension": [("stance_extension", "stance_extension", None, -0.05, 0.06)],
    "swing_retraction": [("swing_retraction", "swing_retraction", None, -0.02, 0.2)],
    "torso_mid_ratio": [("torso_mid_ratio", "torso_mid_ratio", None, -4.0, 6.0)],
    "torso_angle": [("torso_angle", "torso_angle", None, -0.3, 0.3)],
    "step_angle": [("step_angle", "step_angle", None, 0.1, 0.5)],
}
#: Every variable, in order (one column of the optimize table each).
VARIABLES = tuple(v for group in FREE_GROUPS.values() for v in group)
#: The group of the path's higher-degree terms (``gait.extra_coefficients``): its variables depend
#: on the degree (``extra_variables``).
EXTRA_GROUP = "extra_coefficients"
#: Per output (PATH_OUTPUTS order): each extra coefficient varies in [-bound, bound] [rad, rad, m,
#: m]. A coefficient is the size of its term over the step (``control.reference.extra_terms``); the
#: bounds are a few times what the quartic's own mid-step values do (h1 spans 0.24 rad, the legs
#: move by 1-2 cm), so the box holds sane paths and each variable scales to [0, 1] like the others.
EXTRA_BOUNDS = (0.2, 0.1, 0.05, 0.1)


def extra_variables(degree: int) -> list:
    """The variables of ``extra_coefficients`` at a path degree: ``extra_<output>_<k>``, k = 1 ...
    degree - 4, output-major (index (output, k - 1) of ``GaitParams.extra_coefficients``)."""
    return [(f"extra_{name}_{k + 1}", EXTRA_GROUP, (i, k), -bound, bound)
            for i, ((name, _, _), bound) in enumerate(zip(PATH_OUTPUTS, EXTRA_BOUNDS))
            for k in range(degree - 4)]


def free_variables(free, degree: int = 4) -> list:
    """The variables of the free groups, in order; ValueError for an unknown group, or for
    ``extra_coefficients`` at degree 4 (nothing to vary)."""
    unknown = [f for f in free if f not in FREE_GROUPS and f != EXTRA_GROUP]
    if unknown:
        raise ValueError(f"unknown free parameters {unknown}; expected some of "
                         f"{[*FREE_GROUPS, EXTRA_GROUP]}")
    if EXTRA_GROUP in free and not 4 < degree <= MAX_PATH_DEGREE:
        raise ValueError(f"free {EXTRA_GROUP} needs a path degree in 5 ... {MAX_PATH_DEGREE}, got {degree}")
    return [v for group in free
            for v in (extra_variables(degree) if group == EXTRA_GROUP else FREE_GROUPS[group])]


#: Costs of transport (``analysis.energy.MEASURES``) the optimiser can minimise; ``total_power`` is
#: the paper's eq. 61 (``cost_of_transport``, its old name here, still means it).
ENERGY_OBJECTIVES = ("positive_work", "electrical", "actuator_abs", "total_power")
OBJECTIVES = (*ENERGY_OBJECTIVES, "cost_of_transport", "torque_squared", "delta2", "basin_width", "mfpt")
#: Objectives that the caller computes (``GaitProblem(external_objective=...)``): ``mfpt`` needs
#: the Markov chain of the full simulation, which lives above this layer.
EXTERNAL_OBJECTIVES = ("mfpt",)
#: Forward-difference step of an external objective, in the scaled variables (for its KKT residual
#: only: such an objective is solved derivative-free, by COBYQA). The Markov chain's fall
#: boundaries and mesh are bisected to 0.5 mm, so it is piecewise constant at FD_STEP's scale: the
#: step must move them by many bisection tolerances to see a slope.
EXTERNAL_FD_STEP = 0.02
#: COBYQA's first and last trust-region radius, in the scaled variables (each spans [0, 1]): the
#: first moves the design by a few per cent of each range, the last stops well above the chain's
#: bisection noise.
COBYQA_RADIUS = (0.05, 1e-3)

#: Design margins: the optimiser enforces each limit slightly inside it, because it sees the
#: stance only at the map's 48 Chebyshev nodes while the check samples it finely and simulates.
MARGIN_FRICTION = 0.01      # relative: |R_x| <= 0.99 mu R_y, |Ix| <= 0.99 mu Iy
MARGIN_NORMAL = 0.005       # absolute, in M g
MARGIN_CLEARANCE = 2e-4     # [m]
MARGIN_TORQUE = 0.01        # relative
#: A path of degree > 4 keeps its swing foot coming down once it does, after the touchdown guard
#: (``GaitProblem._descent``, DESCENT_POINTS samples each side of the highest point). Not imposed on
#: a quartic path, whose optima (and the paper's path) keep to it anyway, so that degree-4
#: optimisations stay what they were.
DESCENT_POINTS = 31
#: The slope may fall to 0 at the highest point no faster than a parabola of this curvature
#: [m/rad^2] (the paper's path: ~6 m/rad^2 there).
MIN_DESCENT_CURVATURE = 0.5
#: xi along the step stays above this fraction of xi_pre (the step is completed with a margin).
MIN_XI_FRACTION = 0.05
#: A design whose constraints (scaled: friction and forces in M g, clearance in cm, xi_c relative)
#: are violated by at most this is feasible.
ACTIVE_TOL = 1e-5
#: Constraints this close to their bound enter the KKT fit (SLSQP stops a little inside them).
KKT_ACTIVE_TOL = 1e-5
#: A scaled variable this close to 0 or 1 sits on its bound.
BOUND_TOL = 1e-4
#: The cost of transport's |power| is replaced by sqrt(power^2 + SMOOTH_POWER^2) while optimising
#: (int |power| dt is kinked where the power changes sign, and its optimum lies on kinks); the
#: optimum is then re-measured with |power| [W].
SMOOTH_POWER = 0.02
#: Forward-difference step in the scaled variables (each spans [0, 1]).
FD_STEP = 1e-7


@dataclass(frozen=True)
class Limits:
    """What the gait must respect.

    Attributes
    ----------
    friction : float
        Coulomb coefficient at both feet at impact and along the stance (inf = none) [-].
    delta2_max : float
        Largest slope of the map [-].
    min_normal_force : float
        Smallest vertical ground reaction along the stance, in M g [-].
    clearance : float
        Smallest swing-foot height over the middle of the step [m].
    torque_max : tuple of 4 float or None
        Largest |torque| per joint (knee 1, knee 2, hip 1, hip 2) [N, N, N m, N m].
    speed : tuple (low, high) or None
        Average walking speed range [m/s].
    xi_c : tuple (low, high)
        The cycle's pre-impact xi; low == high fixes it [(kg m^2/s)^2].
    mfpt : float or None
        Smallest mean first passage time on random ground of deviation ``height_std``, by the
        smooth surrogate chain (``analysis.mfpt_surrogate``) [steps]; None: no requirement.
    height_std : float
        Roughness of that requirement [m].
    """

    friction: float = 0.6
    delta2_max: float = 0.99
    min_normal_force: float = 0.1
    clearance: float = 0.01
    torque_max: tuple | None = None
    speed: tuple | None = None
    xi_c: tuple = (PAPER_XI_C, PAPER_XI_C)
    mfpt: float | None = None
    height_std: float = 0.01


#: The MFPT requirement is imposed as log10(MFPT / required) / MFPT_SCALE >= 0, with the
#: surrogate's MFPT capped here (a gait that never falls meets any requirement) [steps].
MFPT_CEILING = 1e9
#: Decades per unit of the MFPT constraint: the feasibility tolerance ACTIVE_TOL is then 1e-3 of a
#: decade (0.2 % of the MFPT), far below what the MFPT itself is good to [-].
MFPT_SCALE = 100.0


@dataclass
class Evaluation:
    """One design evaluated: objective, constraints (eq = 0, ineq >= 0) and what was measured."""

    ok: bool
    objective: float
    eq: np.ndarray
    ineq: np.ndarray
    groups: list  # constraint group name of each ineq entry
    reason: str = ""
    metrics: dict = field(default_factory=dict)


class GaitProblem:
    """The optimisation problem of one robot's reference path.

    Parameters
    ----------
    robot : RobotParams
    gait : GaitParams
        The start design (its values of the fixed parameters are kept).
    free : sequence of str
        Keys of ``FREE_GROUPS``, or ``EXTRA_GROUP``.
    objective : str
        One of ``OBJECTIVES``.
    limits : Limits
    degree : int
        Polynomial degree of the path when ``extra_coefficients`` is free (5 ... MAX_PATH_DEGREE;
        the start's own terms, if any, are its first values, the others start at 0) [-].
    external_objective : callable, optional
        ``(GaitParams, xi_pre) -> float`` to minimise, for an objective of ``EXTERNAL_OBJECTIVES``
        (required for those, evaluated only at the designs the solver and its objective gradient
        visit, not at the constraints' difference steps).
    actuators : analysis.energy.Actuators, optional
        The motors of the ``electrical`` objective (required for it).
    regeneration : float
        Efficiency crediting negative work in the ``positive_work`` objective [-].
    mfpt_cache : dict, optional
        The surrogate MFPT of each design evaluated, shared by problems that differ only in the
        required MFPT (a front's points: a design's MFPT does not depend on what is required of it,
        and each point starts where its neighbour ended, at a design and difference steps already
        evaluated). Keyed by the design and everything else the MFPT depends on.
    """

    def __init__(self, robot: RobotParams, gait: GaitParams, free, objective: str, limits: Limits,
                 degree: int = 4, external_objective=None, actuators=None, regeneration: float = 0.0,
                 mfpt_cache: dict | None = None):
        if objective not in OBJECTIVES:
            raise ValueError(f"unknown objective {objective!r}; expected one of {OBJECTIVES}")
        if (objective in EXTERNAL_OBJECTIVES) != (external_objective is not None):
            raise ValueError(f"objective {objective!r}: external_objective is needed for (only) {EXTERNAL_OBJECTIVES}")
        variables = free_variables(free, degree)
        if EXTRA_GROUP in free:
            if gait.degree > degree:
                raise ValueError(f"the start gait has degree {gait.degree} > the optimised degree {degree}")
            extra = np.zeros((4, degree - 4))  # the start's own terms, then zeros
            if gait.extra_coefficients:
                extra[:, :gait.degree - 4] = gait.extra_coefficients
            gait = gait.replace(extra_coefficients=extra.tolist())
        if objective == "electrical" and actuators is None:
            raise ValueError("objective 'electrical' needs the actuators")
        if objective == "cost_of_transport":
            objective = "total_power"
        self.actuators, self.regeneration = actuators, regeneration
        self.robot, self.gait0, self.limits, self.objective_name = robot, gait, limits, objective
        self.external = external_objective
        self._external_cache: dict = {}
        self.biped = Biped(robot)
        self.variables = variables
        lo, hi = limits.xi_c
        self.xi_free = hi > lo
        self.lower = np.array([v[3] for v in self.variables] + ([lo] if self.xi_free else []))
        self.upper = np.array([v[4] for v in self.variables] + ([hi] if self.xi_free else []))
        self.names = [v[0] for v in self.variables] + (["xi_pre"] if self.xi_free else [])
        self._cache: dict = {}
        self._mfpt_cache = mfpt_cache if mfpt_cache is not None else {}
        # what a design's surrogate MFPT depends on besides the scaled design vector
        self._mfpt_key = (repr(robot), repr(gait), tuple(self.names), self.lower.tobytes(), self.upper.tobytes(),
                          float(limits.friction), float(limits.height_std), float(limits.xi_c[0]))
        self.evaluations = 0
        x0 = np.array([self._value(gait, v) for v in self.variables] + ([0.5 * (lo + hi)] if self.xi_free else []))
        self.z0 = np.clip(self.scale(x0), 0.0, 1.0)
        start = self.evaluate(self.z0)
        f0 = self.objective(self.z0)
        self.f_scale = abs(f0) if start.ok and f0 != 0 and math.isfinite(f0) else 1.0

    # --- variables ------------------------------------------------------------------------------
    @staticmethod
    def _value(gait, variable):
        _, attr, index, _, _ = variable
        value = getattr(gait, attr)
        if isinstance(index, tuple):  # (output, k) of extra_coefficients
            return float(value[index[0]][index[1]])
        return float(value[index] if index is not None else value)

    def scale(self, x):
        return (np.asarray(x, float) - self.lower) / (self.upper - self.lower)

    def unscale(self, z):
        return self.lower + np.asarray(z, float) * (self.upper - self.lower)

    def gait_at(self, z) -> tuple[GaitParams, float]:
        """(GaitParams, xi_pre) of a scaled design vector; the gait's friction is the limit's."""
        x = self.unscale(z)
        changes, slopes = {}, list(self.gait0.final_slopes)
        extra = [list(row) for row in self.gait0.extra_coefficients]
        for value, (_, attr, index, _, _) in zip(x, self.variables):
            if index is None:
                changes[attr] = float(value)
            elif isinstance(index, tuple):
                extra[index[0]][index[1]] = float(value)
            else:
                slopes[index] = float(value)
        gait = self.gait0.replace(**changes, final_slopes=tuple(slopes), extra_coefficients=extra,
                                  friction=self.limits.friction)
        return gait, (float(x[-1]) if self.xi_free else float(self.limits.xi_c[0]))

    # --- evaluation -----------------------------------------------------------------------------
    def evaluate(self, z) -> Evaluation:
        key = np.asarray(z, float).tobytes()
        if key not in self._cache:
            self.evaluations += 1
            try:
                self._cache[key] = self._evaluate(np.asarray(z, float))
            except (ValueError, np.linalg.LinAlgError, FloatingPointError, ZeroDivisionError) as exc:
                self._cache[key] = self._invalid(str(exc))
            if len(self._cache) > 4096:
                self._cache.pop(next(iter(self._cache)))
        return self._cache[key]

    def objective(self, z) -> float:
        """The objective at a scaled design (an external one computed once per design)."""
        if self.external is None:
            return self.evaluate(z).objective
        key = np.asarray(z, float).tobytes()
        if key not in self._external_cache:
            gait, xi_pre = self.gait_at(z)
            self._external_cache[key] = float(self.external(gait, xi_pre))
        return self._external_cache[key]

    def visited_external(self) -> list:
        """Keys (``z.tobytes()``) of the designs whose external objective has been computed."""
        return list(self._external_cache)

    def _invalid(self, reason):
        n_ineq = getattr(self, "_n_ineq", None)
        groups = getattr(self, "_groups", [])
        ineq = -np.ones(n_ineq if n_ineq else 1)
        return Evaluation(False, 10.0 * getattr(self, "f_scale", 1.0), np.array([-1.0]), ineq, groups, reason)

    def _evaluate(self, z) -> Evaluation:
        lim = self.limits
        gait, xi_pre = self.gait_at(z)
        biped = self.biped
        path = design_reference(biped, gait, landing=("stick",))
        imp = path.impact
        if imp.failure:
            return self._invalid(imp.reason)
        pm = poincare_map(biped, path)
        stance = stance_limits(biped, path, pm, xi_pre, clearance_points=21, grid="chebyshev",
                               smooth_power=SMOOTH_POWER)
        weight = stance.weight
        mu = lim.friction
        rx, ry = stance.reaction
        ineq, groups = [], []

        def add(name, values):
            values = np.atleast_1d(np.asarray(values, float))
            ineq.append(values)
            groups.extend([name] * values.size)

        add("delta2", lim.delta2_max - pm.delta2)
        add("completes", np.min(stance.xi) / xi_pre - MIN_XI_FRACTION)
        ix2, iy2 = imp.impulses[1]
        size = math.hypot(ix2, iy2)
        add("impact_normal", iy2 / size)
        if math.isfinite(mu):
            mu_eff = mu * (1.0 - MARGIN_FRICTION)
            add("impact_friction", (mu_eff * iy2 - abs(ix2)) / size)
            add("stance_friction", np.concatenate([mu_eff * ry - rx, mu_eff * ry + rx]) / weight)
        add("normal_force", ry / weight - (lim.min_normal_force + MARGIN_NORMAL))
        add("clearance", (stance.swing_height - (lim.clearance + MARGIN_CLEARANCE)) / 0.01)
        if path.degree > 4:
            add("descent", self._descent(path))
        if lim.torque_max is not None:
            tmax = np.asarray(lim.torque_max, float)[:, None]
            room = tmax * (1.0 - MARGIN_TORQUE)
            add("torque", np.concatenate([((room - stance.torques) / tmax).ravel(),
                                          ((room + stance.torques) / tmax).ravel()]))
        if lim.speed is not None:
            lo, hi = lim.speed
            add("speed", [(stance.speed - lo) / max(lo, 1e-3), (hi - stance.speed) / hi])
        mfpt = math.nan
        if lim.mfpt is not None:
            key = (self._mfpt_key, z.tobytes())
            if key not in self._mfpt_cache:
                self._mfpt_cache[key] = surrogate_mfpt(biped, path, xi_pre, lim.height_std, friction=mu).mfpt
            mfpt = self._mfpt_cache[key]
            add("mfpt", math.log10(min(max(mfpt, 1.0), MFPT_CEILING) / lim.mfpt) / MFPT_SCALE)
        ineq = np.concatenate(ineq)
        self._n_ineq, self._groups = ineq.size, groups
        eq = np.array([(pm.V - (1.0 - pm.delta2) * xi_pre) / xi_pre])

        metrics = {"delta2": pm.delta2, "xi_pre": xi_pre, "cost_of_transport": stance.cost_of_transport,
                   "torque_squared": stance.torque_squared, "speed": stance.speed, "mfpt_surrogate": mfpt}
        if self.objective_name == "total_power":
            f = stance.cost_of_transport
        elif self.objective_name in ENERGY_OBJECTIVES:
            works = stance.works(self.actuators, self.regeneration, smooth=SMOOTH_POWER)
            f = measure_work(works, self.objective_name) / (weight * stance.step_length)
        elif self.objective_name == "torque_squared":
            f = stance.torque_squared
        elif self.objective_name == "delta2":
            f = pm.delta2
        elif self.external is not None:
            f = math.nan  # self.objective(z) computes it, only where it is needed
        else:
            f = -basin_width(biped, path, pm, xi_pre, mu)
        return Evaluation(True, float(f), eq, ineq, groups, metrics=metrics)

    def _descent(self, path) -> np.ndarray:
        """How far the swing-foot height is from having a lowest point above the ground after the
        simulator's touchdown guard (which ends the simulated step as no_touchdown): between
        DESCENT_POINTS samples from the impact up to the height's highest point after the guard,
        the slope d(height)/dth3 must be positive, and between that point and the guard negative,
        each by at least MIN_DESCENT_CURVATURE times the distance to the highest point, so that
        no plateau can hide a lowest point between the samples [m/rad, over 0.1 m/rad]. The
        highest point is the best of 101 samples refined by a parabola, so the samples move
        smoothly with the design (docs/decisions.md D103)."""
        guard = path.th3_i - GUARD_FRACTION * (path.th3_i - path.th3_f)
        dense = np.linspace(path.th3_f, guard, 101)
        height = self._swing_height(path, dense)
        k = int(np.clip(np.argmax(height), 1, dense.size - 2))
        y0, y1, y2 = height[k - 1:k + 2]
        curvature = y0 - 2.0 * y1 + y2
        shift = 0.5 * (y0 - y2) / curvature if curvature < 0 else 0.0
        top = float(np.clip(dense[k] + np.clip(shift, -1.0, 1.0) * (dense[1] - dense[0]), dense[1], guard))
        margins = []
        for low, high, sign in ((path.th3_f, top, 1.0), (top, guard, -1.0)):
            if high - low < 1e-6:  # the highest point is the guard: the foot only comes down
                margins.append(np.ones(DESCENT_POINTS - 1))
                continue
            th3 = np.linspace(low, high, DESCENT_POINTS)
            slope = np.diff(self._swing_height(path, th3)) / np.diff(th3)
            middle = 0.5 * (th3[1:] + th3[:-1])
            margins.append((sign * slope - MIN_DESCENT_CURVATURE * np.abs(top - middle)) / 0.1)
        return np.concatenate(margins)

    def _swing_height(self, path, th3):
        return self.biped.gen.swing_foot_vec(path.q(th3), self.biped.p)[1]

    # --- derivatives ------------------------------------------------------------------------------
    def derivatives(self, z):
        """Forward-difference gradient of the objective and Jacobians of eq and ineq (scaled z)."""
        z = np.asarray(z, float)
        base = self.evaluate(z)
        n = z.size
        grad = np.zeros(n)
        J_eq = np.zeros((base.eq.size, n))
        J_in = np.zeros((base.ineq.size, n))
        for j in range(n):
            # step inwards at the upper bound, so the design stays inside the box
            h = FD_STEP if z[j] + FD_STEP <= 1.0 else -FD_STEP
            zj = z.copy()
            zj[j] += h
            ev = self.evaluate(zj)
            if not ev.ok or ev.ineq.size != base.ineq.size:
                continue
            if self.external is None:
                grad[j] = (ev.objective - base.objective) / h
            J_eq[:, j] = (ev.eq - base.eq) / h
            J_in[:, j] = (ev.ineq - base.ineq) / h
        if self.external is not None:
            f0 = self.objective(z)
            for j in range(n):
                h = EXTERNAL_FD_STEP if z[j] + EXTERNAL_FD_STEP <= 1.0 else -EXTERNAL_FD_STEP
                zj = z.copy()
                zj[j] += h
                grad[j] = (self.objective(zj) - f0) / h
        return grad, J_eq, J_in


def basin_width(biped, path, pm, xi_pre: float, friction: float = math.inf) -> float:
    """(xi_max - xi_min) / xi_pre: the relative width of the basin of a cycle at xi_pre [-]
    (xi_max capped at 100 xi_pre where no reaction limit binds)."""
    prof, _ = node_profile(biped, path, pm)
    xi_max, _ = upper_edge(biped, pm, prof, friction=friction)
    return (min(xi_max, 100.0 * xi_pre) - pm.xi_min) / xi_pre


@dataclass
class OptimizationResult:
    """The best design found over every start.

    Attributes
    ----------
    gait : GaitParams
        The optimised gait (friction = the limit's).
    xi_pre : float
        Its cycle's pre-impact xi [(kg m^2/s)^2].
    values : dict
        Variable name -> optimised value.
    objective : float
        Objective at the optimum (unscaled) [objective's unit].
    feasible, converged : bool
        Every constraint holds (to ACTIVE_TOL); the solver reported success at that start.
    iterations, evaluations : int
        Solver iterations of the winning start; design evaluations over all starts.
    active : list of str
        Constraint groups (and variable bounds) active at the optimum.
    kkt_residual : float
        ||grad f - sum lambda grad c||_inf of the scaled problem (objective over the start's,
        variables over their ranges), the multipliers fitted by non-negative least squares over
        the active constraints and bounds [-].
    max_violation : float
        Largest constraint violation (scaled units) [-].
    best_start : int
        Which start won (0 = the given design).
    starts : list of dict
        Per start: objective, feasible, converged, iterations.
    seconds : float
        Wall time of the whole optimisation [s].
    """

    gait: GaitParams
    xi_pre: float
    values: dict
    objective: float
    feasible: bool
    converged: bool
    iterations: int
    evaluations: int
    active: list
    kkt_residual: float
    max_violation: float
    best_start: int
    starts: list
    seconds: float
    reason: str = ""


def violation(ev: Evaluation) -> float:
    """Largest violation of an evaluation's constraints (inf when it could not be evaluated)."""
    if not ev.ok:
        return math.inf
    return float(max(np.max(np.abs(ev.eq), initial=0.0), np.max(-ev.ineq, initial=0.0), 0.0))


def kkt(problem: GaitProblem, z) -> tuple[float, list]:
    """KKT residual and the active constraint groups at a scaled design ``z``."""
    ev = problem.evaluate(z)
    grad, J_eq, J_in = problem.derivatives(z)
    grad = grad / problem.f_scale
    active_rows = np.flatnonzero(ev.ineq <= KKT_ACTIVE_TOL)
    columns = [J_eq.T, -J_eq.T, J_in[active_rows].T]
    names = sorted({ev.groups[i] for i in active_rows})
    n = z.size
    at_lower = np.flatnonzero(z <= BOUND_TOL)
    at_upper = np.flatnonzero(z >= 1.0 - BOUND_TOL)
    if at_lower.size:
        columns.append(np.eye(n)[:, at_lower])
    if at_upper.size:
        columns.append(-np.eye(n)[:, at_upper])
    names += [f"bound:{problem.names[i]}" for i in (*at_lower, *at_upper)]
    A = np.hstack(columns)
    lam, _ = nnls(A, grad)
    residual = float(np.max(np.abs(A @ lam - grad)))
    return residual, names


def slsqp_constraints(problem: GaitProblem) -> list:
    """The problem's equality and inequality constraints, with their Jacobians, as SLSQP takes them."""
    return [
        {"type": "eq", "fun": lambda z: problem.evaluate(z).eq, "jac": lambda z: problem.derivatives(z)[1]},
        {"type": "ineq", "fun": lambda z: problem.evaluate(z).ineq, "jac": lambda z: problem.derivatives(z)[2]},
    ]


def optimize_gait(problem: GaitProblem, starts: int = 3, seed: int = 0, perturbation: float = 0.1,
                  method: str = "SLSQP", max_iterations: int = 100) -> OptimizationResult:
    """Run the solver from ``starts`` designs: the problem's start, then ``starts - 1`` seeded
    perturbations of it (normal, ``perturbation`` of each variable's range). Deterministic for a
    seed. The best feasible design found wins (the start itself counts, when it is feasible)."""
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    n = problem.z0.size
    initial = [problem.z0] + [np.clip(problem.z0 + perturbation * rng.standard_normal(n), 0.0, 1.0)
                              for _ in range(starts - 1)]
    fs = problem.f_scale

    def fun(z):
        return problem.objective(z) / fs

    def jac(z):
        return problem.derivatives(z)[0] / fs

    constraints = slsqp_constraints(problem)
    bounds = [(0.0, 1.0)] * n
    runs = []
    start_ev = problem.evaluate(problem.z0)
    if violation(start_ev) <= ACTIVE_TOL:
        runs.append((-1, problem.z0, False, 0))  # the given design, unchanged
    summaries = []
    for k, z_start in enumerate(initial):
        if not problem.evaluate(z_start).ok:
            summaries.append({"start": k, "objective": math.nan, "feasible": False, "converged": False,
                              "iterations": 0})
            continue
        if method == "SLSQP":
            res = minimize(fun, z_start, jac=jac, method="SLSQP", bounds=bounds, constraints=constraints,
                           options={"maxiter": max_iterations, "ftol": 1e-10})
        elif method == "COBYQA":  # derivative-free: one objective evaluation per iteration
            from scipy.optimize import Bounds, NonlinearConstraint

            nl = [NonlinearConstraint(lambda z: problem.evaluate(z).eq, 0.0, 0.0),
                  NonlinearConstraint(lambda z: problem.evaluate(z).ineq, 0.0, np.inf)]
            res = minimize(fun, z_start, method="COBYQA", bounds=Bounds(0.0, 1.0), constraints=nl,
                           options={"maxiter": max_iterations, "initial_tr_radius": COBYQA_RADIUS[0],
                                    "final_tr_radius": COBYQA_RADIUS[1],
                                    # its default sqrt(eps) would count the designs it reaches on the
                                    # cycle's equality (~1e-6 off) infeasible and return the start
                                    "feasibility_tol": ACTIVE_TOL})
            # a noisy objective: the best feasible design it visited, which need not be where it stopped
            visited = [np.frombuffer(key) for key in problem.visited_external()]
            feasible_visited = [v for v in visited if violation(problem.evaluate(v)) <= ACTIVE_TOL]
            if feasible_visited:
                best_seen = min(feasible_visited, key=problem.objective)
                if problem.objective(best_seen) < problem.objective(np.clip(res.x, 0.0, 1.0)):
                    res.x = best_seen
        else:
            from scipy.optimize import Bounds, NonlinearConstraint

            nl = [NonlinearConstraint(lambda z: problem.evaluate(z).eq, 0.0, 0.0,
                                      jac=lambda z: problem.derivatives(z)[1]),
                  NonlinearConstraint(lambda z: problem.evaluate(z).ineq, 0.0, np.inf,
                                      jac=lambda z: problem.derivatives(z)[2])]
            res = minimize(fun, z_start, jac=jac, method="trust-constr", bounds=Bounds(0.0, 1.0),
                           constraints=nl, options={"maxiter": max_iterations, "gtol": 1e-8, "xtol": 1e-10})
        z = np.clip(res.x, 0.0, 1.0)
        ev = problem.evaluate(z)
        feasible = violation(ev) <= ACTIVE_TOL
        iterations = int(getattr(res, "nit", 0) or 0)
        summaries.append({"start": k, "objective": problem.objective(z), "feasible": feasible,
                          "converged": bool(res.success), "iterations": iterations})
        runs.append((k, z, bool(res.success), iterations))

    def rank(run):
        ev = problem.evaluate(run[1])
        v = violation(ev)
        return (0 if v <= ACTIVE_TOL else 1, problem.objective(run[1]) if v <= ACTIVE_TOL else v)

    if not runs:
        gait, xi_pre = problem.gait_at(problem.z0)
        return OptimizationResult(gait, xi_pre, {}, math.nan, False, False, 0, problem.evaluations, [],
                                  math.nan, math.inf, -1, summaries, time.perf_counter() - t0,
                                  start_ev.reason or "no start could be evaluated")
    k, z, converged, iterations = min(runs, key=rank)
    return _result(problem, z, converged, iterations, k, summaries, t0)


def _result(problem: GaitProblem, z, converged: bool, iterations: int, start: int, summaries: list, t0: float,
            reason: str = "") -> OptimizationResult:
    """The OptimizationResult of a design ``z`` a solver ended at (``t0``: when it began)."""
    ev = problem.evaluate(z)
    residual, active = kkt(problem, z) if ev.ok else (math.nan, [])  # a design it could not evaluate
    gait, xi_pre = problem.gait_at(z)
    values = dict(zip(problem.names, problem.unscale(z).tolist()))
    v = violation(ev)
    if v > ACTIVE_TOL:
        reason = f"no feasible design found (largest violation {v:.3g}{'; ' + reason if reason else ''})"
    return OptimizationResult(gait, xi_pre, values, problem.objective(z), v <= ACTIVE_TOL, converged, iterations,
                              problem.evaluations, active, residual, v, start, summaries,
                              time.perf_counter() - t0, "" if v <= ACTIVE_TOL else reason)


# --- the front's solver: restoration, then a trust region that keeps feasibility (D491) -----------
#: The box of the trust region, half-widths in the scaled variables (each spans [0, 1]): the first,
#: the smallest (below it the descent has converged) and the largest. SLSQP alone steps by half
#: the range from its identity Hessian, onto designs where the MFPT is a plateau of 1 step (D470).
TRUST_RADIUS = (0.1, 1e-3, 0.5)
#: SLSQP iterations per box [-].
TRUST_INNER = 6
#: The restoration may take this many times the descent's iterations: from the optimum without
#: the requirement, the nearest design that meets N = 10 can be a third of the range away, through
#: designs whose MFPT is nearly flat (R = 0, paper robot: 31 iterations) [-].
RESTORE_BUDGET = 2
#: A box's best design must be cheaper by this (relative) to be a step; a smaller gain ends the
#: descent (converged): the front's own tolerance on a cost (``front.FRONT_TOL``). At 1e-4 the
#: descent crept on by 3e-4 a box to the end of its budget [-].
TRUST_GAIN = 1e-3


class _Reached(Exception):
    """Raised from SLSQP's callback to end it at an iterate (the first feasible one)."""


def feasible(problem: GaitProblem, z) -> bool:
    """Whether a scaled design meets every constraint (to ACTIVE_TOL)."""
    return violation(problem.evaluate(z)) <= ACTIVE_TOL


def _slsqp(problem: GaitProblem, fun, jac, z0, bounds, max_iterations: int, stop=None) -> tuple[int, list, str]:
    """SLSQP from ``z0`` on ``problem``'s constraints with objective ``fun`` / ``jac``, within
    ``bounds``: (iterations, every iterate from z0 to the last, its message). ``stop(z)`` true at an
    iterate ends it there."""
    iterates = [np.asarray(z0, float)]

    def record(zk):
        iterates.append(np.clip(np.asarray(zk, float), 0.0, 1.0))
        if stop is not None and stop(iterates[-1]):
            raise _Reached

    constraints = slsqp_constraints(problem)[0 if problem.evaluate(z0).eq.size else 1:]
    try:
        res = minimize(fun, z0, jac=jac, method="SLSQP", bounds=bounds, constraints=constraints,
                       options={"maxiter": max_iterations, "ftol": 1e-10}, callback=record)
    except _Reached:
        return len(iterates) - 1, iterates, "reached a feasible design"
    iterates.append(np.clip(res.x, 0.0, 1.0))
    return int(res.nit), iterates, str(res.message)


def restore(problem: GaitProblem, z, max_iterations: int, bounds=None) -> tuple:
    """The nearest design to ``z`` that meets every constraint, as SLSQP finds it: it minimises the
    squared distance to ``z`` (scaled variables) under the constraints, within ``bounds`` (default:
    the variables' ranges), and stops at its first feasible iterate. (design or None, iterations,
    SLSQP's message)."""
    anchor = np.asarray(z, float)
    iterations, iterates, message = _slsqp(
        problem, lambda x: float(np.sum((x - anchor) ** 2)), lambda x: 2.0 * (x - anchor), anchor,
        bounds if bounds is not None else [(0.0, 1.0)] * anchor.size, max_iterations,
        stop=lambda x: feasible(problem, x))
    met = [x for x in iterates if feasible(problem, x)]
    return (min(met, key=lambda x: float(np.sum((x - anchor) ** 2))) if met else None), iterations, message


def descend(problem: GaitProblem, z, max_iterations: int) -> tuple:
    """A cheaper feasible design from a feasible ``z``, by SLSQP inside a box around the design (a
    trust region): the box's cheapest feasible iterate, or failing one, its last iterate restored
    to feasibility within the box, is the next design when it is cheaper by TRUST_GAIN; the box
    doubles when that step reaches its edge and halves when there is none. Every design it passes
    through meets the constraints, so the cost only falls. (design, iterations, converged: the box
    shrank below TRUST_RADIUS[1] or the gain below TRUST_GAIN within ``max_iterations``)."""
    z = np.asarray(z, float)
    fs = problem.f_scale
    radius, smallest, largest = TRUST_RADIUS
    used = 0
    while used < max_iterations:
        if radius < smallest:
            return z, used, True
        cost = problem.objective(z)
        box = list(zip(np.maximum(z - radius, 0.0), np.minimum(z + radius, 1.0)))
        k, iterates, _ = _slsqp(problem, lambda x: problem.objective(x) / fs, lambda x: problem.derivatives(x)[0] / fs,
                                z, box, min(TRUST_INNER, max_iterations - used))
        used += max(k, 1)
        better = [x for x in iterates if feasible(problem, x) and problem.objective(x) < cost]
        last = iterates[-1]
        if not better and used < max_iterations and problem.evaluate(last).ok and problem.objective(last) < cost:
            fixed, k, _ = restore(problem, last, min(TRUST_INNER, max_iterations - used), bounds=box)
            used += max(k, 1)
            if fixed is not None and problem.objective(fixed) < cost:
                better = [fixed]
        if not better:
            radius *= 0.5
            continue
        step = min(better, key=problem.objective)
        gain = (cost - problem.objective(step)) / abs(cost)
        if np.max(np.abs(step - z)) > 0.9 * radius:
            radius = min(2.0 * radius, largest)
        z = step
        if gain < TRUST_GAIN:
            return z, used, True
    return z, used, False


def optimize_from(problem: GaitProblem, max_iterations: int = 40) -> OptimizationResult:
    """The front's solver (D491), from the problem's start ``z0``: restored to feasibility when it
    is not (``restore``, in at most RESTORE_BUDGET * ``max_iterations`` SLSQP iterations), then made
    cheaper without leaving it (``descend``, in at most ``max_iterations``). Its answer meets every
    constraint whenever the restoration found a design that does. Deterministic."""
    t0 = time.perf_counter()
    z = np.clip(problem.z0, 0.0, 1.0)
    if not problem.evaluate(z).ok:
        return _result(problem, z, False, 0, 0, [], t0, problem.evaluate(z).reason)
    used, message = 0, ""
    if not feasible(problem, z):
        found, used, message = restore(problem, z, RESTORE_BUDGET * max_iterations)
        if found is None:
            return _result(problem, z, False, used, 0, [], t0, f"the nearest-design restoration: {message}")
        z = found
    z, k, converged = descend(problem, z, max_iterations)
    return _result(problem, z, converged, used + k, 0, [], t0)
