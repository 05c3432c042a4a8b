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

import numpy as np

from ...analysis.first_passage import geometric_mfpt, survival_curve
from ...analysis.markov import ChainResult, StepMesh, analyse_chain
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


def _walk(sim, q0, dq0, heights) -> tuple[int, str, list]:
    """``walk``'s answer and the walk's step records."""
    result = sim.run(q0, dq0, len(heights), record=False, ground=list(heights))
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
    ``std``, run r on the heights of ``run_stream(options.seed, key, s_index, r)``, by
    ``Simulator.walks`` (no step records). With no disturbance every run is the same walk: one is run."""
    if std == 0.0:
        completed, status = walker.walks(q0, dq0, np.zeros((1, options.max_steps)))
        return np.full(options.runs, completed[0]), status * options.runs
    steps, failures = np.zeros(options.runs, int), []
    for first in range(0, options.runs, WALK_CHUNK):
        block = range(first, min(first + WALK_CHUNK, options.runs))
        heights = np.array([draw_heights(run_stream(options.seed, key, s_index, r), std, options.distribution,
                                         options.max_steps) for r in block])
        completed, status = walker.walks(q0, dq0, heights)
        steps[block.start:block.stop] = completed
        failures.extend(status)
    return steps, failures


def walk_measured(sim, q0, dq0, heights, tally) -> tuple[int, str, list]:
    """``_walk``, with the walk's actuator work added to ``tally`` (``control.walk_work``)."""
    result, work, distance, steps = walk_work(sim, q0, dq0, heights)
    tally.add_work(work, distance, steps)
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


def mesh_grids(sim, g, options, q0, dq0, spread: float) -> tuple[np.ndarray, np.ndarray]:
    """The mesh's xi starts and height grid.

    Heights: from the largest single step down to the largest step up that the cycle survives
    *for one step* (the states the walk can be in), with 0 a node. xi: from the basin's lower edge
    (or ``mesh_xi_span_sigmas`` stationary standard deviations of xi below xi_c, the GSN's xi part
    times the largest roughness, if that is higher) to as many above, with xi_c a node, spaced
    geometrically in the distance from just below the lower edge: the risk of rocking back grows
    steeply towards that edge, so that is where the mesh needs its nodes.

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
    low, high = max(xi_c * (1.0 - half), edge), xi_c * (1.0 + half)
    if not low < xi_c < high:
        raise PointFailure("no_mesh", f"the mesh's xi range [{low:.4g}, {high:.4g}] (its low end above the "
                                      f"lower basin edge {xi_min:.4g}) does not contain xi_c = {xi_c:.4g}")
    origin = low - 0.1 * (xi_c - low) if low == edge else low - (xi_c - low)
    ratio = (high - origin) / (low - origin)
    xi_starts = _with_node(low, xi_c, high, options.mesh_xi, lambda t: origin + (low - origin) * ratio ** t)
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
    if not (options.markov and any(s > 0 for s in stds)):
        return sens, None, None
    spread = (sens["gsn_xi"] if math.isfinite(sens["gsn_xi"]) else 10.0) * max(stds)
    try:
        xi_starts, heights = mesh_grids(sim, g, options, q0, dq0, spread)
    except PointFailure as failure:
        return sens, None, failure
    return sens, build_mesh(sim, g, options, xi_starts, heights, use_cache=options.cache_mesh), None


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
    """Tables ``terrain`` (one row per roughness), ``terrain_runs`` (one per run) and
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
    rows, runs, survival, walks = [], [], [], []  # runs, survival, walks: columns, one dict per roughness
    control = getattr(options, "control", None)
    for s_index, std in enumerate(stds):
        chosen = ControlTally(g.biped.total_mass * g.robot.gravity)
        if control is not None and not options.record:  # issue 21: the walks' actuator work measured too
            steps, failures = np.zeros(options.runs, int), []
            for r in range(options.runs):
                heights_r = draw_heights(run_stream(options.seed, key, s_index, r), std, options.distribution,
                                         options.max_steps)
                steps[r], failure, _ = walk_measured(walker, q0, dq0, heights_r, chosen)
                chosen.add(walker.step_control)
                failures.append(failure)
        elif options.record:
            steps, failures = np.zeros(options.runs, int), []
            degenerate = None  # with no disturbance every run is the same deterministic walk
            for r in range(options.runs):
                if degenerate is None:
                    heights_r = draw_heights(run_stream(options.seed, key, s_index, r), std,
                                             options.distribution, options.max_steps)
                    walk_r = _walk(walker, q0, dq0, heights_r)
                    degenerate = walk_r if std == 0.0 else None
                steps[r], failure, records = degenerate or walk_r
                failures.append(failure)
                walks.append(_step_columns(std, r, records))
        else:
            steps, failures = monte_carlo(walker, q0, dq0, options, key, s_index, std)
        runs.append({"height_std": np.full(options.runs, std), "run": np.arange(options.runs),
                     "steps": steps.copy(), "failure": failures})
        fell = np.array([f != "ok" for f in failures])
        estimate = geometric_mfpt(int(fell.sum()), int(steps.sum()))
        counts = Counter(f for f in failures if f != "ok")
        chain = None
        if mesh is not None and std > 0:  # level ground: no chain, the cycle never falls
            chain = analyse_chain(mesh, std, options.distribution, g.map.xi_c, options.max_steps)
        rows.append({**base, "height_std": std, "distribution": options.distribution, "runs": options.runs,
                     "max_steps": options.max_steps, "falls": int(fell.sum()),
                     "steps_total": int(steps.sum()),
                     "mfpt_mc": estimate.mfpt, "mfpt_mc_low": estimate.low, "mfpt_mc_high": estimate.high,
                     "mfpt_markov": chain.mfpt if chain else (math.inf if std == 0 and options.markov else math.nan),
                     "lambda2": chain.lambda2 if chain else (1.0 if std == 0 and options.markov else math.nan),
                     "fall_per_step_markov": chain.fall_per_step if chain else math.nan,
                     "gsn": sens["gsn"], "gsn_xi": sens["gsn_xi"], "step_time": sens["step_time"],
                     "xi_c": g.map.xi_c, "delta2": g.map.delta2, "xi_min": g.map.xi_min,
                     **{f"falls_{name}": int(counts.get(name, 0)) for name in FAILURES},
                     "falls_other": int(sum(c for f, c in counts.items() if f not in FAILURES)),
                     "mesh_states": int(np.isfinite(mesh.xi).sum()) if mesh is not None else 0,
                     "engine": options.engine, **chosen.columns(control), "status": status if std > 0 else "ok",
                     "reason": reason if std > 0 else ""})
        mc_survival = survival_curve(steps, fell, options.max_steps)
        stride = max(1, options.max_steps // 100)
        ks = np.arange(0, options.max_steps + 1, stride)
        survival.append({"height_std": np.full(ks.size, std), "step": ks,
                         "survival_mc": np.asarray(mc_survival, float)[ks],
                         "survival_markov": np.asarray(chain.survival, float)[ks] if chain else np.full(ks.size, math.nan)})
    tables = {"terrain": rows,
              "terrain_runs": {**base, **_joined(runs), "censored": np.array([f == "ok" for r in runs for f in r["failure"]]),
                               "status": "ok", "reason": ""},
              "terrain_survival": {**base, **_joined(survival), "status": "ok"}}
    if options.record:
        tables["terrain_steps"] = {**base, **_joined(walks), "status": "ok"}
    return tables


def _joined(parts: list[dict]) -> dict:
    """Column dicts with the same keys, concatenated (one per roughness or walk)."""
    if not parts:
        return {}
    return {name: np.concatenate([np.asarray(part[name]) for part in parts]) for name in parts[0]}
