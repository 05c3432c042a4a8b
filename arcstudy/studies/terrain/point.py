"""Terrain study: how many steps each gait walks on random ground before it falls.

Per point (one robot and gait) and per roughness ``height_std``:

- **Monte Carlo**: ``runs`` walks from the cycle, each step landing on a height drawn from the
  distribution, until a fall or ``max_steps``; the MFPT is the geometric MLE with its 95 %
  profile-likelihood interval, censored runs included (``analysis.first_passage``). Run r of a
  point draws from ``numpy.random.SeedSequence(seed, spawn_key=(point key, roughness key, r))``,
  the point key a hash of the robot and gait, so a run's heights never depend on workers, batches
  or backend.
- **Markov chain**: the step-to-step map meshed over the pre-impact state (xi, h) with one-step
  full simulations (``terrain_mesh``, cached on disk), turned into transition probabilities by the
  height distribution (``analysis.markov``): ``mfpt_markov`` from the cycle and ``lambda2``.
- **Gait sensitivity norm** (Hobbelen & Wisse): the impulse responses of the gait indicators
  (pre-impact xi / xi_c and step duration / T_c) to one step of unit height, by central
  differences of two simulations, their squares summed (the tail beyond ``gsn_steps`` as the
  geometric series of ratio delta2^2, the zero dynamics' decay).
"""

from __future__ import annotations

import hashlib
import math
from collections import Counter
from dataclasses import dataclass

import numpy as np

from ...analysis.first_passage import geometric_mfpt, survival_curve
from ...analysis.markov import ChainResult, StepMesh, analyse_chain, analyse_chain_mixture
from ...model.params import GaitParams, RobotParams
from ...sim.hybrid import cycle_start_state
from ..common import PointFailure, base_row, failure_rows, require_walkable_cycle
from ..control import ControlTally, walk_work
from .tables import FALLS
from ..step_height.point import bisect_limit, make_simulator, prepare_cycle
from .mesh import build_mesh

SOLVER_SETTINGS = {
    "mfpt_mc": "geometric MLE falls / (falls + completed steps); 95 % profile-likelihood interval",
    "mfpt_markov": "(I - Q) m = 1 on the mesh of pre-impact (xi, h), linear in xi, fall absorbing",
    "gsn": "central differences of +-gsn_eps single steps, indicators xi/xi_c and duration/T_c",
    "random_streams": "SeedSequence(seed, spawn_key=(hash(robot, gait), roughness index, run))",
    "monte_carlo_tolerance": "terrain.mc_rtol (rtol = atol of the walks) when set, else terrain.rtol, terrain.atol",
}

#: The falls counted by name in ``terrain``; anything else is ``falls_other``.
FAILURES = tuple(name for name in FALLS if name != "other")


def roughnesses(options) -> tuple[float, ...]:
    """``height_std`` as a tuple (a number or a list in the config) [m]."""
    value = options.height_std
    return tuple(value) if isinstance(value, (tuple, list)) else (float(value),)


def push_levels(options) -> tuple[float, ...]:
    """``push_std`` as a tuple (a number or a list in the config) [N s]."""
    value = getattr(options, "push_std", 0.0)
    return tuple(value) if isinstance(value, (tuple, list)) else (float(value),)


#: The random streams of a run besides its heights: spawn_key (point, roughness, run, stream).
PUSH_STREAM, MASS_STREAM, SENSOR_STREAM = 1, 2, 3


def disturbance_stream(seed: int, key: int, roughness_index: int, run: int, stream: int) -> np.random.Generator:
    """Run r's stream of one disturbance: independent of its heights' (``run_stream``) and of the
    other disturbances', and the same for every push_std (a larger push_std scales the same draws)."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(key, roughness_index, run, stream)))


@dataclass(frozen=True)
class Disturbances:
    """One row's disturbances (the terrain options' push_std, mass_std, sensor_std)."""

    push_std: float = 0.0
    mass_std: float = 0.0
    sensor_std: float = 0.0

    @property
    def any(self) -> bool:
        return self.push_std > 0 or self.mass_std > 0 or self.sensor_std > 0

    def draw(self, seed: int, key: int, s_index: int, run: int, steps: int, robot: RobotParams) -> dict:
        """Run r's ``Simulator.run`` / ``walks`` keywords: its pushes [N s], sensor offsets
        (steps, 6) and plant (masses and inertias scaled per body by 1 + mass_std z, z normal,
        at least 0.1)."""
        out = {}
        if self.push_std > 0:
            out["push"] = self.push_std * disturbance_stream(seed, key, s_index, run, PUSH_STREAM).normal(size=steps)
        if self.sensor_std > 0:
            out["noise"] = self.sensor_std * disturbance_stream(seed, key, s_index, run, SENSOR_STREAM).normal(
                size=(steps, 6))
        if self.mass_std > 0:
            z = disturbance_stream(seed, key, s_index, run, MASS_STREAM).normal(size=3)
            scale = np.maximum(1.0 + self.mass_std * z, 0.1)
            changes = {}
            for body, c in zip(("torso", "thigh", "shank"), scale):
                changes[f"{body}_mass"] = getattr(robot, f"{body}_mass") * float(c)
                changes[f"{body}_inertia"] = getattr(robot, f"{body}_inertia") * float(c)
            out["plant"] = robot.replace(**changes)
        return out


def chain_unavailable(d: Disturbances) -> str:
    """Why the Markov chain cannot include a row's disturbances ("" when it can)."""
    reasons = []
    if d.mass_std > 0:
        reasons.append("mass_std (a plant drawn per walk: not a step-to-step Markov chain on (xi, h))")
    if d.sensor_std > 0:
        reasons.append("sensor_std (offsets of six measured quantities per step: the chain's state and "
                       "mesh would need them as dimensions)")
    return "the chain is not available for " + " and ".join(reasons) if reasons else ""


def point_key(robot: RobotParams, gait: GaitParams) -> int:
    """A 32-bit integer of the robot's and gait's parameters (the point's part of the seed).

    Parameters at an empty default (``extra_coefficients: []``, the quartic path) are left out, so
    that a parameter added later does not move the random streams of every existing point."""
    text = repr((robot.vector().tolist(), sorted((k, repr(v)) for k, v in vars(gait).items() if v != ())))
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:4], "little")


def draw_heights(rng: np.random.Generator, std: float, distribution: str, n: int) -> np.ndarray:
    """``n`` step heights of zero mean and standard deviation ``std`` [m]."""
    if std == 0.0:
        return np.zeros(n)
    if distribution == "normal":
        return rng.normal(0.0, std, n)
    half = math.sqrt(3.0) * std
    return rng.uniform(-half, half, n)


def run_stream(seed: int, key: int, roughness_index: int, run: int) -> np.random.Generator:
    """The random stream of one run: independent of every other (seed, point, roughness, run)."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(key, roughness_index, run)))


def walk(sim, q0, dq0, heights) -> tuple[int, str]:
    """(steps completed without a fall, "ok" if none happened or the fall's name)."""
    completed, failure, _ = _walk(sim, q0, dq0, heights)
    return completed, failure


def _walk(sim, q0, dq0, heights, **disturbances) -> tuple[int, str, list]:
    """``walk``'s answer and the walk's step records (``disturbances``: ``Simulator.run``'s push, noise, plant)."""
    result = sim.run(q0, dq0, len(heights), record=False, ground=list(heights), **disturbances)
    completed = sum(1 for rec in result.steps if rec.status == "ok")
    if result.status == "ok":
        completed = len(heights)
    return completed, result.status, result.steps


#: Walks drawn at once by the Monte Carlo (bounds the heights held: 512 x max_steps).
WALK_CHUNK = 512


def walk_simulator(g, options, sim=None):
    """The Monte Carlo's simulator: ``sim`` (``make_simulator(g, options)``), or one at
    ``options.mc_rtol`` (relative and absolute) when that is set."""
    if options.mc_rtol is None:
        return sim if sim is not None else make_simulator(g, options)
    return make_simulator(g, options.model_copy(update={"rtol": options.mc_rtol, "atol": options.mc_rtol}))


def monte_carlo(walker, q0, dq0, options, key: int, s_index: int, std: float) -> tuple[np.ndarray, list]:
    """Steps completed and outcome of each of ``options.runs`` walks from (q0, dq0) on roughness
    ``std`` without other disturbances (``monte_carlo_walks``' first two answers)."""
    steps, failures, _ = monte_carlo_walks(walker, q0, dq0, options, key, s_index, std)
    return steps, failures


def monte_carlo_walks(walker, q0, dq0, options, key: int, s_index: int, std: float,
                      disturbances: Disturbances = Disturbances(), robot: RobotParams | None = None):
    """Steps completed and outcome of each of ``options.runs`` walks from (q0, dq0) on roughness
    ``std``, run r on the heights of ``run_stream(options.seed, key, s_index, r)`` and the
    disturbances of ``Disturbances.draw``, by ``Simulator.walks`` (no step records). With no
    disturbance every run is the same walk: one is run.

    Returns
    -------
    steps : ndarray (runs,), failures : list of str
    grazes : ndarray (runs, 2)
        A scuff's depth [m] and duration [s] (0 where the walk did not end in a scuff), from the
        walk run again with its statistics (``Simulator.run``, the same steps).
    """
    if std == 0.0 and not disturbances.any:
        completed, status = walker.walks(q0, dq0, np.zeros((1, options.max_steps)))
        grazes = _grazes(walker, q0, dq0, status[:1], lambda r: (np.zeros(options.max_steps), {}))
        return np.full(options.runs, completed[0]), status * options.runs, np.repeat(grazes, options.runs, axis=0)
    steps, failures = np.zeros(options.runs, int), []
    grazes = np.zeros((options.runs, 2))

    def draws(r):
        heights = draw_heights(run_stream(options.seed, key, s_index, r), std, options.distribution, options.max_steps)
        return heights, disturbances.draw(options.seed, key, s_index, r, options.max_steps, robot)

    for first in range(0, options.runs, WALK_CHUNK):
        block = range(first, min(first + WALK_CHUNK, options.runs))
        drawn = [draws(r) for r in block]
        heights = np.array([h for h, _ in drawn])
        extra = {}
        if disturbances.push_std > 0:
            extra["push"] = np.array([d["push"] for _, d in drawn])
        if disturbances.sensor_std > 0:
            extra["noise"] = np.array([d["noise"] for _, d in drawn])
        if disturbances.mass_std > 0:
            extra["plants"] = [d["plant"] for _, d in drawn]
        completed, status = walker.walks(q0, dq0, heights, **extra)
        steps[block.start:block.stop] = completed
        failures.extend(status)
        grazes[block.start:block.stop] = _grazes(walker, q0, dq0, status, drawn.__getitem__)
    return steps, failures, grazes


def _grazes(sim, q0, dq0, status, drawn) -> np.ndarray:
    """(depth, duration) of each walk that ended in a scuff (0 for the others), from its run with
    statistics: ``drawn(i)`` gives walk i's heights and disturbance keywords."""
    out = np.zeros((len(status), 2))
    for i, name in enumerate(status):
        if name != "scuff":
            continue
        heights, extra = drawn(i)
        result = sim.run(q0, dq0, len(heights), record=False, ground=list(heights), **extra)
        last = result.steps[-1]
        out[i] = last.scuff_depth, last.scuff_duration
    return out


def walk_measured(sim, q0, dq0, heights, tally) -> tuple[int, str, list]:
    """``_walk``, with the walk's actuator work added to ``tally`` (``control.walk_work``)."""
    result, works, distance, steps = walk_work(sim, q0, dq0, heights, tally.actuators)
    tally.add_work(works, distance, steps)
    completed = len(heights) if result.status == "ok" else sum(1 for rec in result.steps if rec.status == "ok")
    return completed, result.status, result.steps


def _step_columns(std: float, run: int, records: list) -> dict:
    """The ``terrain_steps`` columns of one walk."""
    return {"height_std": np.full(len(records), std), "run": np.full(len(records), run, np.int64),
            "step": [rec.step for rec in records], "ground_height": [rec.ground_height for rec in records],
            "xi_pre": [rec.xi_pre for rec in records], "duration": [rec.duration for rec in records],
            "step_status": [rec.status for rec in records]}


def gait_sensitivity(sim, q0, dq0, xi_c: float, delta2: float, eps: float, steps: int) -> dict:
    """Gait sensitivity norm to one step of height (xi/xi_c and duration/T_c as indicators).

    Returns
    -------
    dict
        ``gsn`` [1/m], ``gsn_xi`` (the xi part alone) [1/m], ``step_time`` T_c [s]; NaNs when a
        perturbed walk falls.
    """
    level = sim.run(q0, dq0, 1, record=False)
    up = sim.run(q0, dq0, steps, record=False, ground=[eps])
    down = sim.run(q0, dq0, steps, record=False, ground=[-eps])
    if not (level.success and up.success and down.success):
        return {"gsn": math.nan, "gsn_xi": math.nan, "step_time": math.nan}
    period = level.steps[0].duration
    r_xi = np.array([(a.xi_pre - b.xi_pre) for a, b in zip(up.steps, down.steps)]) / (2 * eps * xi_c)
    r_t = np.array([(a.duration - b.duration) for a, b in zip(up.steps, down.steps)]) / (2 * eps * period)
    rho2 = min(delta2 * delta2, 0.999999) ** 2
    tail = rho2 / (1.0 - rho2)  # the responses decay like delta2^k beyond the simulated steps
    sum_xi = float(np.sum(r_xi ** 2) + r_xi[-1] ** 2 * tail)
    sum_t = float(np.sum(r_t ** 2) + r_t[-1] ** 2 * tail)
    return {"gsn": math.sqrt(sum_xi + sum_t), "gsn_xi": math.sqrt(sum_xi), "step_time": period}


def _with_node(low: float, node: float, high: float, n: int, spacing) -> np.ndarray:
    """``n`` increasing values from ``low`` to ``high`` with ``node`` among them, ``spacing`` a
    monotone map of [0, 1] onto the values (so the start state is a mesh node, not interpolated)."""
    if n < 3 or not low < node < high:
        return np.array([spacing(t) for t in np.linspace(0.0, 1.0, n)])
    share = float(np.clip(round((n - 1) * _inverse(spacing, node, low, high)), 1, n - 2))
    below = np.linspace(0.0, 1.0, int(share) + 1)
    above = np.linspace(0.0, 1.0, n - int(share))
    u_node = _inverse(spacing, node, low, high)
    values = np.concatenate([[spacing(u_node * t) for t in below[:-1]],
                             [spacing(u_node + (1.0 - u_node) * t) for t in above]])
    values[len(below) - 1] = node
    return values


def _inverse(spacing, value: float, low: float, high: float) -> float:
    a, b = 0.0, 1.0
    for _ in range(60):
        c = 0.5 * (a + b)
        a, b = (c, b) if spacing(c) < value else (a, c)
    return 0.5 * (a + b)


def mesh_grids(sim, g, options, q0, dq0, spread: float, n_xi: int | None = None,
               cap_low: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The mesh's xi starts and height grid (``n_xi`` xi nodes, default ``options.mesh_xi``).

    Heights: from the largest single step down to the largest step up that the cycle survives
    *for one step* (the states the walk can be in), with 0 a node. xi: from the basin's lower edge
    (or ``mesh_xi_span_sigmas`` stationary standard deviations of xi below xi_c, the GSN's xi part
    times the largest roughness, if that is higher) to as many above, with xi_c a node, spaced
    geometrically in the distance from just below the lower edge: the risk of rocking back grows
    steeply towards that edge, so that is where the mesh needs its nodes. The half-width is at most
    0.6 xi_c; ``cap_low=False`` lifts that limit below xi_c where the basin has an edge (the push
    meshes: at delta2 -> 1 pushes drive xi down to it, D482).

    The grids are checked before anything is meshed on them (PointFailure ``no_mesh`` with the
    reason otherwise): the level step from the cycle completes (the height grid's bisections start
    from it), origin < low < xi_c < high, and both grids are finite and increasing.
    """
    def fate(height):
        return sim.run(q0, dq0, 1, record=False, ground=[height]).status
    level = fate(0.0)
    if level != "ok":
        raise PointFailure("no_mesh", f"the level step from the cycle ends '{level}': no height grid "
                                      "can be bracketed from it")
    down, _ = bisect_limit(fate, -1.0, options.max_height, options.mesh_tolerance)
    up, _ = bisect_limit(fate, +1.0, options.max_height, options.mesh_tolerance)
    heights = _with_node(-down, 0.0, up, options.mesh_heights, lambda t: -down + t * (up + down))
    half = min(max(0.02, options.mesh_xi_span_sigmas * spread), 0.6)
    xi_c, xi_min = g.map.xi_c, g.map.xi_min
    edge = 1.001 * xi_min if math.isfinite(xi_min) and xi_min > 0 else 0.0
    # uncapped only down to a basin edge (without one, xi = 0 is no state to start a step from)
    below = half if (cap_low or edge == 0.0) else max(0.02, options.mesh_xi_span_sigmas * spread)
    low, high = max(xi_c * (1.0 - below), edge), xi_c * (1.0 + half)
    if not low < xi_c < high:
        raise PointFailure("no_mesh", f"the mesh's xi range [{low:.4g}, {high:.4g}] (its low end above the "
                                      f"lower basin edge {xi_min:.4g}) does not contain xi_c = {xi_c:.4g}")
    origin = low - 0.1 * (xi_c - low) if low == edge else low - (xi_c - low)
    ratio = (high - origin) / (low - origin)
    xi_starts = _with_node(low, xi_c, high, options.mesh_xi if n_xi is None else n_xi,
                           lambda t: origin + (low - origin) * ratio ** t)
    for name, grid in (("xi", xi_starts), ("height", heights)):
        if not (np.all(np.isfinite(grid)) and np.all(np.diff(grid) > 0)):
            raise PointFailure("no_mesh", f"the mesh's {name} grid is not finite and increasing: "
                                          f"{np.array2string(np.asarray(grid), precision=4)}")
    return xi_starts, heights


def cycle_mesh(sim, g, options, q0, dq0, stds) -> tuple[dict, StepMesh | None]:
    """The gait sensitivity of a cycle and the mesh of its step map sized for the roughnesses ``stds``.

    Parameters
    ----------
    sim : Simulator or FastSimulator
        ``make_simulator(g, options)``.
    g : Gait
        The designed gait, with a cycle.
    options : TerrainOptions
    q0, dq0 : ndarray
        The cycle's state just after impact.
    stds : sequence of float
        Roughnesses the chain will be asked about [m].

    Returns
    -------
    sens : dict
        ``gait_sensitivity``'s.
    mesh : StepMesh or None
        None when ``options.markov`` is off, every roughness is 0, or the mesh cannot be built.
    failure : PointFailure or None
        Why the mesh cannot be built (``mesh_grids``'s checks), None when it was or was not asked for.
    """
    sens = gait_sensitivity(sim, q0, dq0, g.map.xi_c, g.map.delta2, options.gsn_eps, options.gsn_steps)
    pushes = tuple(p for p in push_levels(options) if p > 0)
    if not (options.markov and (any(s > 0 for s in stds) or pushes)):
        return sens, None, None
    if chain_unavailable(Disturbances(0.0, getattr(options, "mass_std", 0.0), getattr(options, "sensor_std", 0.0))):
        return sens, None, None  # no row could use the mesh (each says why in markov_note)
    spread = (sens["gsn_xi"] if math.isfinite(sens["gsn_xi"]) else 10.0) * max(stds)
    mesh = None
    try:
        if any(s > 0 for s in stds) and (not pushes or 0.0 in push_levels(options)):
            # the rows without a push: the mesh sized for the heights alone, as without pushes (bitwise)
            xi_starts, heights = mesh_grids(sim, g, options, q0, dq0, spread)
            mesh = build_mesh(sim, g, options, xi_starts, heights, use_cache=options.cache_mesh)
        if pushes:  # the pushes' share of xi's spread: one push of the largest push_std, its stationary echo
            pushed = sim.run(q0, dq0, 1, record=False, push=[max(pushes)])
            shift = abs(pushed.steps[0].xi_pre - g.map.xi_c) / g.map.xi_c if pushed.success else 0.5
            rho = min(g.map.delta2 ** 2, 0.99)
            # below xi_c down to the basin's edge where the spread reaches it (pushed walks end there
            # when delta2 -> 1), on push_mesh_xi nodes (D482)
            xi_starts, heights = mesh_grids(sim, g, options, q0, dq0,
                                            math.hypot(spread, shift / math.sqrt(1.0 - rho * rho)),
                                            n_xi=options.push_mesh_xi, cap_low=False)
            centre = build_mesh(sim, g, options, xi_starts, heights, use_cache=options.cache_mesh)
            mesh = centre if mesh is None else mesh
            mesh.pushes.update({p: push_meshes(sim, g, options, xi_starts, heights, p, centre) for p in pushes})
    except PointFailure as failure:
        return sens, None, failure
    return sens, mesh, None


def push_meshes(sim, g, options, xi_starts, heights, push_std: float, level_mesh) -> tuple[list, np.ndarray]:
    """The meshes of the step map at the Gauss-Hermite nodes of a normal push of ``push_std`` [N s]
    (``options.push_nodes`` of them; the node at 0 is ``level_mesh``, on the same grids), and their
    weights (sum 1)."""
    nodes, weights = np.polynomial.hermite_e.hermegauss(options.push_nodes)
    weights = weights / weights.sum()
    meshes = [level_mesh if z == 0.0 else build_mesh(sim, g, options, xi_starts, heights,
                                                     use_cache=options.cache_mesh, push=float(push_std * z))
              for z in nodes]
    return meshes, weights


def cycle_chain(g, options, std: float) -> ChainResult:
    """The Markov chain of a designed gait's cycle on ground of roughness ``std`` [m] (> 0).

    What the terrain study computes per point and roughness (its ``mfpt_markov`` and ``lambda2``),
    for callers that need only the chain (the optimize study's MFPT criterion and objective).

    Raises
    ------
    PointFailure
        ``no_cycle``, ``rocked_back`` or the fall's name when the cycle does not complete a step on
        level ground (``require_walkable_cycle``); ``no_mesh`` when the mesh cannot be built.
    """
    require_walkable_cycle(g)
    sim = make_simulator(g, options)
    require_walkable_cycle(g, sim)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    _, mesh, failure = cycle_mesh(sim, g, options, q0, dq0, (std,))
    if failure is not None:
        raise failure
    return analyse_chain(mesh, std, options.distribution, g.map.xi_c, 0)


def run_point(robot: RobotParams, gait: GaitParams, options) -> dict:
    """Tables ``terrain`` (one row per roughness and push_std), ``terrain_runs`` (one per run) and
    ``terrain_survival`` (P(no fall by step k), Monte Carlo and chain)."""
    try:
        g, sim = prepare_cycle(robot, gait, options)
    except PointFailure as f:
        return failure_rows("terrain", robot, gait, f)
    base = base_row(g)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    stds = roughnesses(options)
    sens, mesh, mesh_failure = cycle_mesh(sim, g, options, q0, dq0, stds)
    # the walks stand without the chain: a mesh that cannot be built leaves its columns NaN and says why
    status, reason = ("ok", "") if mesh_failure is None else (mesh_failure.status, mesh_failure.reason)

    key = point_key(g.robot, g.gait)
    walker = walk_simulator(g, options, sim)
    rows, runs, survival, walks = [], [], [], []  # runs, survival, walks: columns, one dict per row
    control = getattr(options, "control", None)
    mass_std, sensor_std = getattr(options, "mass_std", 0.0), getattr(options, "sensor_std", 0.0)
    for s_index, std in enumerate(stds):
        for push_std in push_levels(options):
            d = Disturbances(push_std, mass_std, sensor_std)
            rows_, runs_, survival_, walks_ = _row(g, sim, walker, options, base, sens, mesh, (status, reason), key,
                                                   s_index, std, d, q0, dq0, control)
            rows.append(rows_)
            runs.append(runs_)
            survival.append(survival_)
            walks.extend(walks_)
    tables = {"terrain": rows,
              "terrain_runs": {**base, **_joined(runs), "censored": np.array([f == "ok" for r in runs for f in r["failure"]]),
                               "status": "ok", "reason": ""},
              "terrain_survival": {**base, **_joined(survival), "status": "ok"}}
    if options.record:
        tables["terrain_steps"] = {**base, **_joined(walks), "status": "ok"}
    return tables


def _row(g, sim, walker, options, base, sens, mesh, mesh_status, key, s_index, std, d, q0, dq0, control):
    """One (height_std, push_std) row of ``terrain``, its runs, survival curve and (``record``) steps."""
    status, reason = mesh_status
    walks = []
    chosen = ControlTally(g.biped.total_mass * g.robot.gravity, options.actuator_model())
    grazes = np.zeros((options.runs, 2))
    if control is not None and not options.record:  # issue 21: the walks' actuator work measured too
        steps, failures = np.zeros(options.runs, int), []
        for r in range(options.runs):
            heights_r = draw_heights(run_stream(options.seed, key, s_index, r), std, options.distribution,
                                     options.max_steps)
            steps[r], failure, records = walk_measured(walker, q0, dq0, heights_r, chosen)
            chosen.add(walker.step_control)
            failures.append(failure)
            if failure == "scuff":
                grazes[r] = records[-1].scuff_depth, records[-1].scuff_duration
    elif options.record:
        steps, failures = np.zeros(options.runs, int), []
        degenerate = None  # with no disturbance every run is the same deterministic walk
        for r in range(options.runs):
            if degenerate is None:
                heights_r = draw_heights(run_stream(options.seed, key, s_index, r), std,
                                         options.distribution, options.max_steps)
                extra = d.draw(options.seed, key, s_index, r, options.max_steps, g.robot)
                walk_r = _walk(walker, q0, dq0, heights_r, **extra)
                degenerate = walk_r if (std == 0.0 and not d.any) else None
            steps[r], failure, records = degenerate or walk_r
            failures.append(failure)
            if failure == "scuff":
                grazes[r] = records[-1].scuff_depth, records[-1].scuff_duration
            walks.append({"push_std": np.full(len(records), d.push_std), **_step_columns(std, r, records)})
    else:
        steps, failures, grazes = monte_carlo_walks(walker, q0, dq0, options, key, s_index, std, d, g.robot)
    runs = {"height_std": np.full(options.runs, std), "push_std": np.full(options.runs, d.push_std),
            "run": np.arange(options.runs), "steps": steps.copy(), "failure": failures,
            "scuff_depth": grazes[:, 0], "scuff_duration": grazes[:, 1]}
    fell = np.array([f != "ok" for f in failures])
    estimate = geometric_mfpt(int(fell.sum()), int(steps.sum()))
    counts = Counter(f for f in failures if f != "ok")
    chain, unavailable = None, chain_unavailable(d)
    if mesh is not None and (std > 0 or d.push_std > 0) and not unavailable:  # level ground: the cycle never falls
        if d.push_std > 0:
            meshes, weights = mesh.pushes[d.push_std]
            chain = analyse_chain_mixture(meshes, weights, std, options.distribution, g.map.xi_c, options.max_steps)
        else:
            chain = analyse_chain(mesh, std, options.distribution, g.map.xi_c, options.max_steps)
    disturbed = std > 0 or d.any
    no_fall = std == 0 and d.push_std == 0 and options.markov and not unavailable
    row = {**base, "height_std": std, "push_std": d.push_std, "mass_std": d.mass_std, "sensor_std": d.sensor_std,
           "torque_limit": _limit_text(getattr(options, "torque_limit", None)),
           "distribution": options.distribution, "runs": options.runs,
           "max_steps": options.max_steps, "falls": int(fell.sum()),
           "steps_total": int(steps.sum()),
           "mfpt_mc": estimate.mfpt, "mfpt_mc_low": estimate.low, "mfpt_mc_high": estimate.high,
           "mfpt_markov": chain.mfpt if chain else (math.inf if no_fall else math.nan),
           "lambda2": chain.lambda2 if chain else (1.0 if no_fall else math.nan),
           "fall_per_step_markov": chain.fall_per_step if chain else math.nan,
           "markov_note": unavailable if (options.markov and unavailable) else "",
           "gsn": sens["gsn"], "gsn_xi": sens["gsn_xi"], "step_time": sens["step_time"],
           "xi_c": g.map.xi_c, "delta2": g.map.delta2, "xi_min": g.map.xi_min,
           **{f"falls_{name}": int(counts.get(name, 0)) for name in FAILURES},
           "falls_other": int(sum(c for f, c in counts.items() if f not in FAILURES)),
           "mesh_states": int(np.isfinite(mesh.xi).sum()) if mesh is not None else 0,
           "engine": options.engine, **chosen.columns(control), "status": status if disturbed else "ok",
           "reason": reason if disturbed else ""}
    mc_survival = survival_curve(steps, fell, options.max_steps)
    stride = max(1, options.max_steps // 100)
    ks = np.arange(0, options.max_steps + 1, stride)
    survival = {"height_std": np.full(ks.size, std), "push_std": np.full(ks.size, d.push_std), "step": ks,
                "survival_mc": np.asarray(mc_survival, float)[ks],
                "survival_markov": np.asarray(chain.survival, float)[ks] if chain else np.full(ks.size, math.nan)}
    return row, runs, survival, walks


def _limit_text(limit) -> str:
    """``torque_limit`` as the table writes it ("" for none)."""
    if limit is None:
        return ""
    return ", ".join(f"{v:g}" for v in (limit if isinstance(limit, (tuple, list)) else (limit,)))


def _joined(parts: list[dict]) -> dict:
    """Column dicts with the same keys, concatenated (one per roughness or walk)."""
    if not parts:
        return {}
    return {name: np.concatenate([np.asarray(part[name]) for part in parts]) for name in parts[0]}
