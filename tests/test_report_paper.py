"""Figs 3-7 and 10-12, Tables 1-2 and the claims table over synthetic result directories, and the
pure geometry behind them (stick diagrams, the simple model of Fig. 5 right).

The synthetic tables have the studies' formats and plausible shapes, not the model's numbers:

* the gait runs th3 from +0.12 to -0.12 rad linearly in time, with h1 = -2 th3 (both feet down at
  both ends), torso -0.018 rad and the paper's leg-length bumps (+0.01 m stance, -0.02 m swing);
* the per-step map is ``xi_{k+1} = d2 xi_k + V`` with ``d2 = 0.9 + 0.125 R`` (= 1 at R = 0.8 m) and
  ``V = 16.27 (1 - d2)``, so every cycle has xi_c = 16.27 (R = 1.3: unstable, V < 0);
* basin width, energy and torso angles are simple functions of R chosen to make a claim true or false.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from arcstudy.analysis.simple_model import hip_velocity_direction, simple_model_step
from arcstudy.control.reference import configuration
from arcstudy.model.drawing import foot_half_angle, stick_segments
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.report import build_report, figures_for
from arcstudy.report.claims import NOT_MEASURED, claims_table
from arcstudy.report.figures.calibration import PAPER_TABLE2
from arcstudy.report.findings import ratio_word, step_ratio
from arcstudy.report.plotting import figure_style
from arcstudy.report.figures import paper_specs

from conftest import write_sweep_table
from test_report import stability_table

LEG = 0.8
XI_C = 16.27
STEP = 0.24
ROBOT_CONFIG = {"radius": 0.5, "leg_length": LEG, "gravity": 9.81,
                "torso": {"mass": 15.0, "inertia": 0.3, "com": 0.1},
                "thigh": {"mass": 1.0, "inertia": 0.01, "com": 0.2},
                "shank": {"mass": 1.0, "inertia": 0.05, "com": 0.4}}


def _ok(frame: pd.DataFrame, point=None) -> pd.DataFrame:
    frame = frame.copy()
    if point is not None:
        frame.insert(0, "point", point)
    frame["status"], frame["error"] = "ok", ""
    return frame


def d2_of(r):
    return 0.9 + 0.125 * r


# --------------------------------------------------------------------------------------------------
# synthetic simulation: trajectory + per-step table

def simulated_run(point: int, r: float, steps: int, xi0: float, samples: int = 25, status: str = "ok"):
    robot = RobotParams(radius=r)
    d2, v = d2_of(r), XI_C * (1 - d2_of(r))
    xi, rows, traj = xi0, [], []
    t0, x_origin = 0.0, 0.0
    for k in range(steps):
        xi_prev = xi
        xi = d2 * xi + v
        dth3 = -np.sqrt(2 * xi) / 12.0
        duration = STEP / -dth3
        th3 = np.linspace(STEP / 2, -STEP / 2, samples)
        t = t0 + (th3[0] - th3) / -dth3
        bump = 1 - (th3 / (STEP / 2)) ** 2
        h = np.array([-2 * th3, np.full_like(th3, -0.018), LEG + 0.01 * bump, LEG - 0.02 * bump])
        q = configuration(h, th3)
        for j in range(samples):
            seg = stick_segments(robot, q[:, j], x_origin)
            traj.append({
                "point": point, "radius": r, "t": t[j], "step": k,
                **{f"q_{n}": q[i, j] for i, n in enumerate(("l1", "l2", "th1", "th2", "th3"))},
                "dq_l1": 0.0, "dq_l2": 0.0, "dq_th1": 2 * dth3, "dq_th2": -0.0 * dth3, "dq_th3": dth3,
                "max_torque_knee1": 0.0, "max_torque_knee2": 0.0, "max_torque_hip1": 0.0, "max_torque_hip2": 0.0,
                "com_x": seg["hip"][0], "com_y": seg["hip"][1] - 0.05, "contact_x": seg["contact"][0],
                "reaction_x": 0.0, "reaction_y": 190.0,
                "swing_height": seg["legs"][1]["lowest"][1],
                "err_h1": 1e-7 * np.sin(j), "err_h2": 2e-7, "err_h3": -3e-8, "err_h4": 1e-8,
                "x_origin": x_origin,
            })
        last = stick_segments(robot, q[:, -1], x_origin)
        rows.append({
            "point": point, "radius": r, "step_angle": STEP, "torso_angle": -0.018, "step": k,
            "t_start": t0, "duration": duration, "xi_start": xi0, "xi_sim": xi,
            "xi_map": d2 * xi_prev + v + 1e-9, "xi_c": XI_C if r < 0.8 or r > 0.8 else np.nan,
            "th3_pre": -STEP / 2, "dth3_pre": dth3, "tracking_error": 3e-7, "min_normal_force": 150.0,
            "max_friction_ratio": 0.3, "impact_case": "both_feet", "x_origin": x_origin,
            "step_status": "ok", "reason": "",
        })
        t0 += duration
        x_origin = last["legs"][1]["lowest"][0] + r * STEP / 2
    sim, traj = pd.DataFrame(rows), pd.DataFrame(traj)
    for frame in (sim, traj):
        frame["status"], frame["error"] = status, "" if status == "ok" else "swing foot scuffed"
    return sim, traj


def simulation_tables(radii, steps, xi0=14.0, samples=25):
    sims, trajs = [], []
    for point, r in enumerate(radii):
        status = "lifts_off" if r > 1.0 else "ok"
        s, t = simulated_run(point, r, steps, xi0, samples, status=status)
        sims.append(s)
        trajs.append(t)
    return {"simulation": pd.concat(sims, ignore_index=True), "trajectory": pd.concat(trajs, ignore_index=True)}


# --------------------------------------------------------------------------------------------------
# the other studies

RADII = np.round(np.linspace(0.0, 1.0, 11), 10)


def com_tables(downward=True):
    path, com = [], []
    for point, r in enumerate(RADII):
        th3 = np.linspace(STEP / 2, -STEP / 2, 31)
        x = -r * th3 - (LEG - r) * np.sin(th3) + 0.02 * th3
        y = 0.7 + 0.01 * (1 - (th3 / 0.12) ** 2) * (1 - 0.6 * r)
        path.append(pd.DataFrame({"point": point, "radius": r, "th3": th3, "x_G": x, "y_G": y}))
        vy_pre = -0.05 * (1.1 - r) if downward else 0.05 * (r - 0.5)
        com.append({"point": point, "radius": r, "step_angle": STEP, "vx_pre": 0.55 - 0.1 * r,
                    "vy_pre": vy_pre, "vx_post": 0.5 - 0.1 * r, "vy_post": 0.03 + 0.02 * r})
    from arcstudy.studies.com.point import simple_model_rows

    simple = pd.DataFrame([{"point": point, **row} for point, r in enumerate(RADII)
                           for row in simple_model_rows(RobotParams(radius=r, leg_length=LEG), GaitParams(step_angle=STEP))])
    return {"com_path": _ok(pd.concat(path, ignore_index=True)), "com": _ok(pd.DataFrame(com)), "simple_model": simple}


def profile_table():
    frames = []
    for point, r in enumerate((0.0, 0.2, 0.5, 0.7, 0.8)):
        th3 = np.linspace(STEP / 2, -STEP / 2, 41)
        d_ss = 1 - 0.001 * r * (STEP / 2 - th3)
        v = 40 * (th3 - STEP / 2) ** 2 - 15 * (STEP / 2 - th3) + 1.0 * (STEP / 2 - th3)
        i_sigma = 12 + 0.3 * np.cos(th3 * 10) + 0.5 * r
        xi = XI_C + 20 * th3 ** 2 - 20 * 0.12 ** 2 if r < 0.8 else np.full_like(th3, np.nan)
        frames.append(pd.DataFrame({"point": point, "radius": r, "th3": th3, "delta_ss": d_ss, "V": v,
                                    "I_sigma": i_sigma, "xi": xi, "K1": 0.0, "K2": 0.0}))
    return {"profile": _ok(pd.concat(frames, ignore_index=True))}


def basin_tables(widening=True):
    r = RADII[RADII <= 0.8]
    xi_min = 2.0 * (1 - 0.8 * r) if widening else 2.0 * (1 + r)
    xi_max = 40 + 30 * r if widening else 40 - 30 * r
    basin = _ok(pd.DataFrame({"point": range(len(r)), "radius": r, "torso_angle": -0.018, "xi_min": xi_min,
                              "xi_max": xi_max, "xi_c": XI_C, "xi_max_reason": "lift_off"}))
    grid = []
    for i, (rr, lo, hi) in enumerate(zip(r, xi_min, xi_max)):
        for xi0 in np.geomspace(0.5, 100, 12):
            fate = "rocks_back" if xi0 < lo else "lifts_off" if xi0 > hi else "converges"
            grid.append({"point": i, "radius": rr, "xi0": xi0, "fate": fate, "map_iterations": 20, "xi_final": XI_C})
    checks = []
    for i, (rr, lo, hi) in enumerate(zip(r[::3], xi_min[::3], xi_max[::3])):
        for edge, value in (("lower", lo), ("upper", hi)):
            for side, factor in (("inside", 1.05 if edge == "lower" else 0.95), ("outside", 0.95 if edge == "lower" else 1.05)):
                checks.append({"point": i, "radius": rr, "xi0": value * factor, "edge": edge, "side": side,
                               "predicted": "completes" if side == "inside" else "fails",
                               "sim_status": "ok", "agrees": not (i == 1 and edge == "upper" and side == "outside")})
    return {"basin": basin, "basin_grid": _ok(pd.DataFrame(grid)), "basin_checks": _ok(pd.DataFrame(checks))}


def energy_table(falling=True):
    r = RADII
    work_abs = 6.0 - 4.0 * r if falling else 2.0 + 4.0 * r
    return {"energy": _ok(pd.DataFrame({
        "point": range(len(r)), "radius": r, "step_angle": STEP, "torso_angle": -0.018,
        "work_abs": work_abs, "work_net": 0.5 * work_abs - 1.0,
        "cost_of_transport": work_abs / (19 * 9.81 * 0.19), "step_length": 0.19, "duration": 0.5, "speed": 0.38}))}


def calibration_table(offset=0.001):
    r = np.array(sorted(PAPER_TABLE2))
    return {"calibration": _ok(pd.DataFrame({
        "point": range(len(r)), "radius": r, "torso_angle": [PAPER_TABLE2[k] + offset for k in r],
        "xi_c": XI_C + 1e-9, "xi_target": XI_C}))}


def floquet_table(match=True):
    rows = []
    for point, r in enumerate((0.0, 0.5, 0.7)):
        d2 = d2_of(r)
        values = [d2 if match else d2 + 0.2] + [(0.01 if match else 0.3) * (i + 1) for i in range(9)]
        for i, lam in enumerate(values):
            rows.append({"point": point, "radius": r, "step_angle": STEP, "index": i, "modulus": abs(lam),
                         "real": lam, "imag": 0.0, "is_zero_dynamics": i == 0, "delta2": d2})
    return {"floquet": _ok(pd.DataFrame(rows))}


def write_dir(root: Path, name: str, study: str, tables: dict, reproduces=()) -> Path:
    result_dir = root / name
    result_dir.mkdir(parents=True)
    for table_name, frame in tables.items():
        write_sweep_table(frame, result_dir / f"{table_name}.parquet", "abc123")
    manifest = {
        "name": name, "study": study,
        "config": {"name": name, "study": study, "robot": ROBOT_CONFIG,
                   "gait": {"step_angle": STEP, "torso_angle": -0.018}, "reproduces": list(reproduces)},
        "config_hash": "abc123", "tables": {t: f"{t}.parquet" for t in tables},
        "points": int(max(len(f) for f in tables.values())), "failed": {},
    }
    (result_dir / "manifest.json").write_text(json.dumps(manifest))
    return result_dir


def manifest_for(name: str, study: str, reproduces=()) -> dict:
    return {"name": name, "study": study,
            "config": {"robot": ROBOT_CONFIG, "gait": {"step_angle": STEP, "torso_angle": -0.018},
                       "reproduces": list(reproduces)}}


SIM_34 = dict(radii=(0.0, 0.2, 0.5, 0.7), steps=3)
SIM_11 = dict(radii=(0.0, 0.5, 0.8, 1.3), steps=30, samples=12)

CASES = {
    # name: (study, tables, figure keys, text the caption must contain)
    "fig03-04-simulation": ("simulation", lambda: simulation_tables(**SIM_34), ["fig03", "fig04"]),
    "fig11-convergence": ("simulation", lambda: simulation_tables(**SIM_11), ["fig11"]),
    "fig05-06-com": ("com", com_tables, ["fig05", "fig06"]),
    "fig07-profile": ("profile", profile_table, ["fig07"]),
    "fig10-basin": ("basin", basin_tables, ["fig10"]),
    "fig12-energy": ("energy", energy_table, ["fig12"]),
    "table02-calibration": ("calibration", calibration_table, ["table02"]),
    "table01-parameters": ("calibration", calibration_table, ["table01"]),
}


@pytest.fixture(scope="module")
def paper_report(tmp_path_factory):
    root = tmp_path_factory.mktemp("paper")
    dirs, data = [], {}
    for name, (study, make, keys) in CASES.items():
        tables = make()
        data[name] = tables
        dirs.append(write_dir(root, name, study, tables, keys))
    dirs.append(write_dir(root, "fig08-stability", "stability", {"stability": stability_table(fail=False)}, ["fig08"]))
    dirs.append(write_dir(root, "floquet-multipliers", "floquet", floquet_table()))
    html = build_report(dirs, root / "report.html").read_text(encoding="utf-8")
    return {"html": html, "data": data}


def _figure_block(html: str, title_start: str) -> str:
    start = html.index(f"<h3>{title_start}")
    end = html.find("</figure>", start)
    return html[start:end]


@pytest.mark.parametrize("name", list(CASES))
def test_directories_get_their_paper_figures(name):
    study, _, keys = CASES[name]
    assert [s.key for s in figures_for(manifest_for(name, study, keys))] == keys


@pytest.mark.slow
def test_each_new_figure_renders_one_svg_or_table_with_a_finding(paper_report):
    html = paper_report["html"]
    assert "could not be drawn" not in html and "could not be computed" not in html
    for key in ("fig03", "fig04", "fig05", "fig06", "fig07", "fig10", "fig11", "fig12", "table01", "table02"):
        (spec,) = paper_specs(key)
        block = _figure_block(html, spec.title.split(" — ")[0])
        assert block.count("<svg") == (0 if key.startswith("table") else 1), key
        if key.startswith("table"):
            assert "<table" in block, key
        assert 'class="found"' in block, key


@pytest.mark.slow
def test_fig04_caption_quotes_tracking_errors(paper_report):
    block = _figure_block(paper_report["html"], "Fig. 4")
    assert "R = 0.50 m, steps 2 and 3 of the run (counted from 1)" in block  # the table's steps 1 and 2
    assert "interlink angle 1e-07 rad" in block and "torso angle 2e-07 rad" in block


@pytest.mark.slow
def test_fig11_caption_measures_convergence_per_radius(paper_report):
    block = _figure_block(paper_report["html"], "Fig. 11")
    for r in (0.0, 0.5):
        assert f"R = {r:.2f} m: the deviation of ξ changes by a factor {d2_of(r):.4f} per step (converging" in block
    assert ("R = 1.30 m: the deviation of ξ changes by a factor 1.0625 per step (diverging; 30 steps, ended "
            "“lifts_off”, as a diverging run above the leg length does: the outcome the paper expects)") in block
    # the outcome the paper expects above the leg length is not a failed point
    assert "Failed points" not in block
    assert "R = 0.80 m: neutral (ξ stays where it starts) (30 steps)" in block
    assert "convergence slows as R grows" in block


@pytest.mark.slow
def test_fig06_fig10_fig12_table02_captions_quote_the_data(paper_report):
    html = paper_report["html"]
    assert "downward at 11 of 11 radii" in _figure_block(html, "Fig. 6")
    fig10 = _figure_block(html, "Fig. 10")
    assert "38 at R = 0.00 m" in fig10 and "it widens with R, as the paper says" in fig10
    assert "agrees with the predicted edge at 11 of 12 checks" in fig10
    fig12 = _figure_block(html, "Fig. 12")
    # 6 - 4 R [J]; 0.70 and 0.80 are equally near 0.75: the first is taken
    assert "6 J at R = 0.00 m and 3.2 J at R = 0.70 m (-47 %)" in fig12
    assert "(monotone, as the paper says)" in fig12
    assert "by at most 0.0010 rad" in _figure_block(html, "Table 2")


@pytest.mark.slow
def test_claims_section_near_the_top(paper_report):
    html = paper_report["html"]
    claims = html.index("Paper vs arcstudy</h2>")
    assert claims < html.index("<h3>Fig. 3")
    assert '<a href="#paper-vs-arcstudy">' in html


# --------------------------------------------------------------------------------------------------
# figures directly, and units on every axis

@pytest.mark.parametrize("key,study,make", [
    ("fig03", "simulation", lambda: simulation_tables(**SIM_34)),
    ("fig04", "simulation", lambda: simulation_tables(**SIM_34)),
    ("fig11", "simulation", lambda: simulation_tables(**SIM_11)),
    ("fig05", "com", com_tables), ("fig06", "com", com_tables), ("fig07", "profile", profile_table),
    ("fig10", "basin", basin_tables), ("fig12", "energy", energy_table),
])
@pytest.mark.slow
def test_new_figures_have_units_on_every_axis(key, study, make, tmp_path):
    (spec,) = paper_specs(key)
    with figure_style():
        fig = spec.draw(make(), manifest_for(key, study))
        assert isinstance(fig, Figure)
        for ax in fig.axes:
            if ax.get_label() == "<colorbar>":
                assert re.search(r"\[.+\]", ax.get_ylabel()), key
                continue
            assert re.search(r"\[.+\]", ax.get_ylabel()) or not ax.get_ylabel() and ax.get_shared_y_axes().get_siblings(ax) != [ax], (key, ax.get_title())
            assert re.search(r"\[.+\]", ax.get_xlabel()) or ax.get_shared_x_axes().get_siblings(ax) != [ax], (key, ax.get_title())
        fig.savefig(tmp_path / f"{key}.png")


def test_table01_lists_the_config_robot():
    (spec,) = paper_specs("table01")
    manifest = manifest_for("table01", "stability")
    manifest["config"]["robot"] = {**ROBOT_CONFIG, "torso": {"mass": 22.0, "inertia": 0.3, "com": 0.25}}
    frame = spec.draw({}, manifest)
    torso = frame[frame["link"] == "torso"].iloc[0]
    assert torso["mass [kg]"] == 22.0 and torso["CoM position [m]"] == 0.25
    assert "hip, up the torso" in torso["CoM measured from"]
    assert frame["link"].str.contains("leg length at impact l = 0.8 m").any()
    assert frame["link"].str.contains("gravity g = 9.81").any()
    assert "torso mass = 22 (paper 15)" in spec.caption({}, manifest)


# --------------------------------------------------------------------------------------------------
# the claims table

#: The paper figures each claims test's folder reproduces.
PAPER_KEYS = {"fig10-basin": ["fig10"], "fig12-energy": ["fig12"], "fig05-06-com": ["fig05", "fig06"],
              "table02-calibration": ["table02"], "fig08-stability": ["fig08"]}


def _claim(table: pd.DataFrame, start: str) -> pd.Series:
    rows = table[table["claim"].str.startswith(start)]
    assert len(rows) == 1, start
    return rows.iloc[0]


def test_claims_hold_on_data_made_to_agree():
    data = [(manifest_for(n, s, PAPER_KEYS.get(n, ())), t) for n, s, t in (
        ("fig10-basin", "basin", basin_tables(widening=True)),
        ("fig12-energy", "energy", energy_table(falling=True)),
        ("fig05-06-com", "com", com_tables(downward=True)),
        ("table02-calibration", "calibration", calibration_table(0.001)),
        ("floquet-x", "floquet", floquet_table(match=True)),
        ("fig08-stability", "stability", {"stability": stability_table(fail=False)}),
    )]
    table = claims_table(data)
    assert list(table.columns) == ["claim", "paper", "arcstudy", "holds"]
    assert _claim(table, "The basin")["holds"] == "yes"
    assert _claim(table, "Energy")["holds"] == "yes"
    assert _claim(table, "Pre-impact")["holds"] == "yes"
    assert _claim(table, "Table 2")["holds"] == "yes"
    assert "0.0010 rad" in _claim(table, "Table 2")["arcstudy"]
    assert _claim(table, "Zero-dynamics")["holds"] == "yes"
    assert _claim(table, "Impact ratio")["holds"] == "yes"
    assert _claim(table, "Stability edge")["holds"] == "yes"
    # synthetic stability data: V = xi_c (1 - delta2) < 0 above the edge, and unstable there
    above = _claim(table, "Above the edge")
    assert above["holds"] == "yes" and "unstable" in above["arcstudy"]
    assert _claim(table, "Convergence slows")["holds"] == "yes"
    assert _claim(table, "Simulated runs")["holds"] == NOT_MEASURED  # no fig11 directory given


def test_claims_fail_on_data_made_to_disagree():
    data = [(manifest_for(n, s, PAPER_KEYS.get(n, ())), t) for n, s, t in (
        ("fig10-basin", "basin", basin_tables(widening=False)),
        ("fig12-energy", "energy", energy_table(falling=False)),
        ("fig05-06-com", "com", com_tables(downward=False)),
        ("table02-calibration", "calibration", calibration_table(0.03)),
        ("floquet-x", "floquet", floquet_table(match=False)),
    )]
    table = claims_table(data)
    for start in ("The basin", "Energy", "Table 2", "Zero-dynamics"):
        assert _claim(table, start)["holds"] == "no", start
    assert _claim(table, "Pre-impact")["holds"] == "partly"  # downward for R < 0.5 only
    assert "downward at 5 of 11 radii" in _claim(table, "Pre-impact")["arcstudy"]


def test_claims_not_measured_without_directories():
    table = claims_table([])
    assert (table["holds"] == NOT_MEASURED).all()
    # a directory of another study measures none of the basin / energy claims
    table = claims_table([(manifest_for("fig12-energy", "energy", ["fig12"]), energy_table())])
    assert _claim(table, "The basin")["holds"] == NOT_MEASURED
    assert _claim(table, "Energy")["holds"] == "yes"


def test_simulated_convergence_claim_from_fig11_runs():
    table = claims_table([(manifest_for("fig11-convergence", "simulation", ["fig11"]), simulation_tables(**SIM_11))])
    row = _claim(table, "Simulated runs")
    assert "R = 0.80 m: neutral (ξ stays where it starts)" in row["arcstudy"]
    assert "R = 1.30 m: ×1.0625/step (diverging)" in row["arcstudy"]
    assert row["holds"] == "yes"


# --------------------------------------------------------------------------------------------------
# per-step convergence factor

def test_step_ratio_recovers_the_map_slope():
    xi = [14.0]
    for _ in range(20):
        xi.append(0.95 * xi[-1] + XI_C * 0.05)
    assert step_ratio(xi, XI_C)[0] == pytest.approx(0.95, rel=1e-9)
    assert step_ratio(xi)[0] == pytest.approx(0.95, rel=1e-9)  # successive differences, no xi_c
    assert ratio_word(0.95) == "converging" and ratio_word(1.0004) == "neutral" and ratio_word(1.06) == "diverging"
    assert np.isnan(step_ratio([5.0, 5.0, 5.0])[0])


# --------------------------------------------------------------------------------------------------
# stick-diagram geometry

DOUBLE_SUPPORT = configuration([0.24, -0.02, 0.8, 0.8], -0.12)


@pytest.mark.parametrize("radius", [0.0, 0.2, 0.5, 0.7, 1.3])
def test_leg_tips_and_feet_on_the_ground_at_double_support(radius):
    from arcstudy.model.biped import Biped

    robot = RobotParams(radius=radius)
    q = DOUBLE_SUPPORT
    seg = stick_segments(robot, q, x_origin=1.5)
    biped = Biped(robot)
    hip = biped.hip(q) + [1.5, 0.0]
    np.testing.assert_allclose(seg["hip"], hip, atol=1e-12)
    phis = (q[4], q[4] + q[3] - q[2])
    for leg, phi, length in zip(seg["legs"], phis, q[:2]):
        np.testing.assert_allclose(leg["tip"], hip + length * np.array([np.sin(phi), -np.cos(phi)]), atol=1e-12)
        np.testing.assert_allclose(leg["foot_arc"][len(leg["foot_arc"]) // 2], leg["tip"], atol=1e-12)
        assert leg["lowest"][1] == pytest.approx(0.0, abs=1e-12)
        np.testing.assert_allclose(np.linalg.norm(leg["foot_arc"] - leg["arc_centre"], axis=1), radius, atol=1e-12)
    np.testing.assert_allclose(seg["legs"][1]["lowest"], biped.swing_foot(q) + [1.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(seg["legs"][0]["lowest"], seg["contact"], atol=1e-12)
    np.testing.assert_allclose(seg["contact"], [1.5 - radius * q[4], 0.0], atol=1e-12)
    # torso drawn 0.6 m up along (-sin alpha, cos alpha)
    alpha = q[4] - q[2] + np.pi
    np.testing.assert_allclose(seg["torso_top"] - seg["hip"], 0.6 * np.array([-np.sin(alpha), np.cos(alpha)]), atol=1e-12)
    # thigh ends 2 f = 0.4 m down the leg
    assert np.linalg.norm(seg["legs"][0]["knee"] - seg["hip"]) == pytest.approx(0.4)


@pytest.mark.parametrize(("radius", "half"), [(0.0, 0.35), (0.5, 0.35), (0.7, 0.35), (1.0, 0.25), (2.5, 0.1)])
def test_foot_arc_is_at_most_half_a_metre(radius, half):
    assert foot_half_angle(radius) == pytest.approx(half)
    assert 2 * radius * foot_half_angle(radius) <= 0.5 + 1e-12


# --------------------------------------------------------------------------------------------------
# the simple model (Fig. 5 right)

@pytest.mark.parametrize("radius", [0.0, 0.3, 0.79])
def test_simple_model_below_leg_length_lands_going_down(radius):
    step = simple_model_step(radius, LEG, STEP)
    assert step.pre_vertical < 0 < step.post_vertical
    assert step.pre_impact[0] > 0 and step.post_impact[0] > 0  # walking to +x


def test_simple_model_at_leg_length_is_level():
    step = simple_model_step(LEG, LEG, STEP)
    assert step.pre_vertical == pytest.approx(0.0, abs=1e-15)
    assert step.post_vertical == pytest.approx(0.0, abs=1e-15)
    np.testing.assert_allclose(step.y, LEG)


@pytest.mark.parametrize("radius", [0.81, 1.0, 1.3])
def test_simple_model_above_leg_length_lands_going_up(radius):
    step = simple_model_step(radius, LEG, STEP)
    assert step.pre_vertical > 0 > step.post_vertical  # the paper's "flight phase" contradiction


def test_simple_model_path_and_tangent():
    step = simple_model_step(0.5, LEG, STEP, samples=2001)
    # pre-impact direction = finite-difference direction at the end of the path
    d = np.array([step.x[-1] - step.x[-2], step.y[-1] - step.y[-2]])
    np.testing.assert_allclose(step.pre_impact, d / np.linalg.norm(d), atol=1e-3)
    np.testing.assert_allclose(np.linalg.norm(hip_velocity_direction(0.5, LEG, 0.1)), 1.0)
    # hip height at the impact: R + (l - R) cos(a/2)
    assert step.y[0] == pytest.approx(0.5 + 0.3 * np.cos(STEP / 2))
