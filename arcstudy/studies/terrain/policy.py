"""The terrain study with a gait library (``control.library``): a controlled Markov chain, the
policy that maximises its MFPT, and Monte Carlo walks with that policy in the loop.

The library is the point's own gait (its first, *fixed* gait) and the ``control.library`` entries
over it. The chain's state is (the gait of the step that led to it, pre-impact xi, the level it
landed on); the action is the next step's gait. With ``phase: fixed`` each step tracks its gait's
designed path (a switch starts the step off it, as a drop does, and the tracking controller removes
the error); with ``phase: renormalised`` the path is re-timed from the post-impact state.
``meshes[a][b]`` is the one-step map from gait a's states with gait b's step, filled by the full
simulation and cached like the terrain mesh (``terrain.mesh``); ``analysis.policy`` turns them into
the controlled chain and finds the policy. Per roughness the ``terrain`` table gets two rows: the
fixed gait alone (``controller`` ``fixed`` or ``renormalised``, the library's phase) and the policy
(``library``), each with its Monte Carlo MFPT and interval beside the chain's; ``policy`` holds the
policy.
"""

from __future__ import annotations

import math

import numpy as np

from ...analysis.first_passage import geometric_mfpt, survival_curve
from ...analysis.policy import (action_transitions, doomed_state, nearest_state, policy_matrix, start_weights,
                               value_iteration)
from ...control.retiming import retime, step_end
from ...sim.hybrid import cycle_start_state, simulator_class
from ..common import PointFailure, base_row, failure_rows, gains_from
from ..step_height.point import make_simulator, prepare_cycle
from ..control import ControlTally
from .point import FAILURES, walk_measured, draw_heights, gait_sensitivity, mesh_grids, point_key, roughnesses, run_stream
from .mesh import build_mesh

_EMPTY_LOG = {"retimed": False, "parameter": math.nan, "saturated": False, "xi_predicted": math.nan}


def next_path(end, path, retimed: bool, q, dq):
    """(the path of a step of the gait with designed ``path`` and conditions ``end`` from the
    post-impact (q, dq), whether it is re-timed): re-timed from the state (``phase: renormalised``),
    or the designed path itself (``phase: fixed``: the step after a switch starts off it)."""
    return retime(end, q, dq) if retimed else (path, False)


class GaitSchedule:
    """A mesh row's step controller: the first step on gait a's designed path, the later ones on
    gait b's (re-timed when ``retimed``)."""

    hold_first = False
    #: Its choices do not depend on the height ahead (``terrain.mesh.scan_available``).
    height_blind = True

    def __init__(self, first, then, then_path=None, retimed: bool = True):
        self.first, self.then, self.log = first, then, []
        self.then_path = then.designed if then_path is None else then_path
        self.retimed = retimed

    def start(self, q, dq, height: float = 0.0):
        self.log = [dict(_EMPTY_LOG)]
        return self.first

    def after_impact(self, q, dq, height: float = 0.0, **_):
        path, retimed = next_path(self.then, self.then_path, self.retimed, q, dq)
        self.log.append({**_EMPTY_LOG, "retimed": retimed})
        return path


class PolicyController:
    """The library's policy in the loop: at each impact the gait of the next step from the nearest
    state of the chain (and, with preview, the nearest node of the next step's height)."""

    hold_first = False

    def __init__(self, paths, ends, meshes, policy: np.ndarray, heights: np.ndarray, retimed: bool = True):
        self.paths, self.ends, self.meshes, self.policy, self.heights = paths, ends, meshes, policy, heights
        self.retimed = retimed
        self.current, self.log = 0, []

    def start(self, q, dq, height: float = 0.0):
        self.current, self.log = 0, [{**_EMPTY_LOG, "gait": 0}]
        return self.paths[0]

    def after_impact(self, q, dq, height: float = 0.0, xi_pre: float = math.nan, landed: float = 0.0):
        a = self.current
        s = nearest_state(self.meshes[a][a], a, xi_pre, landed) if math.isfinite(xi_pre) else -1
        if s < 0:
            b = 0
        elif self.policy.ndim == 1:
            b = int(self.policy[s])
        else:
            b = int(self.policy[s, int(np.argmin(np.abs(self.heights - height)))])
        path, retimed = next_path(self.ends[b], self.paths[b], self.retimed, q, dq)
        self.current = b
        self.log.append({**_EMPTY_LOG, "retimed": retimed, "gait": b})
        return path


def _entry_gait(gait, entry: dict):
    """The point's gait with a library entry's keys (config values: lists as tuples, null friction)."""
    changes = {}
    for key, value in entry.items():
        if key == "friction" and value is None:
            value = math.inf
        changes[key] = tuple(tuple(v) if isinstance(v, list) else v for v in value) if isinstance(value, list) else value
    return gait.replace(**changes)


def gait_name(entry: dict | None, name: str | None = None) -> str:
    """``fixed`` for the point's gait, else ``name`` or the entry's keys (``step_angle=0.2``)."""
    if entry is None:
        return "fixed"
    if name:
        return name
    return ",".join(f"{k}={v}" for k, v in entry.items())


def library_gaits(robot, gait, options) -> tuple[list, list]:
    """The designed gaits of the library (the point's first) and their names."""
    control = options.control
    gaits, names = [prepare_cycle(robot, gait, options)[0]], [gait_name(None)]
    for name, entry in control.library_gaits():
        opts = options
        if "torso_angle" in entry:
            opts = options.model_copy(update={"calibrate_xi": None, "calibrate_speed": None})
        gaits.append(prepare_cycle(robot, _entry_gait(gait, entry), opts)[0])
        names.append(gait_name(entry, name))
    return gaits, names


def _simulator(g, options, controller):
    return simulator_class(options.engine)(g.biped, g.path, gains=gains_from(options), friction=g.gait.friction,
                                           rtol=options.rtol, atol=options.atol, sample_rate=0.0,
                                           max_step_time=options.max_step_time, ground_tolerance=options.scuff_tolerance,
                                           step_control=controller)


def library_meshes(gaits, options, stds):
    """meshes[a][b] on a common height grid (the fixed gait's), each gait's own xi nodes."""
    ends = [step_end(g.path, g.gait.extra_coefficients) for g in gaits]
    retimed = options.control.phase == "renormalised"
    grids = []
    for a, g in enumerate(gaits):
        sim = _simulator(g, options, GaitSchedule(g.path, ends[a], g.path, retimed))
        q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
        sens = gait_sensitivity(sim, q0, dq0, g.map.xi_c, g.map.delta2, options.gsn_eps, options.gsn_steps)
        spread = (sens["gsn_xi"] if math.isfinite(sens["gsn_xi"]) else 10.0) * max(stds)
        grids.append((mesh_grids(sim, g, options, q0, dq0, spread), sens))
    heights = grids[0][0][1]

    def mesh(a, b):
        ga = gaits[a]
        if a == b == 0 and not retimed:
            # the fixed gait on its designed path is the terrain study's own cycle mesh: the same
            # simulations under the same key, so one cached mesh serves both
            plain = options.model_copy(update={"control": None})
            return build_mesh(make_simulator(ga, plain), ga, plain, grids[0][0][0], heights,
                              use_cache=options.cache_mesh)
        return build_mesh(_simulator(ga, options, GaitSchedule(ga.path, ends[b], gaits[b].path, retimed)), ga, options,
                          grids[a][0][0], heights, use_cache=options.cache_mesh,
                          key_extra={"library_next": repr(sorted(vars(gaits[b].gait).items()))})

    meshes = [[mesh(a, b) for b in range(len(gaits))] for a in range(len(gaits))]
    return meshes, heights, ends, grids[0][1]


def _mc(sim, q0, dq0, options, key, s_index, std, tally):
    steps, failures = np.zeros(options.runs, int), []
    for r in range(options.runs):
        heights = draw_heights(run_stream(options.seed, key, s_index, r), std, options.distribution, options.max_steps)
        completed, failure, _ = walk_measured(sim, q0, dq0, heights, tally)
        steps[r] = completed
        failures.append(failure)
    return steps, failures


def run_library_point(robot, gait, options) -> dict:
    """The terrain study's tables for a gait library (module docstring)."""
    from collections import Counter

    control = options.control
    try:
        gaits, names = library_gaits(robot, gait, options)
    except PointFailure as f:
        return failure_rows("terrain", robot, gait, f)
    g0 = gaits[0]
    base = base_row(g0)
    stds = roughnesses(options)
    positive = [s for s in stds if s > 0] or [0.0]
    meshes, heights, ends, sens = library_meshes(gaits, options, positive)
    q0, dq0 = cycle_start_state(g0.biped, g0.path, g0.map.xi_c)
    fixed_sim = make_simulator(g0, options)  # the fixed gait (re-timed with phase: renormalised)
    retimed = control.phase == "renormalised"
    alone = "renormalised" if retimed else "fixed"
    key = point_key(g0.robot, g0.gait)
    rows, runs, survival, policy_rows = [], [], [], []
    for s_index, std in enumerate(stds):
        chain = None
        if std > 0:
            T, _ = action_transitions(meshes, std, options.distribution)
            chain = value_iteration(T, 0, control.information)
            pi0 = start_weights(meshes, 0, g0.map.xi_c)
        policy = chain.policy if chain is not None else np.zeros(1, int)
        controller = PolicyController([g.path for g in gaits], ends, meshes, policy, heights, retimed)
        policy_sim = _simulator(g0, options, controller)
        for name, sim, information, values in (
                (alone, fixed_sim, "none", chain.fixed_values if chain else None),
                ("library", policy_sim, control.information, chain.values if chain else None)):
            tally = ControlTally(g0.biped.total_mass * g0.robot.gravity, options.actuator_model())
            steps, failures = _mc(sim, q0, dq0, options, key, s_index, std, tally)
            fell = np.array([f != "ok" for f in failures])
            estimate = geometric_mfpt(int(fell.sum()), int(steps.sum()))
            counts = Counter(f for f in failures if f != "ok")
            mfpt_chain, lam, first = (math.inf, 1.0, 0.0) if std == 0 else _chain_numbers(
                T, chain, pi0, values, name == "library")
            rows.append({**base, "height_std": std, "distribution": options.distribution, "runs": options.runs,
                         "max_steps": options.max_steps, "falls": int(fell.sum()), "steps_total": int(steps.sum()),
                         "mfpt_mc": estimate.mfpt, "mfpt_mc_low": estimate.low, "mfpt_mc_high": estimate.high,
                         "mfpt_markov": mfpt_chain, "lambda2": lam, "fall_per_step_markov": first,
                         "gsn": sens["gsn"], "gsn_xi": sens["gsn_xi"], "step_time": sens["step_time"],
                         "xi_c": g0.map.xi_c, "delta2": g0.map.delta2, "xi_min": g0.map.xi_min,
                         **{f"falls_{n}": int(counts.get(n, 0)) for n in FAILURES},
                         "falls_other": int(sum(c for f, c in counts.items() if f not in FAILURES)),
                         "mesh_states": int(sum(np.isfinite(meshes[a][a].xi).sum() for a in range(len(gaits)))),
                         "engine": options.engine, "controller": name, "information": information,
                         "parameter_low": math.nan, "parameter_high": math.nan, "saturated_share": math.nan,
                         **tally.energy_columns(),
                         "status": "ok", "reason": ""})
            if name == "library":
                runs.append({"height_std": np.full(options.runs, std), "run": np.arange(options.runs),
                             "steps": steps.copy(), "failure": failures})
                ks = np.arange(0, options.max_steps + 1, max(1, options.max_steps // 100))
                mc = np.asarray(survival_curve(steps, fell, options.max_steps), float)[ks]
                survival.append({"height_std": np.full(ks.size, std), "step": ks, "survival_mc": mc,
                                 "survival_markov": np.full(ks.size, math.nan)})
        if chain is not None:
            policy_rows += _policy_rows(base, std, control.information, meshes, heights, names, chain)
    tables = {"terrain": rows, "policy": policy_rows or [{**base, "status": "ok", "reason": "no roughness > 0"}]}
    tables["terrain_runs"] = {**base, **_concatenated(runs), "censored": np.array([f == "ok" for r in runs for f in r["failure"]]),
                              "status": "ok", "reason": ""}
    tables["terrain_survival"] = {**base, **_concatenated(survival), "status": "ok"}
    return tables


def _chain_numbers(T, chain, pi0, values, controlled: bool) -> tuple[float, float, float]:
    """(MFPT from the start, lambda2, fall probability of the first step) of the fixed gait's or the
    policy's chain."""
    policy = chain.policy if controlled else np.zeros(T.shape[1], int)
    Q = policy_matrix(T, policy)
    live = pi0 > 0
    mfpt = float(pi0[live] @ values[live]) if np.all(np.isfinite(values[live])) else math.inf
    lam = float(np.max(np.abs(np.linalg.eigvals(Q)))) if Q.size else 0.0
    # the first step's fall as the terrain chain's fall_per_step: a doomed step after it included
    mesh_states = slice(0, doomed_state(T))
    return mfpt, lam, float(pi0[mesh_states] @ (1.0 - Q[mesh_states, mesh_states].sum(axis=1)))


def _policy_rows(base, std, information, meshes, heights, names, chain) -> list:
    rows = []
    n_xi, n_h = meshes[0][0].shape
    for a in range(len(meshes)):
        for i in range(n_xi):
            for j in range(n_h):
                xi = meshes[a][a].xi[i, j]
                if not math.isfinite(xi):
                    continue
                s = (a * n_xi + i) * n_h + j
                nexts = [(math.nan, chain.policy[s])] if chain.policy.ndim == 1 else \
                    [(float(heights[m]), chain.policy[s, m]) for m in range(n_h)]
                for next_height, b in nexts:
                    rows.append({**base, "height_std": std, "information": information, "gait_before": names[a],
                                 "xi": float(xi), "height": float(heights[j]), "next_height": next_height,
                                 "gait": names[int(b)], "mfpt": float(chain.values[s]),
                                 "mfpt_fixed": float(chain.fixed_values[s]), "status": "ok", "reason": ""})
    return rows


def _concatenated(parts: list[dict]) -> dict:
    """Column dicts with the same keys, concatenated (one per roughness)."""
    if not parts:
        return {}
    return {name: np.concatenate([np.asarray(part[name]) for part in parts]) for name in parts[0]}
