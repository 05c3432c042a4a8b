"""Passive walking: the Poincaré map of the compass gait with arc feet, its gaits, modes and basin.

The section is just after heel strike; its state is ``s = (th1, dth1, dth2)`` [rad, rad/s, rad/s]
(the swing angle is then ``-th1``: with equal legs both feet touch the slope only when the legs are
symmetric about its normal). ``step_map`` integrates single support (``sim/passive_kernels.py``,
compiled with the model by numba) and applies the heel strike.

Gaits are followed along a branch (``gait_at``): found once at R = 0 on the reference slope by
iterating the map from the small-slope guess, then continued in the slope and in the radius on a
fixed grid of nodes, each node's gait the Newton correction of the previous two nodes' secant
prediction. A gait at a given point is therefore a pure function of the point (whatever else a
worker computed), and where the continuation fails the branch has ended: no gait is reported there,
never an extrapolated one (``docs/decisions.md`` D62).

Example
-------
>>> from arcstudy.model.passive import PassiveParams
>>> gait = gait_at(PassiveParams(radius=0.3))                  # doctest: +SKIP
>>> gait.found, abs(modes(gait).speed_mode)                     # doctest: +SKIP
(True, 0.6889...)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from arcstudy.model.passive import PassiveParams

#: Integration and solver settings (recorded in every table's provenance by the study).
SOLVER_SETTINGS = {
    "integrator": "RK4, fixed step, heel strike by regula falsi on the last step",
    "dt": 2e-3,                  # [s]; energy drift over a step ~4e-12 relative, gait state within 1e-8 of dt = 1 ms
    "step_time_limit": 10.0,     # [s]
    "fall_angle": 1.4,           # stance angle past which the walker has fallen forward [rad]
    "newton_tol": 1e-12,         # max |P(s) - s| accepted as converged
    "gait_tol": 1e-10,           # a gait's residual at most this (tests)
    "jacobian_step": 1e-6,       # relative central-difference step of the map's Jacobian
    "radius_node": 0.02,         # continuation grid in R / l
    "slope_node": 0.002,         # continuation grid in the slope [rad]
    "reference_slope": 0.01,     # where the branch is seeded, at R = 0 [rad]
    "seed_iterations": 400,
    "slope_tangent_step": 1e-4,  # relative step of d s*/d gamma
    "basin_tol": 2e-3,           # bisection tolerance on the scale s
    "basin_max_scale": 3.0,
}

#: What a failed step is called in a row's status.
OUTCOMES = {0: "ok", 1: "fell_backward", 2: "fell_forward", 3: "lift_off", 4: "step_timeout", 5: "integration_failed"}


def kernels():
    """The compiled module (model functions + kernels), from the numba cache after the first call."""
    from arcstudy.sim.passive_compile import load_passive_kernels

    return load_passive_kernels()


@dataclass(frozen=True)
class Step:
    """One step of the map: from a section state to the next one.

    Attributes
    ----------
    status : str
        "ok", or why the step did not end in an admissible heel strike (``fell_backward``,
        ``fell_forward`` (past the fall angle, or the normal force vanishing with the stance leg past
        the normal and the swing leg never ahead of it), ``lift_off`` (before that), ``step_timeout``, ``impact_pulls``: the landing foot would
        need a negative normal impulse, ``trailing_foot_held``: the trailing foot would not leave the
        slope).
    next : ndarray (3,)
        The section state after the strike (NaN if the step failed).
    pre : ndarray (4,)
        State just before the strike [rad, rad, rad/s, rad/s].
    period : float
        Duration of single support [s].
    impulse : ndarray (2,)
        Impulse on the landing foot, (along, normal to) the slope [N s].
    trailing_vy : float
        Normal velocity of the trailing foot just after the strike [m/s] (> 0: it leaves).
    """

    status: str
    next: np.ndarray
    pre: np.ndarray
    period: float
    impulse: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))
    trailing_vy: float = math.nan

    @property
    def ok(self) -> bool:
        return self.status == "ok"


def full_state(s) -> np.ndarray:
    """Section state (th1, dth1, dth2) -> the single-support state (th1, th2 = -th1, dth1, dth2)."""
    return np.array([s[0], -s[0], s[1], s[2]], dtype=float)


def single_support(params: PassiveParams, x0) -> tuple[str, float, np.ndarray]:
    """Integrate single support from state x0 to heel strike: (status, duration [s], final state)."""
    k = kernels()
    out = np.empty(4)
    code, t = k.integrate_step(np.asarray(x0, dtype=float), params.vector(), SOLVER_SETTINGS["dt"],
                               SOLVER_SETTINGS["step_time_limit"], SOLVER_SETTINGS["fall_angle"], out)
    return OUTCOMES[int(code)], float(t), out


def heel_strike(params: PassiveParams, pre) -> np.ndarray:
    """The impact at a pre-strike state: [state after (relabelled) x4, impulse x2, v_trailing, v_landing]."""
    out = np.empty(8)
    kernels().impact(np.asarray(pre, dtype=float), params.vector(), out)
    return out


def step_map(params: PassiveParams, s) -> Step:
    """One step of the Poincaré map from section state s."""
    status, period, pre = single_support(params, full_state(s))
    nan3 = np.full(3, np.nan)
    if status == "lift_off" and pre[0] < 0.0 and pre[0] + pre[1] < 0.0:
        # the stance leg past the normal and the swing leg never ahead of its mirror image (a heel
        # strike is th1 + th2 crossing zero downwards): the walker topples over its stance foot
        status = "fell_forward"
    if status != "ok":
        return Step(status, nan3, pre, period)
    after = heel_strike(params, pre)
    impulse = after[4:6].copy()
    if not impulse[1] > 0.0:
        return Step("impact_pulls", nan3, pre, period, impulse, float(after[6]))
    if not after[6] > 0.0:
        return Step("trailing_foot_held", nan3, pre, period, impulse, float(after[6]))
    return Step("ok", np.array([after[0], after[2], after[3]]), pre, period, impulse, float(after[6]))


def step_length(params: PassiveParams, s, pre) -> float:
    """Distance along the slope between the stance contact point and the landing one [m].

    The stance foot's contact point rolls forward by ``R (th1_start - th1_end)``; the landing foot's
    is below its arc centre, ``(l - R)(sin th2 - sin th1)`` ahead of the stance foot's.
    """
    R, l = params.radius, params.leg_length
    return R * (s[0] - pre[0]) + (l - R) * (math.sin(pre[1]) - math.sin(pre[0]))


# --- fixed points ----------------------------------------------------------------------------------

def _residual(params, s):
    step = step_map(params, s)
    return (step.next - s) if step.ok else None


def map_jacobian(params: PassiveParams, s, rel_step: float | None = None) -> np.ndarray | None:
    """dP/ds at s by central differences, step ``rel_step * max(|s_j|, 0.1)``; None if a step fails."""
    rel_step = SOLVER_SETTINGS["jacobian_step"] if rel_step is None else rel_step
    s = np.asarray(s, dtype=float)
    J = np.empty((3, 3))
    for j in range(3):
        h = rel_step * max(abs(s[j]), 0.1)
        plus, minus = s.copy(), s.copy()
        plus[j] += h
        minus[j] -= h
        a, b = step_map(params, plus), step_map(params, minus)
        if not (a.ok and b.ok):
            return None
        J[:, j] = (a.next - b.next) / (2 * h)
    return J


def newton(params: PassiveParams, guess, max_iter: int = 30) -> np.ndarray | None:
    """A fixed point of the map by Newton's method (Jacobian by central differences); None if not found."""
    s = np.asarray(guess, dtype=float)
    tol = SOLVER_SETTINGS["newton_tol"]
    best = math.inf
    for _ in range(max_iter):
        r = _residual(params, s)
        if r is None or not np.all(np.isfinite(r)):
            return None
        size = float(np.max(np.abs(r)))
        if size < tol:
            return s
        if size > 1e3 * best:  # diverging
            return None
        best = min(best, size)
        J = map_jacobian(params, s)
        if J is None:
            return None
        try:
            delta = np.linalg.solve(J - np.eye(3), -r)
        except np.linalg.LinAlgError:
            return None
        s = s + delta
        if not (s[0] > 0 and s[1] < 0):  # a gait starts ahead of the stance foot, falling forward
            return None
    r = _residual(params, s)
    if r is not None and float(np.max(np.abs(r))) < SOLVER_SETTINGS["gait_tol"]:
        return s
    return None


def _small_slope_guess(params: PassiveParams) -> np.ndarray:
    """Where to start iterating the map: the small-slope scaling of passive gaits, a step angle
    ``~ gamma^(1/3)`` (Garcia et al. 1998's simplest walker), with the ratios of the rates to it
    of the Goswami walker's stable gait (only a start: the map's iteration finds the gait)."""
    a = 0.72 * params.slope ** (1.0 / 3.0)
    w = a / params.time_scale
    return np.array([a, -1.5 * w, -1.2 * w])


@lru_cache(maxsize=64)
def _seed(params: PassiveParams) -> tuple | None:
    """The gait at R = 0 on the reference slope: iterate the map until it settles, then Newton."""
    base = params.replace(radius=0.0, slope=SOLVER_SETTINGS["reference_slope"])
    s = _small_slope_guess(base)
    for _ in range(SOLVER_SETTINGS["seed_iterations"]):
        step = step_map(base, s)
        if not step.ok:
            return None
        moved = float(np.max(np.abs(step.next - s)))
        s = step.next
        if moved < 1e-6:
            break
    found = newton(base, s)
    return None if found is None else tuple(found)


@dataclass(frozen=True)
class Gait:
    """A period-one gait at one point, or where the branch that should reach it ended.

    Attributes
    ----------
    params : PassiveParams
    found : bool
    state : ndarray (3,) or None
        Section state of the gait (th1, dth1, dth2) [rad, rad/s, rad/s].
    status : str
        "ok", or why there is no gait: ``no_gait`` (the branch ended before this point),
        ``no_seed`` (no gait at R = 0 on the reference slope to start from), or the failure of
        the gait's own step.
    branch_end : float
        For ``no_gait``: the last radius [m] (or slope [rad], see ``branch_end_key``) with a gait.
    branch_end_key : str
    """

    params: PassiveParams
    found: bool
    state: np.ndarray | None
    status: str
    branch_end: float = math.nan
    branch_end_key: str = ""


def _predict(nodes, states, at):
    """Linear (secant) prediction at ``at`` from the last one or two (node, state) pairs."""
    if len(states) < 2:
        return np.asarray(states[-1])
    (x0, x1), (s0, s1) = nodes[-2:], (np.asarray(states[-2]), np.asarray(states[-1]))
    return s1 + (s1 - s0) * (at - x1) / (x1 - x0)


def _correct(params: PassiveParams, nodes, states, at):
    """Newton from the secant prediction at ``at``, then from the last state; None if neither converges."""
    found = newton(params, _predict(nodes, states, at))
    if found is None and len(states) >= 2:
        found = newton(params, np.asarray(states[-1]))
    return found


def _last_reached(params_at, lo: float, hi: float, state) -> float:
    """Where between a node with a gait (lo) and one without (hi) the branch ends, by bisection."""
    for _ in range(8):
        mid = 0.5 * (lo + hi)
        found = newton(params_at(mid), state)
        if found is None:
            hi = mid
        else:
            lo, state = mid, found
    return lo


def _nodes(start: float, stop: float, spacing: float) -> list[float]:
    """Grid nodes from start to stop: the multiples of ``spacing`` strictly between, then stop."""
    sign = 1.0 if stop >= start else -1.0
    nodes = [start]
    k = math.floor(start / spacing + 1e-9) + 1 if sign > 0 else math.ceil(start / spacing - 1e-9) - 1
    while sign * (k * spacing - stop) < -1e-12:
        nodes.append(k * spacing)
        k += int(sign)
    if abs(stop - nodes[-1]) > 1e-12:
        nodes.append(stop)
    return nodes


@lru_cache(maxsize=256)
def _on_slope(params: PassiveParams):
    """(state or None, last slope with a gait) at R = 0 on ``params.slope``, continued from the seed."""
    seed = _seed(params.replace(radius=0.0, slope=SOLVER_SETTINGS["reference_slope"]))
    if seed is None:
        return None, math.nan
    base = params.replace(radius=0.0)
    nodes = _nodes(SOLVER_SETTINGS["reference_slope"], params.slope, SOLVER_SETTINGS["slope_node"])
    states = [np.asarray(seed)]
    for i in range(1, len(nodes)):
        found = _correct(base.replace(slope=nodes[i]), nodes[:i], states, nodes[i])
        if found is None:
            end = _last_reached(lambda g: base.replace(slope=g), nodes[i - 1], nodes[i], states[-1])
            return None, end
        states.append(found)
    return tuple(states[-1]), params.slope


@lru_cache(maxsize=2048)
def _radius_node(base: PassiveParams, index: int):
    """The gait at R = index * radius_node * l on ``base`` (whose radius is 0), or None past the end."""
    if index == 0:
        return _on_slope(base)[0]
    spacing = SOLVER_SETTINGS["radius_node"] * base.leg_length
    previous = [_radius_node(base, i) for i in range(max(0, index - 2), index)]
    if previous[-1] is None:
        return None
    nodes = [i * spacing for i in range(max(0, index - 2), index)]
    found = _correct(base.replace(radius=index * spacing), nodes, previous, index * spacing)
    return None if found is None else tuple(found)


def gait_at(params: PassiveParams) -> Gait:
    """The period-one gait at ``params``, continued along the branch from R = 0 (see the module doc).

    Returns
    -------
    Gait
        ``found`` False with status ``no_seed`` or ``no_gait`` (and where the branch ended) when the
        branch does not reach this point.
    """
    base = params.replace(radius=0.0)
    state, reached = _on_slope(base)
    if state is None:
        status = "no_seed" if math.isnan(reached) else "no_gait"
        return Gait(params, False, None, status, reached, "slope")
    spacing = SOLVER_SETTINGS["radius_node"] * params.leg_length
    last = int(math.floor(params.radius / spacing + 1e-9))
    at = lambda r: params.replace(radius=r)  # noqa: E731
    for index in range(1, last + 1):
        if _radius_node(base, index) is None:
            end = _last_reached(at, (index - 1) * spacing, index * spacing, _radius_node(base, index - 1))
            return Gait(params, False, None, "no_gait", end, "radius")
    if abs(params.radius - last * spacing) < 1e-12:
        return Gait(params, True, np.asarray(_radius_node(base, last)), "ok")
    indices = range(max(0, last - 1), last + 1)
    found = _correct(params, [i * spacing for i in indices], [_radius_node(base, i) for i in indices], params.radius)
    if found is None:
        end = _last_reached(at, last * spacing, params.radius, _radius_node(base, last))
        return Gait(params, False, None, "no_gait", end, "radius")
    return Gait(params, True, found, "ok")


# --- modes -----------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Modes:
    """Eigenvalues of the linearised map at a gait and which of them is which.

    Attributes
    ----------
    eigenvalues : ndarray (3,) complex
        Sorted by decreasing modulus.
    speed_mode : complex
        The eigenvalue whose eigenvector is best aligned with the tangent d s*/d gamma of the gait
        family (McGeer's shift to a faster or slower gait).
    alignment : float
        |cos| of the angle between that eigenvector and the tangent, in the dimensionless state
        (rates times sqrt(l/g)) [-].
    totter_mode : complex
        The largest in modulus of the two others.
    tangent : ndarray (3,)
        d s*/d gamma [rad/rad, rad/s/rad, rad/s/rad].
    """

    eigenvalues: np.ndarray
    speed_mode: complex
    alignment: float
    totter_mode: complex
    tangent: np.ndarray

    @property
    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.eigenvalues)))


def slope_tangent(gait: Gait) -> np.ndarray | None:
    """d s*/d gamma at the gait, by central differences of the fixed point in the slope."""
    h = SOLVER_SETTINGS["slope_tangent_step"] * gait.params.slope
    up = newton(gait.params.replace(slope=gait.params.slope + h), gait.state)
    down = newton(gait.params.replace(slope=gait.params.slope - h), gait.state)
    if up is None or down is None:
        return None
    return (up - down) / (2 * h)


def modes(gait: Gait, rel_step: float | None = None) -> Modes | None:
    """Eigenvalues, speed and totter modes of the gait's linearised map; None if they cannot be had."""
    J = map_jacobian(gait.params, gait.state, rel_step)
    tangent = slope_tangent(gait)
    if J is None or tangent is None:
        return None
    values, vectors = np.linalg.eig(J)
    order = np.argsort(-np.abs(values), kind="stable")
    values, vectors = values[order], vectors[:, order]
    scale = np.array([1.0, gait.params.time_scale, gait.params.time_scale])
    t = scale * tangent
    t = t / np.linalg.norm(t)
    alignments = [abs(np.vdot(scale * vectors[:, i], t)) / np.linalg.norm(scale * vectors[:, i]) for i in range(3)]
    speed = int(np.argmax(alignments))
    others = [i for i in range(3) if i != speed]
    totter = max(others, key=lambda i: abs(values[i]))
    return Modes(values, complex(values[speed]), float(alignments[speed]), complex(values[totter]), tangent)


# --- basin -----------------------------------------------------------------------------------------

def survives(gait: Gait, scale: float, steps: int) -> bool:
    """Whether the walker started at the gait with its stance rate scaled by ``scale`` walks
    ``steps`` steps and ends closer to the gait than it started (dimensionless state distance)."""
    weights = np.array([1.0, gait.params.time_scale, gait.params.time_scale])
    s = np.array(gait.state, dtype=float)
    s[1] *= scale
    start = np.linalg.norm(weights * (s - gait.state))
    for _ in range(steps):
        step = step_map(gait.params, s)
        if not step.ok:
            return False
        s = step.next
    return bool(np.linalg.norm(weights * (s - gait.state)) < start)


def basin_edges(gait: Gait, steps: int) -> tuple[float, float]:
    """(lowest, highest) scale s of the initial stance rate s * dth1* that survives (``survives``),
    each by bisection outwards from s = 1 [-]; the highest is capped at ``basin_max_scale``."""
    tol = SOLVER_SETTINGS["basin_tol"]

    def edge(direction: float, limit: float) -> float:
        good, distance = 1.0, 0.02
        while True:
            trial = 1.0 + direction * distance
            if direction * (trial - limit) >= 0:
                if survives(gait, limit, steps):
                    return limit
                bad = limit
                break
            if not survives(gait, trial, steps):
                bad = trial
                break
            good, distance = trial, 2 * distance
        while abs(bad - good) > tol:
            mid = 0.5 * (good + bad)
            if survives(gait, mid, steps):
                good = mid
            else:
                bad = mid
        return good

    return edge(-1.0, 0.0), edge(+1.0, SOLVER_SETTINGS["basin_max_scale"])


def warm_up() -> float:
    """Compile (or load from numba's cache) the passive walker's kernels; seconds taken.

    ``run_sweep`` calls it once before the workers start (the passive study's ``warm_up``), so that
    they do not all compile.
    """
    import time

    start = time.perf_counter()
    params = PassiveParams()
    step_map(params, _small_slope_guess(params))
    return time.perf_counter() - start
