"""The mesh of the step-to-step map on uneven ground, filled by one-step simulations, cached on disk.

A state is the pre-impact pair (xi, h): xi just before touchdown and the height h of the level the
foot lands on. The mesh simulates, for each state and each next height g of the grid, the *next*
step with the full simulator: a run of three steps, the first landing on h (which puts the robot in
the state exactly as a Monte Carlo walk would), the second on g, the third on level ground only to
see whether the state the second leads to is doomed (it rocks back or lifts off in its next step,
which does not depend on where that step lands): such a g counts as a fall. Without this the fall
risk, which jumps from 0 to 1 across a curve in (xi, h), would be smeared over a mesh cell by the
interpolation and the chain would fall too early. The state's xi is the first
step's pre-impact xi, so each height column has its own xi nodes (close to the starting values,
shifted by the landing). Between two next heights with different fates the fall boundary is
bisected; beyond the grid's ends it is searched up to ``max_height``.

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

from ...analysis.markov import StepMesh
from ...model.codegen import cache_dir
from ...sim.hybrid import cycle_start_state

#: Falls of the step after that happen wherever that step lands (before it reaches the new level).
DOOMED = ("rocked_back", "lift_off")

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


def _state_row(sim, q0, dq0, h_prev, heights, tolerance, max_height, push=0.0):
    """One state's results: (state xi, next xi per next height, cell edges, failures); ``push``: the
    impulse at the hip at the start of the step onto the next height [N s]."""
    n = len(heights)
    pushes = {} if push == 0.0 else {"push": [0.0, push, 0.0]}

    def fate(g):
        # the state's landing, the step onto g, and one level step that only checks that the state
        # it leads to is not doomed (rocking back or lifting off does not depend on where the step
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
                np.array(["state_unreachable"] * n))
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
    return xi_state, next_xi, edges, failure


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
    control = getattr(sim, "step_control", None)
    if control is not None:  # the states' own step on the designed path: they keep their spread in xi
        control.hold_first = True
    for i, xi_start in enumerate(xi_starts):
        q0, dq0 = cycle_start_state(g.biped, g.path, float(xi_start))
        for j, h_prev in enumerate(heights):
            path = folder / f"state-{i}-{j}.npz"
            if use_cache and path.exists():
                with np.load(path, allow_pickle=False) as data:
                    row = (float(data["xi"]), data["next_xi"], data["edges"], data["failure"])
            else:
                row = _state_row(sim, q0, dq0, float(h_prev), heights, options.mesh_tolerance,
                                 options.max_height, push)
                if use_cache:
                    _save(path, xi=np.array(row[0]), next_xi=row[1], edges=row[2],
                          failure=np.asarray(row[3], dtype=str))
            xi[i, j], next_xi[i, j], edges[i, j], failure[i, j] = row[0], row[1], row[2], row[3]
    if control is not None:
        control.hold_first = False
    return StepMesh(xi=xi, heights=np.asarray(heights, float), next_xi=next_xi, edges=edges,
                    failure=failure.astype(str))
