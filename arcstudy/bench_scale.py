"""Benchmark figures of studies at scale (issue 13): the sweep layer's cost on simulations, the
memory of a large Monte Carlo sweep, resume overhead, Monte Carlo throughput.

Called by ``python -m arcstudy.bench`` (``make bench``); every figure is measured through the
library runner (``run_sweep``) exactly as ``arcstudy sweep`` runs a config.

- ``sweep_simulation_efficiency``: steps per second of a ``simulation`` sweep (1 worker, no
  trajectory recording) over those of the same points' study function called without the sweep
  (design, calibration and simulation, D380; target >= 0.85).
- ``peak_rss_mb_mc_1k`` / ``peak_rss_mb_mc_10k``: peak resident memory of a child process running
  a ``terrain`` Monte Carlo sweep of 10^3 / 10^4 short walks, as the child reads it of itself
  (target <= 400 MB, flat in the runs).
- ``resume_overhead``: wall time of resuming a >= 20 s sweep interrupted (SIGINT) half-way, over
  the clean run's time for the points that were left (target <= 1.2), with
  ``resume_fixed_cost_s``, the resume's time beyond its share of the work.
- ``mc_runs_per_s``: Monte Carlo walks of 100 steps per second on one worker.
- ``mc_steps_per_s``: simulated steps per second of the terrain Monte Carlo in one process, at the
  Monte Carlo tolerance (``mc_steps_per_s_default_tolerance``: at the study's default), target
  >= 10 000 per core.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

#: The Monte Carlo tolerance of the large terrain configs (docs/decisions/D231).
MC_RTOL = 1e-4
#: The simulation sweep of the efficiency and resume figures: the paper's calibrated gaits.
SIM_RADII = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7)


def _simulation_config(name: str, steps: int, radii=SIM_RADII):
    from .sweep.config import parse_config

    return parse_config({"name": name, "study": "simulation",
                         "simulation": {"steps": steps, "sample_rate": 0.0},
                         "sweep": {"radius": list(radii)}})


def _rows(table) -> int:
    """Rows of a study's table: a list of rows, or columns (``step`` one per row)."""
    return len(table) if isinstance(table, list) else len(table["step"])


def sweep_simulation_efficiency(tmp: Path, quick: bool) -> dict:
    """Steps/s of a simulation sweep (1 worker, no recording) over those of the same points' work
    without the sweep layer (D380): each point's study function called directly, which designs and
    calibrates its gait (``prepare``) and simulates it, as the sweep's point does. What is left is the
    runner's own cost: checking the rows, the part files, the final table, the manifest.

    Also reported: the simulator alone (the designed gait's run, without its design) and the
    design's share of the bare work, and the former measure (sweep against the simulator alone),
    which counted the per-point design, physics the sweep cannot skip, as the sweep's overhead."""
    from .model.paper import PAPER_XI_C
    from .sim.hybrid import Simulator, cycle_start_state
    from .studies.common import prepare
    from .sweep.config import expand
    from .sweep.runner import run_sweep

    steps = 20 if quick else 100
    config = _simulation_config("bench-sim-eff", steps)
    run_sweep(config, tmp / "eff-warm", progress=False, force=True)  # kernels loaded, caches warm
    points = expand(config)
    repeats = 1 if quick else 3  # the best of each: the host is shared, its load drifts
    sweep_time, bare_time = math.inf, math.inf
    for _ in range(repeats):
        result = run_sweep(config, tmp / "eff", progress=False, force=True)
        sweep_time = min(sweep_time, result.wall_time)
        start = time.perf_counter()
        bare_steps = sum(_rows(config.spec.run(point.robot, point.gait, config.options)["simulation"])
                         for point in points)
        bare_time = min(bare_time, time.perf_counter() - start)
    sweep_steps = int(len(result.read_table()))

    design_time, sim_time, sim_steps = 0.0, 0.0, 0
    for point in points:
        began = time.perf_counter()
        g = prepare(point.robot, point.gait, PAPER_XI_C)
        design_time += time.perf_counter() - began
        sim = Simulator(g.biped, g.path, engine="fast", sample_rate=0.0)
        q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
        began = time.perf_counter()
        sim_steps += len(sim.run(q0, dq0, steps, record=False).steps)
        sim_time += time.perf_counter() - began
    efficiency = (sweep_steps / sweep_time) / (bare_steps / bare_time)
    return {"sweep_simulation_efficiency": round(efficiency, 3),
            "sweep_simulation_details": {
                "points": result.points, "steps": sweep_steps, "sweep_s": round(sweep_time, 3),
                "bare_points_s": round(bare_time, 3), "bare_steps": bare_steps,
                "simulator_alone_s": round(sim_time, 3), "design_s": round(design_time, 3),
                "vs_simulator_alone": round((sweep_steps / sweep_time) / (sim_steps / sim_time), 3),
                "repeats": repeats,
                "note": "best of `repeats` each; efficiency: the sweep's steps/s over those of its points' study function called "
                        "directly (design, calibration and simulation: the same work without the runner, "
                        "D380); vs_simulator_alone: over the designed gaits' runs alone (the measure before "
                        "D380, the design counted as the sweep's overhead); design_s: prepare() of the "
                        "points, outside the simulator's time"}}


_MC_CHILD = """
import sys
from arcstudy.sweep.config import parse_config
from arcstudy.sweep.runner import run_sweep
runs, steps, out = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
config = parse_config({"name": "bench-mc", "study": "terrain",
                       "terrain": {"height_std": 0.008, "runs": runs, "max_steps": steps,
                                   "markov": False, "seed": 1},
                       "sweep": {"radius": [0.5]}})
from arcstudy.bench_scale import own_peak_mb
result = run_sweep(config, out, progress=False, force=True)
print(result.wall_time, own_peak_mb())
"""


def own_peak_mb() -> float:
    """This process's own peak resident memory [MB]: the high-water mark of its address space
    (``VmHWM``, Linux), else ``getrusage``'s figure for it."""
    try:
        with open("/proc/self/status") as fh:
            return next(int(line.split()[1]) for line in fh if line.startswith("VmHWM:")) / 1024.0
    except (OSError, StopIteration):
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _child_peak_rss_mb(args: list[str]) -> tuple[float, float]:
    """(peak RSS [MB], wall time [s]) of ``python -c _MC_CHILD args`` in its own process.

    The peak is the one the child reads of itself at its end (``VmHWM``, the high-water mark of its
    own address space), not ``wait4``'s ``ru_maxrss``: on Linux that one counts the parent's
    resident memory at the spawn too (the child starts as a copy of it, and exec keeps the larger
    figure), so it measured the bench process, ~650 MB after compiling the kernels in it, instead of
    the Monte Carlo (docs/decisions/D320)."""
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [root, env.get("PYTHONPATH")]))
    child = subprocess.Popen([sys.executable, "-c", _MC_CHILD, *args], env=env,
                             stdout=subprocess.PIPE, text=True)
    out, _ = child.communicate()
    if child.returncode != 0:
        raise RuntimeError(f"Monte Carlo bench child failed with exit status {child.returncode}")
    wall, peak = out.strip().splitlines()[-1].split()
    return float(peak), float(wall)


def monte_carlo_figures(tmp: Path, quick: bool) -> dict:
    """Peak RSS of Monte Carlo sweeps of 10^3 and 10^4 short walks, and walks of 100 steps per s."""
    short = 2
    rss_1k, t_1k = _child_peak_rss_mb(["1000", str(short), str(tmp / "mc1k")])
    figures = {"peak_rss_mb_mc_1k": round(rss_1k, 1)}
    if not quick:
        rss_10k, t_10k = _child_peak_rss_mb(["10000", str(short), str(tmp / "mc10k")])
        figures["peak_rss_mb_mc_10k"] = round(rss_10k, 1)
    runs = 10 if quick else 40
    _, t_100 = _child_peak_rss_mb([str(runs), "100", str(tmp / "mc100")])
    figures["mc_runs_per_s"] = round(runs / t_100, 2)
    figures["monte_carlo_details"] = {"short_walk_steps": short, "mc_1k_s": round(t_1k, 2),
                                      **({"mc_10k_s": round(t_10k, 2)} if not quick else {}),
                                      "walks_of_100_steps": runs, "walks_of_100_steps_s": round(t_100, 2),
                                      "note": "height_std 0.008 m at R = 0.5 m, no Markov chain; the "
                                              "sweep's time includes loading the kernels (~1 s); the peak is "
                                              "the child's own (VmHWM at its end), not wait4's ru_maxrss, which "
                                              "counts the bench process's memory at the spawn (D320)"}
    return figures


#: The resume figure's sweep (issue 26): 160 simulations of 100 steps, trajectories recorded (the
#: study's default), ~23 s on an idle 2-core machine with 2 workers. ``quick``: 40 radii.
RESUME_CONFIG = """name: bench-resume
study: simulation
gait: {step_angle: 0.24, torso_angle: -0.018}
simulation: {steps: 100, xi_scale: 1.05}
sweep:
  radius: {start: 0.0, stop: 0.75, num: NUM}
"""


def _cli_sweep(config: Path, out: Path, interrupt_at: int | None = None) -> tuple[float, int, str, float]:
    """(wall time [s], exit status, stderr, CPU time [s]) of ``arcstudy sweep CONFIG --out OUT -j2 -q``
    in a child process, as a user runs it; with ``interrupt_at``, SIGINT to its process group
    (Ctrl-C at a terminal) once that many points are saved. The CPU time is the child's and its
    workers' (user + system), a figure that a loaded machine disturbs less than the wall time."""
    import json

    env = dict(os.environ)
    root = str(Path(__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [root, env.get("PYTHONPATH")]))
    command = [sys.executable, "-m", "arcstudy.cli", "sweep", str(config), "--out", str(out), "-j2", "-q"]
    parts = out / config.stem / ".parts"

    def saved() -> int:
        count = 0
        for index in parts.glob("part-*.json") if parts.exists() else []:
            try:
                count += len(json.loads(index.read_text())["points"])
            except (OSError, ValueError, KeyError):
                pass
        return count

    start = time.perf_counter()
    child = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                             start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    if interrupt_at is not None:
        while child.poll() is None and saved() < interrupt_at:
            time.sleep(0.05)
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGINT)
    stderr = child.stderr.read()
    _, status, usage = os.wait4(child.pid, 0)
    child.returncode = os.waitstatus_to_exitcode(status)
    return time.perf_counter() - start, child.returncode, stderr, usage.ru_utime + usage.ru_stime


def resume_overhead(tmp: Path, quick: bool) -> dict:
    """Resume time of a sweep interrupted half-way, over the clean time of the points left
    (issue 26): ``arcstudy sweep`` as a user runs it (a fresh process each time, 2 workers), a
    clean run of >= 20 s, then a run that gets Ctrl-C once half its points are saved, and the
    resume. ``resume_overhead`` = resume s / (clean s x fraction of points left);
    ``resume_fixed_cost_s`` = resume s - clean s x fraction left, what a resume costs beyond its
    share of the work."""
    num = 40 if quick else 160
    load_before = os.getloadavg()
    config = tmp / "bench-resume.yaml"
    config.write_text(RESUME_CONFIG.replace("NUM", str(num)))
    clean_s, status, stderr, clean_cpu = _cli_sweep(config, tmp / "resume-clean")
    if status != 0:
        return {"resume_details": {"note": f"the clean run failed (exit {status}): {stderr.strip()[-300:]}"}}
    for attempt in range(3):  # a SIGINT that lands after the end is retried
        folder = tmp / f"resume-{attempt}"
        _, status, _, _ = _cli_sweep(config, folder, interrupt_at=num // 2)
        if status != 130:
            continue
        resume_s, status, stderr, resume_cpu = _cli_sweep(config, folder)
        if status != 0:
            return {"resume_details": {"note": f"the resume failed (exit {status}): {stderr.strip()[-300:]}"}}
        import json

        manifest = json.loads((folder / "bench-resume" / "manifest.json").read_text())
        left = manifest["computed"] / manifest["points"]
        return {"resume_overhead": round(resume_s / (clean_s * left), 3),
                "resume_fixed_cost_s": round(resume_s - clean_s * left, 2),
                "resume_details": {"points": manifest["points"], "left_after_interrupt": manifest["computed"],
                                   "clean_s": round(clean_s, 2), "resume_s": round(resume_s, 2),
                                   "clean_cpu_s": round(clean_cpu, 2), "resume_cpu_s": round(resume_cpu, 2),
                                   "cpu_overhead": round(resume_cpu / (clean_cpu * left), 3),
                                   "cpu_fixed_cost_s": round(resume_cpu - clean_cpu * left, 2),
                                   # the wall-time figures need an idle host: the load beside them
                                   "load_average_1min": [round(load_before[0], 2), round(os.getloadavg()[0], 2)],
                                   "note": "arcstudy sweep in a fresh process, 2 workers, trajectories recorded; "
                                           "wall times include start-up"}}
    return {"resume_details": {"note": "no interruption landed before the sweep finished"}}


#: The terrain Monte Carlo of ``mc_steps_per_s``: R = 0.5, roughness, walks, steps per walk. The
#: roughness keeps most walks walking (D360): the figure is a cost per simulated step, and at 1 cm,
#: where nearly every walk now lifts off within ~7 steps (D330), it measured the cost per walk.
MC_RADIUS, MC_STD, MC_WALKS, MC_STEPS = 0.5, 0.002, 200, 100
#: Runs of those walks timed; the figures are the fastest (this shared host's speed drifts by tens of
#: per cent from one run to the next: 6400-9300 steps/s in three runs in a row at load 3).
MC_REPEATS = 3


def monte_carlo_steps(quick: bool) -> dict:
    """Steps per second of the terrain study's Monte Carlo on one core (``terrain.monte_carlo``:
    walks from the cycle, one compiled call each) at the Monte Carlo tolerance of the large
    configs (``MC_RTOL``) and at the study's default tolerance, wall and CPU time."""
    from .model.params import GaitParams, RobotParams
    from .sim.hybrid import cycle_start_state
    from .studies.terrain import point as terrain
    from .studies.step_height.point import prepare_cycle
    from .studies.terrain.options import TerrainOptions

    walks = 50 if quick else MC_WALKS
    figures, details = {}, {"radius": MC_RADIUS, "height_std": MC_STD, "walks": walks, "max_steps": MC_STEPS}
    for name, mc_rtol in (("", MC_RTOL), ("_default_tolerance", None)):
        options = TerrainOptions(height_std=MC_STD, runs=walks, max_steps=MC_STEPS, markov=False, seed=1,
                                 mc_rtol=mc_rtol)
        g, _ = prepare_cycle(RobotParams(radius=MC_RADIUS), GaitParams(), options)
        q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
        walker = terrain.walk_simulator(g, options)
        key = terrain.point_key(g.robot, g.gait)
        terrain.monte_carlo(walker, q0, dq0, options.model_copy(update={"runs": 2}), key, 0, MC_STD)  # warm
        wall = cpu = float("inf")
        for _ in range(1 if quick else MC_REPEATS):  # the best of a few, as the bench's other timings
            started, cpu_started = time.perf_counter(), time.process_time()
            steps, failures = terrain.monte_carlo(walker, q0, dq0, options, key, 0, MC_STD)
            wall = min(wall, time.perf_counter() - started)
            cpu = min(cpu, time.process_time() - cpu_started)
        simulated = int(steps.sum()) + sum(f != "ok" for f in failures)  # the falling step is simulated too
        figures[f"mc_steps_per_s{name}"] = round(simulated / wall, 1)
        details[f"rtol{name}"] = walker.rtol
        details[f"steps{name}"] = simulated
        details[f"falls{name}"] = sum(f != "ok" for f in failures)
        details[f"steps_per_cpu_s{name}"] = round(simulated / cpu, 1)
    details["repeats"] = 1 if quick else MC_REPEATS
    details["note"] = ("one process, the fastest of `repeats` runs of terrain.monte_carlo (the study's Monte Carlo "
                       "loop: heights drawn per walk in blocks of 512, one run_steps call per walk, no step "
                       "records); steps include each walk's "
                       "falling step; steps_per_cpu_s is the same over the process's CPU time (a loaded host's "
                       "wall time measures the other processes)")
    return {**figures, "mc_steps_details": details}


#: Targets of issue 13's figures (merged into the bench's TARGETS).
SCALE_TARGETS = {
    "sweep_simulation_efficiency": (">=", 0.85),
    "peak_rss_mb_mc_10k": ("<=", 400.0),
    "resume_overhead": ("<=", 1.2),
}


def scale_figures(tmp: Path, quick: bool) -> dict:
    """Every figure of this module."""
    figures = {}
    figures.update(sweep_simulation_efficiency(tmp, quick))
    figures.update(resume_overhead(tmp, quick))
    figures.update(monte_carlo_figures(tmp, quick))
    figures.update(monte_carlo_steps(quick))
    return figures
