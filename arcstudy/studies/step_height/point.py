"""Step-height study: the largest single step down and up the gait survives, starting on its cycle.

One step lands on level ground at height h relative to its stance foot (h > 0 a step up), every
later step on level ground; the gait survives h when the full simulation then completes
``survive_steps`` more steps. Each limit is the first failing height of a scan up from 0 (level
ground, which the cycle survives) in SCAN_STEP steps, bisected to ``tolerance`` below it: the fate
is not monotone in the height (D330), so a bisection between 0 and ``max_height`` could find a
boundary above heights that fall. The fall just beyond it is named.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from ...model.params import GaitParams, RobotParams
from ...sim.hybrid import cycle_start_state, simulator_class
from ..common import PointFailure, base_row, failure_rows, gains_from, prepare, require_walkable_cycle
from ..control import step_controller

SOLVER_SETTINGS = {"limits": "scan of the single step's height up from 0 in 1 mm steps to the first fall, "
                              "then bisection below it to tolerance"}


def make_simulator(g, options, scuff_tolerance: float | None = None):
    """The study's simulator for a designed gait: no trajectory samples, the options' gains,
    tolerances and ``scuff_tolerance`` (or the one given), and the ``control:`` section's step
    controller (if any)."""
    tolerance = options.scuff_tolerance if scuff_tolerance is None else scuff_tolerance
    return simulator_class(options.engine)(g.biped, g.path, gains=gains_from(options), friction=g.gait.friction,
                                           rtol=options.rtol, atol=options.atol, sample_rate=0.0,
                                           max_step_time=options.max_step_time, ground_tolerance=tolerance,
                                           step_control=step_controller(g, getattr(options, "control", None)),
                                           edge=getattr(options, "edge", "swing_crossing"),
                                           torque_limit=torque_limits(getattr(options, "torque_limit", None)))


def torque_limits(limit):
    """The four actuators' limits (knee, knee, hip, hip) [N, N, N m, N m] of a ``torque_limit`` option
    (one number for all, or [knees, hips]), None for none."""
    if limit is None:
        return None
    knee, hip = (limit, limit) if not isinstance(limit, (tuple, list)) else limit
    return (float(knee), float(knee), float(hip), float(hip))


def bisect_limit(fate: Callable[[float], str], direction: float, max_height: float,
                 tolerance: float, low: float = 0.0) -> tuple[float, str]:
    """Largest |h| (in ``direction``, +1 up or -1 down) with ``fate(h) == "ok"``, by bisection.

    Parameters
    ----------
    fate : callable
        Height [m] -> "ok" or the name of the fall; ``fate(0)`` is assumed "ok".
    direction : {+1, -1}
    max_height : float
        Largest |h| tried [m].
    tolerance : float
        Width of the final bracket [m].
    low : float
        A |h| known to survive, where the bracket starts (default 0, level ground) [m].

    Returns
    -------
    limit : float
        The largest |h| found to survive [m] (``max_height`` when it survives).
    failure : str
        The fall at the bracket's failing end, or "ok" when ``max_height`` survives.
    """
    failure = fate(direction * max_height)
    if failure == "ok":
        return max_height, "ok"
    return _bisect(fate, direction, low, max_height, failure, tolerance)


def _bisect(fate: Callable[[float], str], direction: float, low: float, high: float, failure: str,
            tolerance: float) -> tuple[float, str]:
    """The bracket [low (survives), high (falls with ``failure``)] of |h| halved to ``tolerance``:
    (the surviving end, the fall at the failing end)."""
    while high - low > tolerance:
        middle = 0.5 * (low + high)
        outcome = fate(direction * middle)
        if outcome == "ok":
            low = middle
        else:
            high, failure = middle, outcome
    return low, failure


#: The step of ``scan_limit``'s upward scan [m].
SCAN_STEP = 1e-3


def scan_limit(fate: Callable[[float], str], direction: float, max_height: float, tolerance: float,
               step: float = SCAN_STEP, low: float = 0.0) -> tuple[float, str]:
    """``bisect_limit`` for a fate that need not be monotone in |h|: |h| scanned up from ``low +
    step`` in ``step``s to the first that falls, then bisected below it, so the limit is the first
    failing height's (every height below it that the scan tried survives). With an edge ahead of
    the trailing contact a small drop can dig while a larger one rolls off the edge; a drop of
    0.8-2.5 cm at R = 0.8 lifts the new stance foot off at once while 3 cm does not (D330): a plain
    bisection from ``max_height`` would find either boundary."""
    while low < max_height:
        high = min(low + step, max_height)
        failure = fate(direction * high)
        if failure != "ok":
            return _bisect(fate, direction, low, high, failure, tolerance)
        low = high
    return max_height, "ok"


def single_step_fate(sim, q0, dq0, survive_steps: int, runs: dict | None = None) -> Callable[[float], str]:
    """h -> "ok" if one step onto height h and ``survive_steps`` level steps after it complete
    (each run's result kept in ``runs`` by height, when given)."""
    def fate(height: float) -> str:
        result = sim.run(q0, dq0, 1 + survive_steps, record=False, ground=[height])
        if runs is not None:
            runs[height] = result
        return result.status
    return fate


def _scuff_of(result) -> tuple[float, float]:
    """(deepest graze [m], its step's time below the ground [s]) of a run that ended as ``scuff``;
    NaNs otherwise."""
    if result is None or result.status != "scuff":
        return math.nan, math.nan
    last = result.steps[-1]
    return last.scuff_depth, last.scuff_duration


def prepare_cycle(robot: RobotParams, gait: GaitParams, options):
    """The designed gait, calibrated as the options say (``calibrate_speed``, which a robot file
    sets, or ``calibrate_xi``), and the study's simulator; the cycle must complete a level step
    (``require_walkable_cycle``: PointFailure otherwise).

    Returns
    -------
    g : Gait
    sim : Simulator
        ``make_simulator(g, options)``.
    """
    g = prepare(robot, gait, options.calibrate_xi, calibrate_speed=options.calibrate_speed)
    require_walkable_cycle(g)
    sim = make_simulator(g, options)
    require_walkable_cycle(g, sim)
    return g, sim


def run_point(robot: RobotParams, gait: GaitParams, options) -> dict:
    """Table ``step_height``: one row per point."""
    try:
        g, sim = prepare_cycle(robot, gait, options)
    except PointFailure as f:
        return failure_rows("step_height", robot, gait, f)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    runs: dict = {}
    fate = single_step_fate(sim, q0, dq0, options.survive_steps, runs)
    level = fate(0.0)
    if level != "ok":
        return failure_rows("step_height", robot, gait, PointFailure(
            level, f"the cycle does not survive {1 + options.survive_steps} steps on level ground"))
    # scanned, not bisected from max_height: the fate is not monotone in the height (D330)
    down, down_failure = scan_limit(fate, -1.0, options.max_height, options.tolerance)
    depth, duration = _scuff_of(_fall_beyond(runs, -down))
    up, up_failure = scan_limit(fate, +1.0, options.max_height, options.tolerance)
    # With the allowance, a run ends only where a strict one ended by something else than a graze,
    # or later: a limit whose fall beyond is not a scuff is the same limit (the same bisection,
    # the same runs), and one that is, is bisected on from the strict limit, which survives.
    allowed = make_simulator(g, options, scuff_tolerance=max(options.scuff_allowance, options.scuff_tolerance))
    fate_allowed = single_step_fate(allowed, q0, dq0, options.survive_steps)
    limits = {}
    for name, direction, strict, failure in (("down", -1.0, down, down_failure), ("up", +1.0, up, up_failure)):
        limits[name] = (scan_limit(fate_allowed, direction, options.max_height, options.tolerance, low=strict)
                        if failure == "scuff" else (strict, failure))
    tables = {"step_height": [{**base_row(g), "step_down_max": down, "step_down_failure": down_failure,
                             "step_up_max": up, "step_up_failure": up_failure,
                             "step_down_scuff_depth": depth, "step_down_scuff_duration": duration,
                             "scuff_allowance": options.scuff_allowance,
                             "step_down_max_allowed": limits["down"][0], "step_down_failure_allowed": limits["down"][1],
                             "step_up_max_allowed": limits["up"][0], "step_up_failure_allowed": limits["up"][1],
                             "xi_c": g.map.xi_c,
                             "delta2": g.map.delta2, "xi_min": g.map.xi_min, "engine": options.engine,
                             "status": "ok", "reason": ""}]}
    if options.edge_sensitivity:
        roll = g.robot.radius * (q0[4] - runs[0.0].steps[0].th3_pre)
        tables["step_height_edges"] = [_edge_row(g, options, q0, dq0, edge, roll, (down, down_failure))
                                       for edge in options.edge_sensitivity]
    return tables


def _edge_row(g, options, q0, dq0, edge, roll: float, same: tuple) -> dict:
    """The step-down limit with the edge ``edge`` (a name, or a distance beyond the cycle's trailing
    contact, ``roll`` ahead of the foothold) [m]; ``same``: the study's own (limit, failure), reused
    where the edge is the study's."""
    distance = math.nan if isinstance(edge, str) else roll + float(edge)
    chosen = edge if isinstance(edge, str) else distance
    if chosen == options.edge:
        limit, failure = same
    else:
        sim = make_simulator(g, options.model_copy(update={"edge": chosen}))
        limit, failure = scan_limit(single_step_fate(sim, q0, dq0, options.survive_steps), -1.0,
                                    options.max_height, options.tolerance)
    return {**base_row(g), "step_edge": edge if isinstance(edge, str) else f"{float(edge):+.3f} m",
            "edge_offset": math.nan if isinstance(edge, str) else float(edge), "edge_distance": distance,
            "cycle_roll": roll, "step_down_max": limit, "step_down_failure": failure, "status": "ok", "reason": ""}


def _fall_beyond(runs: dict, limit: float):
    """The run of the bracket's failing end just beyond a step-down limit: the closest failing
    height below it among the runs made."""
    failing = [h for h, r in runs.items() if h < limit and r.status != "ok"]
    return runs[max(failing)] if failing else None
