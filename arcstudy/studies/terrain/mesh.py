"""The mesh of the step-to-step map on uneven ground, filled by one-step simulations, cached on disk.

A state is the pre-impact pair (xi, h): xi just before touchdown and the height h of the level the
foot lands on. The mesh simulates, for each state and each next height g of the grid, the *next*
step with the full simulator: a run of three steps, the first landing on h (which puts the robot in
the state exactly as a Monte Carlo walk would), the second on g, the third on level ground only to
see whether the state the second leads to is doomed (it rocks back, lifts off or slips in its next step,
which does not depend on where that step lands): such a g counts as a fall. Without this the fall
risk, which jumps from 0 to 1 across a curve in (xi, h), would be smeared over a mesh cell by the
interpolation and the chain would fall too early. The state's xi is the first
step's pre-impact xi, so each height column has its own xi nodes (close to the starting values,
shifted by the landing). Between two next heights with different fates the fall boundary is
bisected; beyond the grid's ends it is searched up to ``max_height``.

A fall boundary between nodes is not all there is: the step after can start outside its admissible
set (D330: a normal force below zero, a reaction outside the friction cone, th3' > 0 just after the
impact) in a window of landing heights between two nodes that survive. That test needs no
simulation of its own: the step onto g is the same motion for every g until its swing foot comes
down to g, so one integration of that step onto a level below every height gives, for any g, the
pre-impact state where the foot reaches g, then the impact and the closed loop's reaction at the
next step's first instant. ``start_windows`` scans this margin on a sub-grid of landing heights
(``mesh_start_scan`` apart) and refines each sign change with Brent's method; the mesh keeps the
windows and the chain counts their heights as falls (``StepMesh.windows``).

These simulations are the expensive part of the terrain study. Each state's row of results is a
file ``<cache>/terrain-mesh/<key>/state-<i>-<j>.npz``, ``key`` a hash of everything the mesh
depends on (robot, gait, simulator settings, mesh settings, the simulator's source code), so an
interrupted point resumes, and points or configs that need the same mesh (another ``runs``,
``seed`` or ``max_steps``) reuse it.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
from dataclasses import asdict
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from ...analysis.markov import StepMesh
from ...model.codegen import cache_dir
from ...sim.ground import GroundLevels
from ...sim.hybrid import cycle_start_state
from ...sim.outcomes import start_margins

#: Falls of the step after that happen wherever that step lands (before it reaches the new level).
DOOMED = ("rocked_back", "lift_off", "slip")
#: The window edges' tolerance in the landing height [m].
WINDOW_TOLERANCE = 1e-5

#: Source folders whose code decides a mesh (a change invalidates cached meshes).
_SOURCES = ("sim", "model", "control", "analysis")


def source_files() -> list[Path]:
    """The files whose code decides a mesh: every module under ``_SOURCES`` of the arcstudy package
    (subpackages included), then this one."""
    root = Path(__file__).resolve().parents[2]  # the arcstudy package (this file: studies/terrain/mesh.py)
    files = [path for folder in _SOURCES for path in sorted((root / folder).rglob("*.py"))]
    return files + [Path(__file__).resolve()]


def _source_fingerprint() -> str:
    root = Path(__file__).resolve().parents[2]
    digest = hashlib.sha256()
    for path in source_files():
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def mesh_key(g, options, xi_starts, heights, extra=None) -> str:
    """Hash of what a mesh depends on (``extra``: what else a caller's simulator depends on)."""
    what = {
        "robot": asdict(g.robot), "gait": {k: (v.tolist() if hasattr(v, "tolist") else v)
                                           for k, v in asdict(g.gait).items()},
        "engine": options.engine, "omega": options.omega, "kp": options.kp, "kd": options.kd,
        "rtol": options.rtol, "atol": options.atol, "max_step_time": options.max_step_time,
        "scuff_tolerance": options.scuff_tolerance,
        "tolerance": options.mesh_tolerance, "max_height": options.max_height,
        "start_scan": getattr(options, "mesh_start_scan", 0.0),
        "xi_starts": [float(x) for x in xi_starts], "heights": [float(h) for h in heights],
        "code": _source_fingerprint(),
    }
    for name, default in (("edge", "swing_crossing"), ("torque_limit", None)):
        value = getattr(options, name, default)
        if value != default:  # absent at the default: the key (and the cached meshes) as before
            what[name] = value
    control = getattr(options, "control", None)
    if control is not None and control.active:  # absent: the key (and the cached meshes) as before
        # what the steps simulated depend on: not the library policy's information, which only reads them
        what["control"] = control.model_dump(exclude={"information", "policy"})
    if extra is not None:
        what["extra"] = extra
    text = json.dumps(what, sort_keys=True, default=str, allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def _save(path: Path, **arrays) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp.npz", dir=path.parent)
    os.close(fd)
    try:
        np.savez(tmp, **arrays)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def scan_available(sim) -> bool:
    """Whether ``start_windows`` can see the simulator's steps: the step onto g is one motion for
    every g only when no step controller chooses its path from the height ahead (none, or one that
    says ``height_blind``: a gait library's schedule) and without torque limits (which
    ``Simulator.step`` does not apply)."""
    control = getattr(sim, "step_control", None)
    blind = control is None or getattr(control, "height_blind", False)
    return blind and getattr(sim, "torque_limit", None) is None


class StepFlight:
    """One step integrated onto a level below every height it is asked about: the pre-impact state
    where its swing foot comes down to any level g, and the margin of the next step's start there.

    Parameters
    ----------
    sim : Simulator
    x0 : array_like (10,)
        The state just after the impact that starts the step (step frame), a push included.
    takeoff : float
        The level the swing foot leaves, seen from the stance foot (minus the last landing) [m].
    low : float
        The level the step is integrated onto (below every g asked about) [m].
    next_path : callable, optional
        (q, dq) just after the impact -> the path the next step tracks (a height-blind step
        controller's choice); None: the simulator's current path, tracked by both steps.
    """

    def __init__(self, sim, x0, takeoff: float, low: float, next_path=None):
        self.sim, self.takeoff, self.next_path = sim, takeoff, next_path
        self.path = sim.controller.path
        _, _, _, self.pieces = sim.step(np.asarray(x0, float), 0.0, GroundLevels(takeoff, low))
        # the compiled pieces' interpolant called directly, on arrays laid out once (FastStep.sol
        # lays them out on every call)
        self._nodes = [(piece.t, np.ascontiguousarray(piece.y.T), np.ascontiguousarray(piece.f.T))
                       if getattr(piece, "kernels", None) is not None else None for piece in self.pieces]
        # the integrator's own nodes: the foot's height is monotone between neighbouring steps
        self.times = np.concatenate([np.asarray(piece.t, float) for piece in self.pieces])
        states = np.concatenate([np.asarray(piece.y, float).T for piece in self.pieces])
        self.th3 = states[:, 4]
        self.height = np.array([self.foot(x) for x in states])

    def state(self, t: float) -> np.ndarray:
        """The state at time t of the step (from the integrator's dense output)."""
        for piece, nodes in zip(self.pieces, self._nodes):
            if t <= piece.t[-1] or piece is self.pieces[-1]:
                t = min(t, piece.t[-1])
                if nodes is None:
                    return np.asarray(piece.sol(t), float)
                times, y, f = nodes
                return piece.kernels.interpolate(times, y, f, times.size, np.array([t]))[0]

    def foot(self, x) -> float:
        """The swing foot's lowest point above the stance ground [m]."""
        return float(self.sim.biped.swing_foot(x[:5])[1])

    def pre_impact(self, g: float):
        """The state where the swing foot first comes down to g with the touchdown test armed (as
        the integrators arm it for a step onto g), or None where it does not within the step."""
        arm = GroundLevels(self.takeoff, g).th3_arm(self.sim.path)
        h, armed = self.height, self.th3 <= arm
        down = np.nonzero(armed[1:] & (h[:-1] > g) & (h[1:] <= g))[0]
        if not len(down):
            return None
        k = down[0]
        a, b = self.times[k], self.times[k + 1]
        if a == b:
            return self.state(a)
        t = brentq(lambda t: self.foot(self.state(t)) - g, a, b, xtol=1e-12)
        return self.state(t)

    def start_margin(self, g: float) -> float:
        """The next step's start margin after landing on g: the smallest of R_y [N], mu R_y - |R_x|
        [N] (finite friction), -th3' [rad/s] and pi/2 - |th3| [rad] just after the impact (each
        below zero fails the start, D330; -1 for an inadmissible impact); NaN where the foot does
        not come down to g."""
        x = self.pre_impact(g)
        if x is None:
            return math.nan
        imp = self.sim.integrator.impact(x[:5], x[5:])
        if not imp.admissible:
            return -1.0
        if self.next_path is not None:  # the next step's path, as the step loop chooses it after the impact
            self.sim.use_path(self.next_path(imp.q, imp.dq))
        _, _, reaction = self.sim.closed_loop(imp.q, imp.dq)
        self.sim.use_path(self.path)
        return min(start_margins(imp.q, imp.dq, reaction, self.sim.friction).values())


def start_windows(flight: StepFlight, lo: float, hi: float, spacing: float) -> np.ndarray:
    """(k, 2) the windows of landing heights in [lo, hi] after which the next step starts outside
    its admissible set: ``flight.start_margin`` on a grid ``spacing`` apart (at least every
    ``spacing``), each sign change refined by Brent's method to ``WINDOW_TOLERANCE`` [m]."""
    if not (spacing > 0 and hi > lo):
        return np.empty((0, 2))
    n = max(2, int(math.ceil((hi - lo) / spacing)) + 1)
    grid = np.linspace(lo, hi, n)
    margin = np.array([flight.start_margin(g) for g in grid])
    fails = margin < 0.0  # NaN (no landing there): not a window; the nodes' fates decide

    def edge(k):
        # between grid[k - 1] and grid[k], one failing and the other not
        if math.isfinite(margin[k - 1]) and math.isfinite(margin[k]):
            # a height between them with no landing (NaN) counts as not failing, as on the grid
            return brentq(lambda g: np.nan_to_num(flight.start_margin(g), nan=1.0), grid[k - 1], grid[k],
                          xtol=WINDOW_TOLERANCE)
        return 0.5 * (grid[k - 1] + grid[k])  # no landing at one end: the nodes' fates decide there

    windows, start = [], None
    for k in range(n):
        if fails[k] and start is None:
            start = lo if k == 0 else edge(k)
        if start is not None and (not fails[k] or k == n - 1):
            end = hi if fails[k] else edge(k)
            windows.append((start, end))
            start = None
    return np.array(windows, float).reshape(-1, 2)


def _state_row(sim, q0, dq0, h_prev, heights, tolerance, max_height, push=0.0, scan=0.0):
    """One state's results: (state xi, next xi per next height, cell edges, failures, falling
    windows); ``push``: the impulse at the hip at the start of the step onto the next height [N s];
    ``scan``: the start check's sub-grid spacing (0: no windows) [m]."""
    n = len(heights)
    pushes = {} if push == 0.0 else {"push": [0.0, push, 0.0]}

    def fate(g):
        # the state's landing, the step onto g, and one level step that only checks that the state
        # it leads to is not doomed (rocking back, lifting off or slipping does not depend on where the step
        # lands): so the fall boundary cuts the heights that fall one step later too
        result = sim.run(q0, dq0, 3, record=False, ground=[h_prev, g, 0.0], **pushes)
        steps = result.steps
        if len(steps) < 1 or steps[0].status != "ok":
            return "state_unreachable", math.nan
        if len(steps) < 2 or steps[1].status != "ok":
            return result.status, math.nan
        if result.status in DOOMED:
            return f"{result.status}_next", math.nan
        return "ok", float(steps[1].xi_pre)

    first = sim.run(q0, dq0, 1, record=False, ground=[h_prev])
    if first.status != "ok":
        return (math.nan, np.full(n, math.nan), np.full(n + 1, math.nan),
                np.array(["state_unreachable"] * n), np.empty((0, 2)))
    xi_state = float(first.steps[0].xi_pre)
    outcomes = [fate(g) for g in heights]
    failure = np.array([o[0] for o in outcomes])
    next_xi = np.array([o[1] for o in outcomes])
    alive = failure == "ok"
    edges = np.empty(n + 1)
    edges[0], edges[n] = -math.inf, math.inf

    def boundary(survives_at, fails_at):
        # bisect between a surviving and a falling height
        a, b = survives_at, fails_at
        while abs(b - a) > tolerance:
            c = 0.5 * (a + b)
            if fate(c)[0] == "ok":
                a = c
            else:
                b = c
        return 0.5 * (a + b)

    for m in range(1, n):
        if alive[m - 1] == alive[m]:
            edges[m] = 0.5 * (heights[m - 1] + heights[m])
        elif alive[m - 1]:
            edges[m] = boundary(heights[m - 1], heights[m])
        else:
            edges[m] = boundary(heights[m], heights[m - 1])
    # beyond the grid: where does a surviving end node's cell stop?
    for end, limit, slot in ((0, -max_height, 0), (n - 1, max_height, n)):
        if alive[end]:
            edges[slot] = -math.inf if slot == 0 else math.inf
            if fate(limit)[0] != "ok":
                edges[slot] = boundary(heights[end], limit)
    windows = np.empty((0, 2))
    if scan > 0 and alive.any() and scan_available(sim):
        x = np.concatenate([np.asarray(v, float) for v in first.final_state])
        if push != 0.0:
            sim._push(x, push)
        lo = max(edges[0], -max_height) if alive[0] else heights[0]
        hi = min(edges[n], max_height) if alive[-1] else heights[-1]
        control, next_path = sim.step_control, None
        if control is not None:  # the step onto g on the path the controller gives it after the state's landing
            sim.use_path(control.after_impact(x[:5], x[5:], 0.0, xi_pre=xi_state, landed=h_prev))

            def next_path(q, dq):
                return control.after_impact(q, dq, 0.0)
        flight = StepFlight(sim, x, -h_prev, -max_height - 0.01, next_path)
        windows = start_windows(flight, float(lo), float(hi), scan)
    return xi_state, next_xi, edges, failure, windows


def build_mesh(sim, g, options, xi_starts, heights, use_cache: bool = True, key_extra=None,
               push: float = 0.0) -> StepMesh:
    """Fill the mesh: states (xi start i, height j) x next heights, from the cache where present.

    Parameters
    ----------
    sim : Simulator or FastSimulator
    g : Gait
    options : TerrainOptions
    xi_starts : array (n_xi,)
        Pre-impact xi of the level step before the state's landing [(kg m^2/s)^2].
    heights : array (n_h,)
        Height grid [m].
    use_cache : bool
        Read and write the cache folder.
    key_extra : JSON-able, optional
        What else the simulator depends on, for the cache key (a gait library's next gait).
    push : float
        A horizontal impulse at the hip at the start of every meshed step [N s] (the states' own
        step, which puts the robot in the state, has none).
    """
    if push != 0.0:
        key_extra = {"push": float(push), "extra": key_extra}
    n_xi, n_h = len(xi_starts), len(heights)
    folder = cache_dir() / "terrain-mesh" / mesh_key(g, options, xi_starts, heights, key_extra)
    xi = np.full((n_xi, n_h), math.nan)
    next_xi = np.full((n_xi, n_h, n_h), math.nan)
    edges = np.full((n_xi, n_h, n_h + 1), math.nan)
    failure = np.empty((n_xi, n_h, n_h), dtype=object)
    windows = {}
    control = getattr(sim, "step_control", None)
    if control is not None:  # the states' own step on the designed path: they keep their spread in xi
        control.hold_first = True
    for i, xi_start in enumerate(xi_starts):
        q0, dq0 = cycle_start_state(g.biped, g.path, float(xi_start))
        for j, h_prev in enumerate(heights):
            path = folder / f"state-{i}-{j}.npz"
            if use_cache and path.exists():
                with np.load(path, allow_pickle=False) as data:
                    row = (float(data["xi"]), data["next_xi"], data["edges"], data["failure"], data["windows"])
            else:
                row = _state_row(sim, q0, dq0, float(h_prev), heights, options.mesh_tolerance,
                                 options.max_height, push, getattr(options, "mesh_start_scan", 0.0))
                if use_cache:
                    _save(path, xi=np.array(row[0]), next_xi=row[1], edges=row[2],
                          failure=np.asarray(row[3], dtype=str), windows=row[4])
            xi[i, j], next_xi[i, j], edges[i, j], failure[i, j] = row[0], row[1], row[2], row[3]
            windows[(i, j)] = row[4]
    if control is not None:
        control.hold_first = False
    most = max((len(w) for w in windows.values()), default=0)
    falls = np.full((n_xi, n_h, most, 2), math.nan)
    for (i, j), w in windows.items():
        falls[i, j, :len(w)] = w
    return StepMesh(xi=xi, heights=np.asarray(heights, float), next_xi=next_xi, edges=edges,
                    failure=failure.astype(str), windows=falls if most else None)
