"""Benchmarks: ``python -m arcstudy.bench`` (``make bench``) writes ``reports/bench.json``.

Everything is measured in one run on this machine (a few minutes): the compiled simulator and, for
the record, the reference scipy one; the analytic map's stability point; sweeps through the library
runner (``run_sweep``) with 1 and 2 workers and on a grid 4x larger; the symbolic derivation and
the warm import, and numba's compile and cache-load times, each in a fresh subprocess with its own
cache directory. Timings are the best of a few repeats (the machine is shared), except sweeps and
subprocesses, which run once. Speed is measured here, never asserted by tests.

Example
-------
    .venv/bin/python -m arcstudy.bench                 # -> reports/bench.json
    .venv/bin/python -m arcstudy.bench -o /tmp/b.json --quick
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
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path

import numpy as np

from arcstudy.bench_scale import SCALE_TARGETS, scale_figures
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
        "load_average_1min": round(os.getloadavg()[0], 2),
        **versions,
    }


def startup_figures(tmp: Path) -> dict:
    """Derivation (cold cache), warm import, numba compile (cold) and cache load (warm), each in a
    fresh subprocess with a cache directory of its own."""
    cold = tmp / "cache-cold"
    cold.mkdir()
    derive = "from arcstudy.model.codegen import load_generated; load_generated()"
    derivation_cold, _ = _subprocess_seconds(derive, cold)
    warm_import, _ = _subprocess_seconds("import arcstudy.model.biped; " + derive, cold)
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


def simulation_figures(quick: bool) -> dict:
    """RHS cost and real-time factor of both simulators on the cyclic gait at R = 0.5."""
    from .analysis.calibration import calibrate_torso_angle
    from .model.params import GaitParams, RobotParams
    from .sim.compile import warm_up
    from .sim.hybrid import Simulator, cycle_start_state
    from .studies.common import prepare
    from .studies.stability import run_point
    from .sweep.options import SimulationOptions

    jit_in_process = warm_up()
    robot = RobotParams(radius=RADIUS)
    gait = GaitParams()
    gait = gait.replace(torso_angle=calibrate_torso_angle(robot, gait, XI_CYCLE))
    g = prepare(robot, gait)
    study = SimulationOptions()  # the simulation study's settings: tolerances and sample rate
    settings = {"rtol": study.rtol, "atol": study.atol, "sample_rate": study.sample_rate}
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    x0 = np.concatenate([q0, dq0])

    fast = Simulator(g.biped, g.path, engine="fast", **settings)
    ref = Simulator(g.biped, g.path, engine="reference", **settings)
    repeats = 20_000 if quick else 200_000
    fast.integrator.repeat_closed_loop(x0, 10)
    rhs_s = _best(lambda: fast.integrator.repeat_closed_loop(x0, repeats), 5) / repeats
    rhs_py = _best(lambda: [fast.rhs(0.0, x0) for _ in range(2000)], 3) / 2000
    ref_rhs = _best(lambda: [ref.rhs(0.0, x0) for _ in range(200)], 3) / 200

    steps = 20
    fast_runs = []
    for record in (True, False):
        result = {}

        def run(record=record, result=result):
            fast.nfev = 0
            result["r"] = fast.run(q0, dq0, steps, record=record)
        # a run is ~12 ms: the best of 15 spread over ~0.2 s, because this shared host's speed
        # drifts by tens of per cent from one second to the next (rhs_us 0.18-0.25 between runs)
        wall = _best(run, 15)
        res = result["r"]
        simulated = sum(s.duration for s in res.steps)
        fast_runs.append((wall, simulated, res))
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
    from .studies.stability_batch import stability_batch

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
    (``python_loop=True``: the same kernels one step at a time, bitwise the same run), timing each
    kernel call: ``integration_kernel``, ``statistics_kernel``, ``impact_kernel``;
    ``python_loop_total`` is that run's own total (what the compiled loop saves)."""
    from .sim.hybrid import Simulator

    py = Simulator(sim.biped, sim.path, engine="fast", rtol=sim.rtol, atol=sim.atol,
                   sample_rate=sim.sample_rate, python_loop=True)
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

    def best_total(simulator):
        best = None
        for _ in range(5):
            for name in spent:
                spent[name] = 0.0
            start = time.process_time()
            simulator.run(q0, dq0, steps, record=True)
            total = time.process_time() - start
            if best is None or total < best[0]:
                best = (total, dict(spent))
        return best
    try:
        compiled_total, compiled_parts = best_total(sim)
    finally:
        sim.integrator.run_steps = original
    python_total, parts = best_total(py)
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
    R = 0.5, sigma = 1 cm, best of several calls [ms]."""
    from .analysis.mfpt_surrogate import surrogate_mfpt
    from .model.params import GaitParams, RobotParams
    from .studies.common import prepare

    g = prepare(RobotParams(radius=RADIUS), GaitParams(), calibrate_xi=16.27)
    seconds = _best(lambda: surrogate_mfpt(g.biped, g.path, g.map.xi_c, 0.01), 3 if quick else 20)
    return {"mfpt_eval_ms": round(seconds * 1e3, 3)}


def optimize_front_figures(quick: bool) -> dict:
    """A 6-point front of cost against MFPT at one radius (issue 20): the paper's robot, R = 0.5,
    mu = 0.6, sigma = 1 cm, the study's defaults, Monte Carlo checks included, one core [s]."""
    from .model.params import GaitParams, RobotParams
    from .studies import optimize as study
    from .sweep.options import OptimizeOptions, RequireOptions

    required = (10.0, 100.0) if quick else (10.0, 30.0, 100.0, 300.0, 1000.0, 3000.0)
    options = OptimizeOptions(starts=1, steps=3, require=RequireOptions(mfpt=required, height_std=0.01))
    start = time.perf_counter()
    rows = study.run_point(RobotParams(radius=RADIUS), GaitParams(), options)["optimize_front"]
    return {"optimize_front_s": round(time.perf_counter() - start, 2), "optimize_front_points": len(rows),
            "optimize_front_ok": sum(r["status"] == "ok" for r in rows)}


TARGETS["mfpt_eval_ms"] = ("<=", 20.0)       # issue 23
TARGETS["optimize_front_s"] = ("<=", 60.0)   # issue 23, a 6-point front at one radius
TARGETS.update(SCALE_TARGETS)


def check_targets(report: dict) -> dict:
    met = {}
    for key, (op, bound) in TARGETS.items():
        value = report.get(key)
        met[key] = None if value is None else bool(value >= bound if op == ">=" else value <= bound)
    return met


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m arcstudy.bench", description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="reports/bench.json", help="where to write the JSON")
    parser.add_argument("--quick", action="store_true", help="smaller sweeps and fewer repeats (a smoke run)")
    parser.add_argument("--only", choices=("sweeps",),
                        help="measure only this group of figures and update them in the existing output, "
                             "which then lists the partial run (date, load) under 'partial_runs'")
    args = parser.parse_args(argv)
    started = time.perf_counter()
    tmp = Path(tempfile.mkdtemp(prefix="arcstudy-bench-"))
    if args.only:
        report = json.loads(Path(args.output).read_text(encoding="utf-8"))
        run = {"group": args.only, **machine_info(), "quick": args.quick}
        try:
            figures = sweep_figures(tmp, args.quick)
            batch_s, batch_points = _stability_batch_seconds(args.quick)  # the same map, outside the runner
            figures.update(stability_point_ms_batched=round(batch_s / batch_points * 1e3, 4),
                           stability_batch_points=batch_points)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        report.update(figures)
        run["figures"] = sorted(figures)
        run["wall_s"] = round(time.perf_counter() - started, 1)
        report.setdefault("partial_runs", []).append(run)
    else:
        report = {"machine": machine_info(), "quick": args.quick}
        try:
            report.update(startup_figures(tmp))
            report.update(simulation_figures(args.quick))
            report.update(sweep_figures(tmp, args.quick))
            report.update(scale_figures(tmp, args.quick))
            report.update(optimize_figures(args.quick))
            report.update(mfpt_eval_figures(args.quick))
            report.update(optimize_front_figures(args.quick))
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    report["targets"] = {k: f"{op} {bound:g}" for k, (op, bound) in TARGETS.items()}
    report["targets_met"] = check_targets(report)
    if not args.only:
        report["bench_wall_s"] = round(time.perf_counter() - started, 1)
    write_json(Path(args.output), report)
    for key in ("real_time_factor", "peer_ratio_simulation", "rhs_us", "stability_point_ms",
                "stability_point_ms_batched", "stability_point_ms_sweep_batched", "map_speedup_vs_simulation",
                "parallel_efficiency_2_workers", "derivation_cold_s", "import_warm_s",
                "jit_compile_s", "jit_load_warm_s", "sweep_points_per_s", "grid_4x_time_ratio",
                "reference_real_time_factor", "reference_rhs_us", *SCALE_TARGETS,
                "peak_rss_mb_mc_1k", "mc_runs_per_s", "mfpt_eval_ms", "optimize_front_s"):
        met = report["targets_met"].get(key)
        mark = "" if met is None else ("  ok" if met else "  MISSED")
        print(f"{key:32s} {report.get(key)}{mark}")
    print(f"wrote {args.output} ({round(time.perf_counter() - started, 1)} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
