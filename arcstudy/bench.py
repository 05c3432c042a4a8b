"""Benchmarks: ``python -m arcstudy.bench`` (``make bench``) writes ``reports/bench.json``.

Everything is measured in one run on this machine (a few minutes): the compiled simulator and, for
the record, the reference scipy one; the analytic map's stability point; sweeps through the library
runner (``run_sweep``) with 1 and 2 workers and on a grid 4x larger; the symbolic derivation and
the warm import, and numba's compile and cache-load times, each in a fresh subprocess with its own
cache directory. Timings are the best of a few repeats (the machine is shared), except sweeps and
subprocesses, which run once. Speed is measured here, never asserted by tests.

The JSON says where and when: ``machine`` (CPU model, cores, library versions), ``date`` and
``commit`` (``+dirty`` with uncommitted edits), and ``load_average_1min``: per figure, the load
average [before, after] its measurement. ``real_time_factor`` is measured three times, minutes
apart (``real_time_factor_runs``), and is the smallest. The run prints each figure beside its
target, MISSED where it is not met. ``--only test_suite`` adds ``test_suite_s`` (the whole suite
from a cold cache, minutes), which a full run leaves out.

Example
-------
    .venv/bin/python -m arcstudy.bench                 # -> reports/bench.json
    .venv/bin/python -m arcstudy.bench -o /tmp/b.json --quick
    .venv/bin/python -m arcstudy.bench --only test_suite  # -> test_suite_s in reports/bench.json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path

import numpy as np

from arcstudy.bench_scale import SCALE_TARGETS, monte_carlo_steps, scale_figures
from arcstudy.model.paper import PAPER_XI_C
from arcstudy.sweep.store import write_json

XI_CYCLE = PAPER_XI_C  # the cyclic gait of the benchmarks: the paper's common xi_c (Table 2)
RADIUS = 0.5


def _best(fn, repeats: int) -> float:
    """Smallest wall time of ``repeats`` calls [s]."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def _subprocess_seconds(code: str, cache: Path) -> tuple[float, str]:
    """Wall time of ``python -c code`` in a fresh process with ARCSTUDY_CACHE_DIR=cache, and its stdout."""
    env = dict(os.environ, ARCSTUDY_CACHE_DIR=str(cache))
    root = str(Path(__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [root, env.get("PYTHONPATH")]))
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return time.perf_counter() - start, done.stdout.strip()


def _cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``; the architecture where there is none)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def commit_of(machine: dict) -> str:
    """The commit measured, ``+dirty`` when the tree had uncommitted edits (from ``machine_info``)."""
    return f"{machine.get('git_commit')}{'+dirty' if machine.get('git_dirty') else ''}"


def load_average() -> float:
    """The 1-minute load average (the machine is shared: it says how far to trust a timing)."""
    return round(os.getloadavg()[0], 2)


def machine_info() -> dict:
    """Where and when the figures were measured, and with which code (the report's performance
    section quotes it)."""
    from .sweep.runner import code_identity

    versions = {}
    for name in ("numpy", "scipy", "sympy", "numba", "llvmlite", "joblib"):
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    code = code_identity()
    return {
        "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "host": platform.node(),
        "cpu_model": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "cpu": platform.processor() or platform.machine(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "git_commit": code["git_commit"],
        "git_dirty": code["git_dirty"],
        "arcstudy_version": code["arcstudy_version"],
        # the machine is shared: the load when the bench started says how far to trust a timing
        "load_average_1min": load_average(),
        **versions,
    }


def startup_figures(tmp: Path) -> dict:
    """Derivation (sympy, as after a change of the derivation), model import, numba compile (cold)
    and cache load (warm), each in a fresh subprocess with a cache directory of its own."""
    cold = tmp / "cache-cold"
    cold.mkdir()
    # the derivation runs only after a change of it (``python -m arcstudy.model.codegen``); the
    # model a run imports is the committed module
    derive = "from arcstudy.model.codegen import generate_source; generate_source()"
    derivation_cold, _ = _subprocess_seconds(derive, cold)
    load = "from arcstudy.model.codegen import load_generated; load_generated()"
    warm_import, _ = _subprocess_seconds("import arcstudy.model.biped; " + load, cold)
    # numba: the same derived model, no compiled kernels yet; then a second process loads them
    jit_code = "from arcstudy.sim.compile import warm_up; print(warm_up())"
    jit_cold_wall, jit_cold = _subprocess_seconds(jit_code, cold)
    jit_warm_wall, jit_warm = _subprocess_seconds(jit_code, cold)
    return {
        "derivation_cold_s": round(derivation_cold, 3),
        "import_warm_s": round(warm_import, 3),
        "jit_compile_s": round(float(jit_cold), 3),
        "jit_compile_process_s": round(jit_cold_wall, 3),
        "jit_load_warm_s": round(float(jit_warm), 3),
        "jit_load_warm_process_s": round(jit_warm_wall, 3),
    }


def _cyclic_gait():
    """(gait, simulation settings, q0, dq0): the calibrated cyclic gait at R = 0.5 and the
    simulation study's settings (tolerances, sample rate), the run every real-time factor is of."""
    from .analysis.calibration import calibrate_torso_angle
    from .model.params import GaitParams, RobotParams
    from .sim.hybrid import cycle_start_state
    from .studies.common import prepare
    from .studies.simulation.options import SimulationOptions

    robot = RobotParams(radius=RADIUS)
    gait = GaitParams()
    gait = gait.replace(torso_angle=calibrate_torso_angle(robot, gait, XI_CYCLE))
    g = prepare(robot, gait)
    study = SimulationOptions()
    settings = {"rtol": study.rtol, "atol": study.atol, "sample_rate": study.sample_rate}
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    return g, settings, q0, dq0


RTF_STEPS = 20


def _real_time_run(fast, q0, dq0, record: bool):
    """(best wall time, simulated time, result) of RTF_STEPS steps of ``fast`` from (q0, dq0)."""
    result = {}

    def run():
        fast.nfev = 0
        result["r"] = fast.run(q0, dq0, RTF_STEPS, record=record)
    # a run is ~12 ms: the best of 15 spread over ~0.2 s, because this shared host's speed
    # drifts by tens of per cent from one second to the next (rhs_us 0.18-0.25 between runs)
    wall = _best(run, 15)
    res = result["r"]
    return wall, sum(s.duration for s in res.steps), res


def real_time_factor_run() -> dict:
    """One more measurement of ``real_time_factor`` (the run of ``simulation_figures``), with the
    load average before and after: the bench takes three, spread over its run."""
    from .sim.hybrid import Simulator

    g, settings, q0, dq0 = _cyclic_gait()
    fast = Simulator(g.biped, g.path, engine="fast", **settings)
    before = load_average()
    wall, simulated, _ = _real_time_run(fast, q0, dq0, record=True)
    return {"real_time_factor": round(simulated / wall, 1), "load_average_1min": [before, load_average()]}


def _cold_sweep(config: str, cache: Path, out: Path) -> tuple[float, float | None, list[str]]:
    """``arcstudy sweep config`` in a fresh process on the cache directory ``cache``: (wall time,
    seconds to its first line on stderr or None, the stderr lines)."""
    env = dict(os.environ, ARCSTUDY_CACHE_DIR=str(cache))
    root = Path(__file__).resolve().parent.parent
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(root), env.get("PYTHONPATH")]))
    start = time.perf_counter()
    child = subprocess.Popen([sys.executable, "-m", "arcstudy.cli", "sweep", config, "--out", str(out), "--force"],
                             cwd=root, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    first, lines = None, []
    for line in child.stderr:
        first = time.perf_counter() - start if first is None else first
        lines.append(line.rstrip())
    if child.wait() != 0:
        raise RuntimeError(f"cold sweep of {config} failed: {lines[-3:]}")
    return time.perf_counter() - start, first, lines


def cold_start_figures(tmp: Path) -> dict:
    """``cold_start_s``: the stability sweep of Fig. 8 from the CLI on an empty cache directory
    (it compiles no kernel; the model is the committed generated module); and a one-point simulation
    sweep on another empty cache (``run_steps``), for what a simulating study waits for once."""
    stability_s, first, lines = _cold_sweep("configs/paper/fig08-stability.yaml", tmp / "cold-stability", tmp / "o1")
    sim_config = tmp / "cold-simulation.yaml"
    sim_config.write_text("name: cold-simulation\nstudy: simulation\nsimulation: {steps: 2, sample_rate: 0.0}\n")
    simulation_s, sim_first, sim_lines = _cold_sweep(str(sim_config), tmp / "cold-simulation", tmp / "o2")
    return {"cold_start_s": round(stability_s, 2),
            "cold_start_details": {"config": "configs/paper/fig08-stability.yaml (204 points, 1 worker)",
                                   "first_message_s": None if first is None else round(first, 2),
                                   "messages": [line for line in lines if line.startswith("arcstudy:")],
                                   "simulation_sweep_s": round(simulation_s, 2),
                                   "simulation_first_message_s": None if sim_first is None else round(sim_first, 2),
                                   "simulation_messages": [line for line in sim_lines if line.startswith("arcstudy:")],
                                   "note": "each in a fresh process on an empty ARCSTUDY_CACHE_DIR"}}


def simulation_figures(quick: bool) -> dict:
    """RHS cost and real-time factor of both simulators on the cyclic gait at R = 0.5."""
    from .sim.compile import warm_up
    from .sim.hybrid import Simulator
    from .studies.stability.point import run_point

    jit_in_process = warm_up()
    g, settings, q0, dq0 = _cyclic_gait()
    robot, gait = g.robot, g.gait
    x0 = np.concatenate([q0, dq0])

    fast = Simulator(g.biped, g.path, engine="fast", **settings)
    ref = Simulator(g.biped, g.path, engine="reference", **settings)
    repeats = 20_000 if quick else 200_000
    fast.integrator.repeat_closed_loop(x0, 10)
    rhs_s = _best(lambda: fast.integrator.repeat_closed_loop(x0, repeats), 5) / repeats
    rhs_py = _best(lambda: [fast.rhs(0.0, x0) for _ in range(2000)], 3) / 2000
    ref_rhs = _best(lambda: [ref.rhs(0.0, x0) for _ in range(200)], 3) / 200

    steps = RTF_STEPS
    before = load_average()
    fast_runs = [_real_time_run(fast, q0, dq0, record) for record in (True, False)]
    rtf_load = [before, load_average()]
    wall, simulated, res = fast_runs[0]
    assert res.status == "ok", res.reason
    tracking = max(s.tracking_error for s in res.steps)
    xi = np.array([s.xi_pre for s in res.steps])

    ref_steps = 1 if quick else 2
    ref_box = {}

    def ref_run():
        ref_box["r"] = ref.run(q0, dq0, ref_steps, record=True)
    ref_wall = _best(ref_run, 1 if quick else 2)
    ref_simulated = sum(s.duration for s in ref_box["r"].steps)

    point_repeats = 50 if quick else 300
    run_point(robot, gait)
    times = []
    for _ in range(point_repeats):
        start = time.perf_counter()
        run_point(robot, gait)
        times.append(time.perf_counter() - start)
    point_s = float(np.median(times))
    step_s = wall / steps
    batch_s, batch_points = _stability_batch_seconds(quick)
    profile = _step_profile(fast, q0, dq0, steps)

    return {
        "real_time_factor": round(simulated / wall, 1),
        "real_time_factor_runs": [{"real_time_factor": round(simulated / wall, 1), "load_average_1min": rtf_load}],
        "real_time_factor_no_record": round(fast_runs[1][1] / fast_runs[1][0], 1),
        "simulation_settings": {**settings, "steps": steps, "radius": RADIUS,
                                "torso_angle": gait.torso_angle, "xi_c": g.map.xi_c,
                                "record": True},
        "tracking_error_max": tracking,
        "xi_pre_deviation_from_xi_c_max_rel": float(np.max(np.abs(xi / g.map.xi_c - 1))),
        "simulated_step_s": simulated / steps,
        "wall_per_step_ms": round(step_s * 1e3, 4),
        "rhs_us": round(rhs_s * 1e6, 4),
        "rhs_python_call_us": round(rhs_py * 1e6, 3),
        "rhs_evaluations_per_step": round(res.rhs_evaluations / steps),
        "stability_point_ms": round(point_s * 1e3, 4),
        "stability_point_ms_min": round(min(times) * 1e3, 4),
        "map_speedup_vs_simulation": round(step_s / point_s, 2),
        "reference_real_time_factor": round(ref_simulated / ref_wall, 3),
        "reference_rhs_us": round(ref_rhs * 1e6, 2),
        "reference_wall_per_step_ms": round(ref_wall / ref_steps * 1e3, 2),
        "reference_map_speedup_vs_simulation": round(ref_wall / ref_steps / point_s, 1),
        "speedup_fast_vs_reference": round((ref_wall / ref_steps) / step_s, 1),
        # issue 13's name for it: the fast engine over ``engine: reference``, the same run
        "peer_ratio_simulation": round((ref_wall / ref_steps) / step_s, 1),
        "stability_point_ms_batched": round(batch_s / batch_points * 1e3, 4),
        "stability_batch_points": batch_points,
        "step_profile_ms": profile,
        "jit_warm_up_in_bench_s": round(jit_in_process, 3),
    }


def _stability_batch_seconds(quick: bool) -> tuple[float, int]:
    """Best wall time of ``stability_batch`` on the stability sweep's grid (Figs 8-9 ranges), and
    its number of points."""
    from .model.params import GaitParams, RobotParams
    from .studies.stability.batch import stability_batch

    radii, angles = (25, 40) if quick else (50, 40)
    points = [(RobotParams(radius=float(r)), GaitParams(step_angle=float(a), torso_angle=-0.018))
              for r in np.linspace(0.0, 1.4, radii) for a in np.linspace(0.04, 0.40, angles)]
    stability_batch(points[:8])
    return _best(lambda: stability_batch(points), 3), len(points)


def _step_profile(sim, q0, dq0, steps: int) -> dict:
    """CPU time per simulated step [ms] (``time.process_time``, best of 5 runs of ``steps`` steps).

    ``total`` is the run as the studies make it: the compiled step loop, one ``run_steps`` kernel
    call (``run_steps_kernel``) and the Python that turns its arrays into records
    (``records``). Inside the kernel, the split comes from the same run by the Python step loop
    (``Simulator.reference_run``: the same kernels one step at a time, bitwise the same run), timing each
    kernel call: ``integration_kernel``, ``statistics_kernel``, ``impact_kernel``;
    ``python_loop_total`` is that run's own total (what the compiled loop saves)."""
    from .sim.hybrid import Simulator

    py = Simulator(sim.biped, sim.path, engine="fast", rtol=sim.rtol, atol=sim.atol,
                   sample_rate=sim.sample_rate)
    spent = {"integrate": 0.0, "statistics": 0.0, "impact": 0.0, "run_steps": 0.0}

    def timed(name, fn):
        def call(*args, **kwargs):
            start = time.process_time()
            out = fn(*args, **kwargs)
            spent[name] += time.process_time() - start
            return out
        return call
    for name in ("integrate", "statistics", "impact"):
        setattr(py.integrator, name, timed(name, getattr(py.integrator, name)))
    original = sim.integrator.run_steps
    sim.integrator.run_steps = timed("run_steps", original)

    def best_total(run):
        best = None
        for _ in range(5):
            for name in spent:
                spent[name] = 0.0
            start = time.process_time()
            run(q0, dq0, steps, record=True)
            total = time.process_time() - start
            if best is None or total < best[0]:
                best = (total, dict(spent))
        return best
    try:
        compiled_total, compiled_parts = best_total(sim.run)
    finally:
        sim.integrator.run_steps = original
    python_total, parts = best_total(py.reference_run)
    per = 1e3 / steps
    return {"total": round(compiled_total * per, 4),
            "run_steps_kernel": round(compiled_parts["run_steps"] * per, 4),
            "records": round((compiled_total - compiled_parts["run_steps"]) * per, 4),
            "integration_kernel": round(parts["integrate"] * per, 4),
            "statistics_kernel": round(parts["statistics"] * per, 4),
            "impact_kernel": round(parts["impact"] * per, 4),
            "python_loop_total": round(python_total * per, 4)}


def _stability_config(name: str, radii: int, angles: int, batched: bool = False):
    from .sweep.config import parse_config

    return parse_config({
        "name": name,
        "study": "stability",
        "gait": {"step_angle": 0.24, "torso_angle": -0.018},
        **({"stability": {"batched": True}} if batched else {}),
        "sweep": {"radius": {"start": 0.0, "stop": 1.4, "num": radii},
                  "step_angle": {"start": 0.04, "stop": 0.40, "num": angles}},
    })


def sweep_figures(tmp: Path, quick: bool) -> dict:
    """Stability sweeps through ``run_sweep``: 1 vs 2 workers, and a grid 4x larger (1 worker)."""
    from .sweep.runner import run_sweep

    out = tmp / "sweeps"
    base = (25, 40) if quick else (50, 80)        # radius x step_angle
    # >= 30 s on one worker (issue 13: "on a sweep of at least 30 s"), ~0.5 ms a point
    long = (50, 80) if quick else (250, 280)
    big = (2 * base[0], 2 * base[1])

    def timed(config, workers):
        result = run_sweep(config, out / f"w{workers}", workers=workers, progress=False, force=True)
        return result.wall_time, result.points, result.status_counts

    # 1 worker before and after the 2-worker run: the machine is shared, its load drifts
    loads = [round(os.getloadavg()[0], 2)]
    t1a, n_long, counts = timed(_stability_config("bench-long", *long), 1)
    loads.append(round(os.getloadavg()[0], 2))
    t2, _, _ = timed(_stability_config("bench-long", *long), 2)
    loads.append(round(os.getloadavg()[0], 2))
    t1b, _, _ = timed(_stability_config("bench-long", *long), 1)
    loads.append(round(os.getloadavg()[0], 2))
    t1 = 0.5 * (t1a + t1b)
    tb, n_base, _ = timed(_stability_config("bench-base", *base), 1)
    t4, n_big, _ = timed(_stability_config("bench-big", *big), 1)
    timed(_stability_config("bench-batched-warm", 10, 10, batched=True), 1)
    t_batched, n_batched, batched_counts = timed(_stability_config("bench-batched", *long, batched=True), 1)
    return {
        "parallel_efficiency_2_workers": round(t1 / t2 / 2.0, 3),
        "sweep_points_per_s": round(n_long / t1, 1),
        "sweep_points_per_s_2_workers": round(n_long / t2, 1),
        "grid_4x_time_ratio": round(t4 / tb, 3),
        # issue 13: the batched map (stability: {batched: true}) through the whole runner
        "stability_point_ms_sweep_batched": round(t_batched / n_batched * 1e3, 4),
        "sweep_details": {
            "long_points": n_long, "long_1_worker_s": [round(t1a, 3), round(t1b, 3)], "long_2_workers_s": round(t2, 3),
            "long_status_counts": counts,
            "load_average_1min_before_during_after": loads,
            "note": "run_sweep's wall time, everything included: expanding the points, starting the two loky "
                    "workers (cold executor: spawn and imports), the tasks, the part commits, streaming the "
                    "final table and the manifest; efficiency = mean of the 1-worker runs before and after / "
                    "(2 x the 2-worker run)",
            "base_points": n_base, "base_s": round(tb, 3), "big_points": n_big, "big_s": round(t4, 3),
            "batched_points": n_batched, "batched_s": round(t_batched, 3), "batched_status_counts": batched_counts,
            "batched_note": "1 worker, run_sweep's wall time over the points (expand, chunks of 512 points "
                            "through stability_batch, parts, final table), after a small warm-up sweep",
        },
    }


TARGETS = {
    "real_time_factor": (">=", 1000.0),  # issue 13 (wave 1: >= 100)
    "peer_ratio_simulation": (">=", 200.0),
    "stability_point_ms_batched": ("<=", 0.1),
    "stability_point_ms_sweep_batched": ("<=", 0.1),  # issue 13: amortised in a sweep
    "rhs_us": ("<=", 10.0),
    "stability_point_ms": ("<=", 1.0),
    "parallel_efficiency_2_workers": (">=", 0.9),  # issue 13 (wave 1: >= 0.8)
    "import_warm_s": ("<=", 1.0),
    "derivation_cold_s": ("<=", 10.0),
    "grid_4x_time_ratio": ("<=", 4.4),
}


def optimize_figures(quick: bool) -> dict:
    """One gait optimisation (issue 11): paper's robot, R = 0.5, mu = 0.6, one start (SLSQP)."""
    from .analysis.optimize import GaitProblem, Limits, optimize_gait
    from .model.params import GaitParams, RobotParams
    from .studies.common import prepare

    g = prepare(RobotParams(radius=RADIUS), GaitParams(), calibrate_xi=XI_CYCLE)
    free = ("final_slopes", "stance_extension", "swing_retraction", "torso_mid_ratio", "torso_angle")
    start = time.perf_counter()
    problem = GaitProblem(g.robot, g.gait, free, "cost_of_transport", Limits(friction=0.6))
    result = optimize_gait(problem, starts=1, max_iterations=20 if quick else 100)
    wall = time.perf_counter() - start
    return {"optimize_point_s": round(wall, 3), "optimize_evaluations": result.evaluations,
            "optimize_evaluation_ms": round(wall / result.evaluations * 1e3, 3),
            "optimize_iterations": result.iterations}


def mfpt_eval_figures(quick: bool) -> dict:
    """One gait's MFPT by the smooth surrogate chain (issues 20, 23): the paper's robot and path at
    R = 0.5, sigma = 1 cm, best of several calls, each from an empty model cache (its step model
    built, as for every new design an optimiser tries) [ms]."""
    from .analysis.mfpt_surrogate import clear_models, surrogate_mfpt
    from .model.params import GaitParams, RobotParams
    from .studies.common import prepare

    g = prepare(RobotParams(radius=RADIUS), GaitParams(), calibrate_xi=16.27)

    def fresh():  # a gait the surrogate has not seen: its step model built, nothing kept from the last call
        clear_models()
        return surrogate_mfpt(g.biped, g.path, g.map.xi_c, 0.01)

    seconds = _best(fresh, 3 if quick else 20)
    return {"mfpt_eval_ms": round(seconds * 1e3, 3)}


#: Issue 23's accuracy cases (D240): the paper's robot and path, radius [m] -> roughnesses [m].
SURROGATE_CASES = {0.0: (0.008, 0.010, 0.012, 0.015, 0.020), 0.2: (0.008, 0.010, 0.012),
                   0.5: (0.008, 0.010, 0.012, 0.015, 0.020), 0.8: (0.008, 0.010, 0.012)}
#: The landed chain the surrogate is measured against: this config's terrain options (its mesh).
SURROGATE_REFERENCE = "configs/beyond-paper/rough-ground-terrain.yaml"
#: A surrogate within this fraction of the chain's MFPT counts in ``surrogate_within_10pct`` [-].
SURROGATE_TOLERANCE = 0.10
#: The surrogate's grid (xi nodes, height nodes) at which its discretisation no longer matters to
#: these cases (D400: 241 x 33 moves R = 0, 8 mm by 2 % more), to tell the model's error from the grid's.
SURROGATE_FINE_GRID = (121, 17)


#: Monte Carlo walks per accuracy case: enough to resolve 10 % (the 95 % interval of ~1000 falls
#: is +-6 %), ~1-3 s a case on the compiled walks (D441); ``--quick``: a fifth.
SURROGATE_MC_RUNS = 1000


def surrogate_case(radius: float, std: float, options, runs: int) -> dict:
    """One case of ``surrogate_accuracy_figures``: the surrogate MFPT of the paper's path at
    ``radius`` on roughness ``std``, the landed chain's (``terrain.point.cycle_chain`` with the
    terrain ``options``, its mesh sized for this roughness) and ``runs`` Monte Carlo walks of the
    terrain study's simulator and walks (``terrain.point.monte_carlo_walks``: the options'
    max_steps and seed). Each roughness draws its own streams (roughness key: std in 10 um), so
    the cases' Monte Carlo errors are independent across sigma (D441)."""
    from .analysis.first_passage import geometric_mfpt
    from .analysis.mfpt_surrogate import surrogate_mfpt
    from .model.params import GaitParams, RobotParams
    from .sim.hybrid import cycle_start_state
    from .studies.common import prepare
    from .studies.terrain.point import cycle_chain, make_simulator, monte_carlo_walks, point_key, walk_simulator

    g = prepare(RobotParams(radius=radius), GaitParams(), calibrate_xi=options.calibrate_xi)
    terrain = options.model_copy(update={"height_std": std, "runs": runs})
    surrogate = surrogate_mfpt(g.biped, g.path, g.map.xi_c, std, friction=g.gait.friction).mfpt
    fine = surrogate_mfpt(g.biped, g.path, g.map.xi_c, std, friction=g.gait.friction,
                          xi_nodes=SURROGATE_FINE_GRID[0], height_nodes=SURROGATE_FINE_GRID[1]).mfpt
    chain = cycle_chain(g, terrain, std).mfpt
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    steps, failures, _ = monte_carlo_walks(walk_simulator(g, terrain, make_simulator(g, terrain)), q0, dq0, terrain,
                                           point_key(g.robot, g.gait), int(round(std * 1e5)), std)
    fell = [f for f in failures if f != "ok"]
    mc = geometric_mfpt(len(fell), int(np.sum(steps)))
    counts = ",".join(f"{k}:{v}" for k, v in sorted(Counter(fell).items(), key=lambda kv: -kv[1]))
    return {"radius": radius, "height_std": std, "surrogate": round(surrogate, 4), "chain": round(chain, 4),
            "surrogate_fine": round(fine, 4), "surrogate_fine_mc": round(fine / mc.mfpt, 4),
            "mc": round(mc.mfpt, 4), "mc_low": round(mc.low, 4), "mc_high": round(mc.high, 4),
            "mc_falls": len(fell), "mc_failures": counts,
            "surrogate_chain": round(surrogate / chain, 4), "surrogate_mc": round(surrogate / mc.mfpt, 4),
            "chain_mc": round(chain / mc.mfpt, 4),
            "surrogate_in_mc": bool(mc.low <= surrogate <= mc.high), "chain_in_mc": bool(mc.low <= chain <= mc.high)}


def surrogate_accuracy_figures(quick: bool) -> dict:
    """The surrogate MFPT against the landed chain (issue 23: "within 10 % of the landed chain at its
    default mesh, on the paper's configs"), on D240's 16 cases (``SURROGATE_CASES``): the chain of
    ``SURROGATE_REFERENCE``'s terrain options (mesh_xi x mesh_heights), and Monte Carlo walks
    (SURROGATE_MC_RUNS of them, the config's max_steps and seed; ``--quick`` a fifth), since the
    chain is not the truth either (D332: at R = 0.2 it missed a start lift-off window between its
    height nodes, which its mesh now scans for, D410; until D440 it counted a doomed step's fall
    one step early).

    ``surrogate_chain_ratio``: per case ("R=0.5 sigma=10mm") surrogate / chain; ``surrogate_within_
    10pct``: how many of the cases are within SURROGATE_TOLERANCE (target: all); ``surrogate_mc_ratio``
    and ``surrogate_within_10pct_of_mc`` the same against Monte Carlo, ``chain_within_10pct_of_mc``
    the chain's; ``surrogate_in_mc`` and ``chain_in_mc``: how many lie in Monte Carlo's 95 % interval
    (resolving 10 %, so not widened, D441). Every number per case in ``surrogate_accuracy_details``,
    with the surrogate on SURROGATE_FINE_GRID (``surrogate_fine``: its model without its default grid's error). A
    measurement, not a speed: the load does not move it (meshes are cached on disk; a cold cache
    costs about a minute per radius)."""
    from .sweep.compose import load_config

    options = load_config(Path(__file__).resolve().parent.parent / SURROGATE_REFERENCE).options
    runs = SURROGATE_MC_RUNS // 5 if quick else SURROGATE_MC_RUNS
    cases = [surrogate_case(r, s, options, runs) for r, stds in SURROGATE_CASES.items() for s in stds]
    names = [f"R={c['radius']:g} sigma={c['height_std'] * 1e3:g}mm" for c in cases]
    ratios = dict(zip(names, (c["surrogate_chain"] for c in cases)))
    against_mc = dict(zip(names, (c["surrogate_mc"] for c in cases)))

    def within(values):
        return sum(abs(r - 1.0) <= SURROGATE_TOLERANCE for r in values)

    return {"surrogate_chain_ratio": ratios, "surrogate_mc_ratio": against_mc,
            "surrogate_within_10pct": within(ratios.values()),
            "surrogate_within_10pct_of_mc": within(against_mc.values()),
            "chain_within_10pct_of_mc": within(c["chain_mc"] for c in cases),
            "surrogate_fine_within_10pct_of_mc": within(c["surrogate_fine_mc"] for c in cases),
            "surrogate_cases": len(cases),
            "surrogate_in_mc": sum(c["surrogate_in_mc"] for c in cases),
            "chain_in_mc": sum(c["chain_in_mc"] for c in cases),
            "surrogate_accuracy_details": {
                "reference": SURROGATE_REFERENCE, "mesh": [options.mesh_xi, options.mesh_heights],
                "surrogate_fine_grid": list(SURROGATE_FINE_GRID),
                "monte_carlo": {"runs": runs, "max_steps": options.max_steps, "seed": options.seed,
                                "streams": "roughness key round(height_std * 1e5): each sigma its own",
                                "interval": "95 % profile likelihood"},
                "cases": cases}}


#: Runs of the front benchmark; its figure is the fastest (D500: the host's speed drifts by 20-30 %
#: within minutes, and a deterministic run can only be slowed by it) [-].
FRONT_RUNS = 2


def optimize_front_figures(quick: bool) -> dict:
    """A 6-point front of cost against MFPT at one radius (issue 20): the paper's robot, R = 0.5,
    mu = 0.6, sigma = 1 cm, the study's defaults, Monte Carlo checks included, one core: the
    fastest of FRONT_RUNS runs, each from an empty surrogate cache, every run's time and points
    met recorded [s]."""
    from .analysis.mfpt_surrogate import clear_models
    from .model.params import GaitParams, RobotParams
    from .studies.optimize import point as study
    from .studies.optimize.options import OptimizeOptions, RequireOptions
    from .sweep.threads import one_blas_thread

    required = (10.0, 100.0) if quick else (10.0, 30.0, 100.0, 300.0, 1000.0, 3000.0)
    options = OptimizeOptions(starts=1, steps=3, require=RequireOptions(mfpt=required, height_std=0.01))
    runs = []
    for _ in range(1 if quick else FRONT_RUNS):
        clear_models()
        start = time.perf_counter()
        with one_blas_thread():  # the floating-point path of a sweep's point (D470)
            rows = study.run_point(RobotParams(radius=RADIUS), GaitParams(), options)["optimize_front"]
        runs.append((round(time.perf_counter() - start, 2), sum(r["status"] == "ok" for r in rows)))
    seconds, _ = min(runs)
    return {"optimize_front_s": seconds, "optimize_front_points": len(rows),
            # a time counts only if every run met every point (MET_ONLY_IF): the fewest met
            "optimize_front_ok": min(ok for _, ok in runs),
            "optimize_front_runs_s": [s for s, _ in runs]}


TARGETS["mfpt_eval_ms"] = ("<=", 20.0)       # issue 23
TARGETS["optimize_front_s"] = ("<=", 60.0)   # issue 23, a 6-point front at one radius
TARGETS["surrogate_within_10pct"] = (">=", float(sum(len(s) for s in SURROGATE_CASES.values())))  # issue 23
TARGETS.update(SCALE_TARGETS)
#: Issue 23's targets ("fast enough to design for robustness").
TARGETS.update({
    "mc_steps_per_s": (">=", 10000.0),  # terrain Monte Carlo, one core
    "cold_start_s": ("<=", 15.0),       # a stability sweep on an empty cache (issue 18)
    "test_suite_s": ("<=", 360.0),      # idle 2-core machine, cold cache (--only test_suite)
    "cluster_efficiency_2_workers": (">=", 0.85),  # 10^5 walks on a LocalCluster (--only cluster)
})


#: A time that counts only when its work succeeded: key -> (count of successes, count asked for).
#: A front that meets none of its required MFPTs in 55 s is not a front in 55 s (D470).
MET_ONLY_IF = {"optimize_front_s": ("optimize_front_ok", "optimize_front_points")}


def check_targets(report: dict) -> dict:
    met = {}
    for key, (op, bound) in TARGETS.items():
        value = report.get(key)
        met[key] = None if value is None else bool(value >= bound if op == ">=" else value <= bound)
        if met[key] and key in MET_ONLY_IF:
            done, asked = (report.get(k) for k in MET_ONLY_IF[key])
            met[key] = done is not None and done == asked
    return met


#: How ``make test`` runs pytest (its ``PYTEST`` line, with ``TEST_WORKERS=auto``; a test keeps
#: the two equal): one process per core, one test file per process at a time (D340).
TEST_SUITE_ARGS = ("-n", "auto", "--dist", "loadfile")


def test_suite_figures(tmp: Path, quick: bool) -> dict:
    """Wall time of the whole test suite (``pytest tests``, run as ``make test`` runs it) in a fresh
    process whose kernel cache is an empty directory (cold: the derivation and every kernel compiled
    inside the run). Minutes: measured only when asked (``--only test_suite``)."""
    cache = tmp / "cache-tests"
    cache.mkdir()
    root = Path(__file__).resolve().parent.parent
    env = dict(os.environ, ARCSTUDY_CACHE_DIR=str(cache))
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(root), env.get("PYTHONPATH")]))
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", *TEST_SUITE_ARGS, "-p", "no:cacheprovider", "tests"],
                          cwd=root, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    summary = (done.stdout.strip().splitlines() or [""])[-1]
    return {"test_suite_s": round(wall, 1),
            "test_suite_details": {"exit_status": done.returncode, "summary": summary,
                                   "command": " ".join(["pytest", "-q", *TEST_SUITE_ARGS, "tests"]),
                                   "cache": "cold: an empty ARCSTUDY_CACHE_DIR (derivation and kernels compiled in the run)"}}


CLUSTER_CONFIG = "configs/studies/terrain-cluster.yaml"


def _load_study_kernels() -> float:
    """On a dask worker: load (or compile) the kernels a simulating study needs [s]."""
    from .sim.compile import STUDY_KERNELS, load_kernels

    return load_kernels(STUDY_KERNELS)[1]["seconds"]


def cluster_run(config, out: Path, workers: int) -> dict:
    """``run_sweep`` of ``config`` on a fresh dask LocalCluster of ``workers`` single-threaded worker
    processes, the kernels loaded in every worker (and in this process) before the clock starts.

    Returns ``{"sweep_s", "start_s", "load_average_1min", "tables"}``: the sweep's wall time
    (``run_sweep`` given the running cluster's address: points, batches, parts and the final tables),
    the cluster's start (processes, imports, kernels), the load average [before, after] the sweep and
    every table of the result (name -> DataFrame).
    """
    import dask
    import distributed
    import pandas as pd

    from .sim.compile import STUDY_KERNELS, warm_up
    from .sweep.runner import DASK_WORKER_CONFIG, run_sweep

    warm_up(STUDY_KERNELS)  # here too: run_sweep loads them in its own process with 1 worker only
    began = time.perf_counter()
    # the workers' settings docs/cluster.md gives for a cluster's workers (no profiler, slow monitors)
    with dask.config.set(DASK_WORKER_CONFIG), distributed.LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        client.run(_load_study_kernels)
        start_s = time.perf_counter() - began
        before, cpu_before, own_before = load_average(), client.run(time.process_time), time.process_time()
        result = run_sweep(config, out, workers=workers, backend="dask", scheduler=cluster.scheduler_address,
                           progress=False, force=True)
        own, cpu = time.process_time() - own_before, client.run(time.process_time)
        load = [before, load_average()]
    tables = {name: pd.read_parquet(result.out_dir / file) for name, file in result.manifest["tables"].items()}
    return {"sweep_s": result.wall_time, "start_s": start_s, "load_average_1min": load, "tables": tables,
            "workers_cpu_s": sorted(round(cpu[w] - cpu_before[w], 2) for w in cpu if w in cpu_before),
            "driver_cpu_s": round(own, 2)}


def _scaling_job(walks: int, ready, go, out) -> None:
    """In a process of its own: load the kernels, design one gait (R = 0.5 m), then, once ``go`` is
    set, run ``walks`` Monte Carlo walks of up to 10 steps on 12 mm; ``out`` gets (CPU s, wall s)."""
    from .model.params import GaitParams, RobotParams
    from .sim.compile import STUDY_KERNELS, load_kernels
    from .sim.hybrid import cycle_start_state
    from .studies.step_height.point import prepare_cycle
    from .studies.terrain.options import TerrainOptions
    from .studies.terrain.point import walk_simulator
    from .sweep.threads import one_blas_thread

    load_kernels(STUDY_KERNELS)
    options = TerrainOptions(height_std=0.012, runs=walks, max_steps=10, markov=False, mc_rtol=1e-4)
    with one_blas_thread():
        g, sim = prepare_cycle(RobotParams(radius=RADIUS), GaitParams(), options)
        walker = walk_simulator(g, options, sim)
        q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
        heights = np.random.default_rng(1).normal(0.0, 0.012, (walks, 10))
        walker.walks(q0, dq0, heights[:2])
        ready.release()
        go.wait()
        cpu, wall = time.process_time(), time.perf_counter()
        walker.walks(q0, dq0, heights)
        out.put((time.process_time() - cpu, time.perf_counter() - wall))


def machine_scaling(walks: int = 10000) -> dict:
    """What two cores of this host give the walks, outside any sweep: ``walks`` walks in one
    process alone, then in each of two processes at once (spawned, kernels loaded before the clock
    starts). ``scaling`` = 2 t1 / t2 (2: two full cores); the cluster's efficiency cannot exceed
    ``scaling / 2`` by much. Also each process's CPU time over its wall time."""
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    result = {}
    for n in (1, 2):
        ready, go, out = context.Semaphore(0), context.Event(), context.Queue()
        procs = [context.Process(target=_scaling_job, args=(walks, ready, go, out)) for _ in range(n)]
        for proc in procs:
            proc.start()
        for _ in procs:
            ready.acquire()
        go.set()
        runs = [out.get() for _ in procs]
        for proc in procs:
            proc.join()
        result[n] = {"wall_s": [round(w, 3) for _, w in runs], "cpu_s": [round(c, 3) for c, _ in runs]}
    t1, t2 = result[1]["wall_s"][0], max(result[2]["wall_s"])
    return {"scaling": round(2.0 * t1 / t2, 3), "walks_per_process": walks, **{f"{n}_process": v for n, v in result.items()},
            "load_average_1min": load_average()}


def tables_equal(first: dict, second: dict) -> dict:
    """Per table name of either, whether both runs have it and it is equal value for value (columns,
    dtypes, order, NaN where NaN)."""
    return {name: name in first and name in second and bool(first[name].equals(second[name]))
            for name in sorted(set(first) | set(second))}


def cluster_figures(tmp: Path, quick: bool, config=None) -> dict:
    """``cluster_efficiency_2_workers``: the terrain sweep of ``CLUSTER_CONFIG`` (10^5 walks; with
    ``--quick`` a tenth of the runs; ``config``: another parsed config) on a dask LocalCluster of 1,
    then of 2 single-threaded worker processes (``cluster_run``); efficiency = t1 / (2 t2) of the
    sweeps' wall times, the clusters' starts reported beside them; and whether every table of the two
    runs is equal, value for value. A few minutes: measured only when asked (``--only cluster``), on
    an idle machine to mean anything."""
    import yaml

    from .sweep.config import parse_config

    label = CLUSTER_CONFIG if config is None else config.name
    if config is None:
        path = Path(__file__).resolve().parent.parent / CLUSTER_CONFIG
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        if quick:
            data["terrain"]["runs"] //= 10
        config = parse_config(data, file=str(path))
    scaling = machine_scaling(10000 if config is None and not quick else 2000)
    runs = {workers: cluster_run(config, tmp / f"cluster-{workers}", workers) for workers in (1, 2)}
    one, two = runs[1], runs[2]
    equal = tables_equal(one["tables"], two["tables"])
    walks = one["tables"]["terrain_runs"]
    steps = int(walks["steps"].sum()) + int((~walks["censored"]).sum())  # each fall's step is simulated too
    return {"cluster_efficiency_2_workers": round(one["sweep_s"] / (2.0 * two["sweep_s"]), 3),
            "cluster_details": {
                "config": label, "quick": quick,
                "points": int(one["tables"]["terrain"]["point"].nunique()), "walks": int(len(walks)),
                "steps": steps,
                "wall_1_worker_s": round(one["sweep_s"], 3), "wall_2_workers_s": round(two["sweep_s"], 3),
                "steps_per_s_1_worker": round(steps / one["sweep_s"], 1),
                "steps_per_s_2_workers": round(steps / two["sweep_s"], 1),
                "cluster_start_s": [round(one["start_s"], 1), round(two["start_s"], 1)],
                "efficiency_with_start": round((one["sweep_s"] + one["start_s"])
                                               / (2.0 * (two["sweep_s"] + two["start_s"])), 3),
                "tables_equal": all(equal.values()), "tables_compared": equal,
                "load_average_1min": {1: one["load_average_1min"], 2: two["load_average_1min"]},
                "workers_cpu_s": {1: one["workers_cpu_s"], 2: two["workers_cpu_s"]},
                "driver_cpu_s": {1: one["driver_cpu_s"], 2: two["driver_cpu_s"]},
                "machine_scaling": scaling,
                "note": "efficiency = t1 / (2 t2) of run_sweep's wall times on a running LocalCluster whose "
                        "workers have loaded the kernels (cluster_start_s: that start, per run, not in t); "
                        "workers_cpu_s: each worker's CPU time over the sweep (the same work: equal sums "
                        "mean no CPU lost to running two at once); driver_cpu_s: this process's (the "
                        "LocalCluster's scheduler and nannies included); machine_scaling: the same walks "
                        "outside any sweep, 1 process then 2 at once (scaling 2: two full cores)"}}


#: Figures measured only when asked (``--only NAME``), and the groups ``--only`` can re-measure
#: into an existing bench.json.
ON_REQUEST = {"test_suite": test_suite_figures, "cluster": cluster_figures}


def _sweeps_only(tmp: Path, quick: bool) -> dict:
    figures = sweep_figures(tmp, quick)
    batch_s, batch_points = _stability_batch_seconds(quick)  # the same map, outside the runner
    figures.update(stability_point_ms_batched=round(batch_s / batch_points * 1e3, 4),
                   stability_batch_points=batch_points)
    return figures


GROUPS = {"sweeps": _sweeps_only, "startup": lambda tmp, quick: startup_figures(tmp),
          "cold_start": lambda tmp, quick: cold_start_figures(tmp),
          "monte_carlo": lambda tmp, quick: monte_carlo_steps(quick),
          "simulation": lambda tmp, quick: simulation_figures(quick), "scale": scale_figures,
          "optimize": lambda tmp, quick: optimize_figures(quick),
          "mfpt_eval": lambda tmp, quick: mfpt_eval_figures(quick),
          "optimize_front": lambda tmp, quick: optimize_front_figures(quick),
          "surrogate_accuracy": lambda tmp, quick: surrogate_accuracy_figures(quick), **ON_REQUEST}


def _measure(report: dict, loads: dict, group, tmp: Path, quick: bool) -> dict:
    """Run one group of figures into ``report``; each figure's load average [before, after] into ``loads``."""
    before = load_average()
    figures = group(tmp, quick)
    after = load_average()
    report.update(figures)
    loads.update({key: [before, after] for key in figures})
    return figures


def _record_real_time_factor(report: dict, loads: dict) -> None:
    """Add a run to ``real_time_factor_runs``; ``real_time_factor`` is the smallest (the target
    holds in each run), its load the range over the runs."""
    runs = report.setdefault("real_time_factor_runs", [])
    if len(runs) < 3:
        runs.append(real_time_factor_run())
    report["real_time_factor"] = min(r["real_time_factor"] for r in runs)
    span = [x for r in runs for x in r["load_average_1min"]]
    loads["real_time_factor"] = [min(span), max(span)]


#: Figures printed without a target, for context.
SHOWN = ("mc_steps_per_s_default_tolerance", "map_speedup_vs_simulation", "jit_compile_s", "jit_load_warm_s",
         "sweep_points_per_s",
         "reference_real_time_factor", "reference_rhs_us", "peak_rss_mb_mc_1k", "mc_runs_per_s",
         "surrogate_in_mc", "chain_in_mc", "surrogate_within_10pct_of_mc", "chain_within_10pct_of_mc",
         "surrogate_fine_within_10pct_of_mc")


def summary_lines(report: dict) -> list[str]:
    """One line per figure: its value, target, whether it is met (MISSED when not) and the load
    average [before, after] it was measured at."""
    loads = report.get("load_average_1min", {})
    lines = [f"{'figure':34s} {'measured':>12s}  {'target':12s} {'':12s} load before-after"]
    for key in (*TARGETS, *(k for k in SHOWN if k not in TARGETS)):
        value = report.get(key)
        target = f"{TARGETS[key][0]} {TARGETS[key][1]:g}" if key in TARGETS else ""
        met = report.get("targets_met", {}).get(key)
        mark = "not measured" if value is None else ("" if met is None else ("ok" if met else "MISSED"))
        load = loads.get(key)
        shown = "-" if value is None else f"{value:.5g}" if isinstance(value, float) else str(value)
        lines.append(f"{key:34s} {shown:>12s}  {target:12s} {mark:12s} {'-'.join(map(str, load)) if load else ''}")
    if report.get("real_time_factor_runs"):
        lines.append("real_time_factor in each run: " + ", ".join(
            f"{r['real_time_factor']:g} (load {'-'.join(map(str, r['load_average_1min']))})"
            for r in report["real_time_factor_runs"]))
    if report.get("optimize_front_runs_s"):
        lines.append("optimize_front_s in each run: " + ", ".join(f"{s:g}" for s in report["optimize_front_runs_s"]))
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m arcstudy.bench", description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="reports/bench.json", help="where to write the JSON")
    parser.add_argument("--quick", action="store_true", help="smaller sweeps and fewer repeats (a smoke run)")
    parser.add_argument("--only", choices=tuple(GROUPS),
                        help="measure only this group of figures and update them in the existing output, "
                             "which then lists the partial run (date, load, commit) under 'partial_runs'; "
                             f"{' and '.join(ON_REQUEST)} run{'s' if len(ON_REQUEST) == 1 else ''} only this way "
                             "(minutes)")
    args = parser.parse_args(argv)
    started = time.perf_counter()
    tmp = Path(tempfile.mkdtemp(prefix="arcstudy-bench-"))
    try:
        if args.only:
            path = Path(args.output)
            report = json.loads(path.read_text(encoding="utf-8")) if path.exists() else {}
            loads = report.setdefault("load_average_1min", {})
            if not isinstance(loads, dict):  # a bench.json from before the loads were kept per figure
                loads = report["load_average_1min"] = {}
            run = {"group": args.only, **machine_info(), "quick": args.quick}
            if args.only == "simulation":
                report.pop("real_time_factor_runs", None)
            figures = _measure(report, loads, GROUPS[args.only], tmp, args.quick)
            if args.only == "simulation":
                for _ in range(2):
                    _record_real_time_factor(report, loads)
            run["figures"] = sorted(figures)
            run["wall_s"] = round(time.perf_counter() - started, 1)
            report.setdefault("partial_runs", []).append(run)
        else:
            machine = machine_info()
            report = {"machine": machine, "date": machine["date"], "commit": commit_of(machine), "quick": args.quick,
                      "load_average_1min": {}}
            loads = report["load_average_1min"]
            for name in ("startup", "cold_start", "simulation", "sweeps", "scale", "optimize", "mfpt_eval",
                         "optimize_front", "surrogate_accuracy"):
                group = (lambda tmp, quick: sweep_figures(tmp, quick)) if name == "sweeps" else GROUPS[name]
                _measure(report, loads, group, tmp, args.quick)
                if name in ("sweeps", "optimize"):  # the 2nd and 3rd real-time factor, minutes apart
                    _record_real_time_factor(report, loads)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    report["targets"] = {k: f"{op} {bound:g}" for k, (op, bound) in TARGETS.items()}
    report["targets_met"] = check_targets(report)
    if not args.only:
        report["bench_wall_s"] = round(time.perf_counter() - started, 1)
    write_json(Path(args.output), report)
    print("\n".join(summary_lines(report)))
    print(f"wrote {args.output} ({round(time.perf_counter() - started, 1)} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
