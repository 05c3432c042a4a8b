"""The report as a reader meets it: figures and phrases that say what the data say.

- The generic stability figure of a sweep over several coordinates (``configs/examples/torso-mass-and-leg-length.yaml``:
  leg length x torso mass x radius) draws one line per combination of the other coordinates against
  the radius, and its finding gives the crossing of each line, not artefacts of joining lines. The
  table is synthetic: delta2 = 1 + (R - l) / 2 crosses 1 exactly at R = l for every line, the mass
  shifts V only, so each line's crossing is known in closed form.
- A range whose ends print alike is one value; the Floquet study has a figure; the performance
  section says on which machine, when and with which code its figures were measured.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from arcstudy.report.figures.stability import stability_overview, stability_overview_finding
from arcstudy.report.findings import value_span

LEGS = (0.7, 0.8, 0.9)
MASSES = (10.0, 25.0)
RADII = np.linspace(0.0, 1.2, 25)
MANIFEST = {"name": "heavy-torso", "study": "stability",
            "config": {"robot": {"torso": {"mass": 25.0}},
                       "sweep": {"leg_length": list(LEGS), "torso.mass": list(MASSES), "radius": list(RADII)}}}


def _table() -> pd.DataFrame:
    rows = []
    for leg in LEGS:  # the sweep's order: leg length outermost, radius innermost
        for mass in MASSES:
            for radius in RADII:
                d2 = 1.0 + 0.5 * (radius - leg)
                rows.append({"point": len(rows), "leg_length": leg, "torso.mass": mass, "radius": radius,
                             "delta2": d2, "V": 0.01 * mass, "case": "stable" if d2 < 1 else "no_cycle",
                             "status": "ok"})
    return pd.DataFrame(rows)


def test_one_line_per_combination_of_the_other_coordinates_against_the_radius():
    fig = stability_overview({"stability": _table()}, MANIFEST)
    for ax in fig.axes[:2]:
        lines = [line for line in ax.get_lines() if line.get_linestyle() not in ("None", "", " ") and len(line.get_xdata()) > 2]
        assert len(lines) == len(LEGS) * len(MASSES)
        for line in lines:
            x = np.asarray(line.get_xdata(), float)
            assert len(x) == len(RADII) and np.all(np.diff(x) > 0)  # one pass along R: no zig-zag
    assert "radius" in fig.axes[0].get_xlabel()
    # colour by leg length, line style by torso mass: lines of one leg length look alike
    drawn = [line for line in fig.axes[1].get_lines() if len(line.get_xdata()) == len(RADII)
             and line.get_linestyle() not in ("None", "", " ")]
    looks = {line.get_label(): (line.get_color(), line.get_linestyle()) for line in drawn}
    for leg in LEGS:
        assert looks[f"{leg:g} m, 10 kg"][0] == looks[f"{leg:g} m, 25 kg"][0]
        assert looks[f"{leg:g} m, 10 kg"][1] != looks[f"{leg:g} m, 25 kg"][1]
    assert len({looks[f"{leg:g} m, 10 kg"][0] for leg in LEGS}) == len(LEGS)
    assert len({style for _, style in looks.values()}) == len(MASSES)
    legend = [text.get_text() for text in fig.legends[0].get_texts()]
    assert "leg length, torso mass:" in legend and "0.7 m, 10 kg" in legend and "0.9 m, 25 kg" in legend


def test_the_finding_gives_each_lines_crossing():
    found = stability_overview_finding({"stability": _table()}, MANIFEST)
    for leg in LEGS:
        for mass in MASSES:
            assert f"at R = {leg:.2f} m for leg length {leg:g} m, torso mass {mass:g} kg" in found, found
    assert "δ² crosses 1 at l =" not in found
    assert "The first crossing lies 0 mm above the leg length of its line." in found
    assert "At R = l itself δ² is 1, as the paper has it." in found  # delta2 = 1 + (R - l) / 2


def test_a_range_whose_ends_print_alike_is_one_value():
    assert value_span(16.2700001, 16.27, ".4g") == "16.27"
    assert value_span(3.449, 3.451, ".3g") == "3.45"
    assert value_span(0.18, 0.36, ".2f", "m/s") == "0.18 to 0.36 m/s"


def test_the_floquet_study_has_a_figure_and_its_finding_quotes_the_match():
    from matplotlib.figure import Figure

    from arcstudy.report.figures.floquet import floquet_finding, floquet_multipliers
    from arcstudy.report.figures import figures_for

    rows = []
    for point, (radius, d2) in enumerate(((0.0, 0.83), (0.5, 0.95))):
        values = [d2 * (1 + 1e-9)] + [1e-9 * (k + 1) for k in range(9)] if point else [d2] + [0.0] * 9
        for k, lam in enumerate(values):
            rows.append({"point": point, "radius": radius, "index": k, "modulus": abs(lam), "real": lam,
                         "imag": 0.0, "is_zero_dynamics": k == 0, "delta2": d2, "status": "ok"})
    tables = {"floquet": pd.DataFrame(rows)}
    manifest = {"name": "floquet-multipliers", "study": "floquet", "config": {"sweep": {"radius": [0.0, 0.5]}}}
    assert [spec.draw for spec in figures_for(manifest)] == [floquet_multipliers]
    fig = floquet_multipliers(tables, manifest)
    assert isinstance(fig, Figure)
    for ax in fig.axes:
        assert "[" in ax.get_xlabel() and "[" in ax.get_ylabel()
    found = floquet_finding(tables, manifest)
    assert "equals the analytic δ² (0.8300 to 0.9500) to 1e-09 relative at worst" in found, found
    assert "moduli below 9e-09" in found, found


def test_the_performance_section_names_the_machine_the_date_and_the_commit():
    from arcstudy.report.build import bench_commit, bench_machine

    machine = {"date": "2026-12-17T10:51:30+00:00", "host": "vm", "cpu_model": "AMD EPYC", "cpu_count": 2,
               "platform": "Linux-6.18-x86_64", "python": "3.11.7", "load_average_1min": 0.95,
               "git_commit": "4984759f9e78adc5fb6d08eadecd7e6e141d9644", "git_dirty": True}
    assert bench_machine(machine) == ("AMD EPYC (host vm), 2 cores, Linux-6.18-x86_64, Python 3.11.7, "
                                      "load average 0.95 when it started")
    assert bench_commit(machine) == "commit 4984759f9e78 with uncommitted changes"
    older = {"date": "2026-12-15", "cpu_count": 2, "cpu": "x86_64", "python": "3.11.7"}  # before these fields
    assert bench_machine(older) == "x86_64, 2 cores, Python 3.11.7"
    assert bench_commit(older) == "a commit it did not record"


def _manifest(name, study, **config):
    return {"name": name, "study": study, "config": {"name": name, "study": study, **config}}


def _paper(name, study, *reproduces):
    return _manifest(name, study, reproduces=list(reproduces))


PAPER_REPORT = [  # make report's folders, in the alphabetical order `out/report/*` gives them
    _paper("fig03-04-simulation", "simulation", "fig03", "fig04"), _paper("fig05-06-com", "com", "fig05", "fig06"),
    _paper("fig07-profile", "profile", "fig07"), _paper("fig08-stability", "stability", "fig08"),
    _paper("fig09-stability", "stability", "fig09"), _paper("fig10-basin", "basin", "fig10"),
    _paper("fig11-simulation", "simulation", "fig11"), _paper("fig12-energy", "energy", "fig12"),
    _manifest("floquet-multipliers", "floquet"), _manifest("passive-walking", "passive"),
    _manifest("radius-choice-heavy-torso", "optimize", robot={"torso": {"mass": 25.0}},
              optimize={"friction": 0.6, "delta2_max": 0.99, "clearance": 0.01}),
    _manifest("radius-choice-paper-noslip", "optimize",
              optimize={"friction": None, "delta2_max": 0.999, "clearance": 0.002}),
    _manifest("radius-choice-paper", "optimize", optimize={"friction": 0.6, "delta2_max": 0.99, "clearance": 0.01}),
    _manifest("rough-ground-step-height", "step_height"), _manifest("rough-ground-terrain", "terrain"),
    _paper("table02-calibration", "calibration", "table02"),
]


def test_sections_follow_the_readers_questions_with_unique_titles():
    from arcstudy.report.sections import PARTS, placement, unique_titles

    places = [placement(m) for m in PAPER_REPORT]
    order = sorted(range(len(places)), key=lambda i: (places[i].part, places[i].order, i))
    parts = [PARTS[places[i].part] for i in order]
    names = [PAPER_REPORT[i]["name"] for i in order]
    # the paper reproduced (its order: Table 2, Figs 3-12, then the Floquet check), then the radius,
    # rough ground, passive walking
    assert parts == sorted(parts, key=PARTS.index)
    assert names[:10] == ["table02-calibration", "fig03-04-simulation", "fig05-06-com", "fig07-profile",
                          "fig08-stability", "fig09-stability", "fig10-basin", "fig11-simulation",
                          "fig12-energy", "floquet-multipliers"]
    assert set(names[10:13]) == {"radius-choice-heavy-torso", "radius-choice-paper-noslip", "radius-choice-paper"}
    assert names[13:] == ["rough-ground-step-height", "rough-ground-terrain", "passive-walking"]
    titles = unique_titles([p.title for p in places], [m["name"] for m in PAPER_REPORT])
    assert len(set(titles)) == len(titles)
    assert all(t.endswith("?") or t.endswith(")") for t in titles)  # questions, with the paper's figure numbers
    by_name = dict(zip((m["name"] for m in PAPER_REPORT), titles))
    assert by_name["fig03-04-simulation"].endswith("(Figs 3–4)")
    assert by_name["table02-calibration"].endswith("(Table 2)")
    assert "torso mass 25 kg, μ = 0.6" in by_name["radius-choice-heavy-torso"]
    assert "the paper's robot, no slip (μ = ∞), δ² ≤ 0.999, 2 mm clearance" in by_name["radius-choice-paper-noslip"]


def test_the_page_reads_in_that_order_with_the_provenance_in_one_appendix(tmp_path):
    import re

    from test_report import stability_table, write_result_dir

    from arcstudy.report import build_report

    dirs = [write_result_dir(tmp_path, name, stability_table(fail=False), study=study, reproduces=keys)
            for name, study, keys in (("my-sweep", "stability", ()), ("fig09-stability", "stability", ("fig09",)),
                                      ("fig08-stability", "stability", ("fig08",)))]
    html = build_report(dirs, tmp_path / "report.html").read_text(encoding="utf-8")
    headings = re.findall(r'<section id="d\d+-[a-z0-9-]+">\s*<h2>(.*?)</h2>', html)
    assert [h.split(" (")[-1] for h in headings] == ["Fig. 8)", "Fig. 9)", "my-sweep)"]
    at = [html.index(f"<h2>{h}</h2>") for h in headings]
    assert html.index("Part 1.</span> The paper reproduced") < at[0] < at[1]
    assert at[1] < html.index("Part 2.</span> Other result folders") < at[2]
    appendix = html.index('<h2>Appendix: provenance</h2>')
    assert html.count("<dt>config hash</dt>") == 3 and html.index("<dt>config hash</dt>") > appendix
    assert "All 3 were computed by arcstudy 0.1.0 at commit 614286d." in html


def test_every_study_kind_has_a_figure_for_a_folder_of_any_name():
    """A folder of any built-in study kind, named as a user names a sweep, gets at least one figure
    (the paper figures of the kinds that only had those, Floquet's and the passive walker's own)."""
    from arcstudy.report.figures import FIGURE_SETS, figures_for
    from arcstudy.sweep.registry import STUDIES

    kinds = {figures.study for figures in FIGURE_SETS if figures.study is not None}
    assert kinds <= set(STUDIES), kinds - set(STUDIES)  # no figure set for a study that does not exist
    for kind in STUDIES:
        assert figures_for({"name": "my-own-sweep", "study": kind}), kind


def test_a_figure_against_the_radius_alone_is_faceted_by_the_other_swept_coordinates():
    """A user's energy sweep over radius x step angle: Fig. 12's figure, which draws against the
    radius only, comes once per step angle, each line one pass along R (no zig-zag), each caption
    from its own rows (work 6 - 4R at 0.2 rad, 8 - 4R at 0.3 rad)."""
    from arcstudy.report.figures import figures_for

    radii = np.linspace(0.0, 0.75, 16)
    rows = [{"point": k, "radius": r, "step_angle": a, "torso_angle": -0.018, "work_abs": base - 4.0 * r,
             "work_net": 0.1, "cost_of_transport": 0.1, "step_length": 0.19, "duration": 0.5, "speed": 0.38,
             "status": "ok"}
            for k, (a, base, r) in enumerate((a, base, r) for a, base in ((0.2, 6.0), (0.3, 8.0)) for r in radii)]
    tables = {"energy": pd.DataFrame(rows)}
    manifest = {"name": "my-energy", "study": "energy",
                "config": {"sweep": {"step_angle": [0.2, 0.3], "radius": list(radii)}}}
    specs = figures_for(manifest)
    assert [s.title.split(" — ")[-1] for s in specs] == ["step angle 0.2 rad", "step angle 0.3 rad"]
    for spec, base in zip(specs, (6.0, 8.0)):
        fig = spec.draw(tables, manifest)
        for line in fig.axes[0].get_lines():
            x = np.asarray(line.get_xdata(), float)
            if len(x) > 2:
                assert np.all(np.diff(x) > 0), spec.title
        assert f"{base:g} J at R = 0.00 m" in spec.caption(tables, manifest), spec.caption(tables, manifest)
    # a folder sweeping the radius alone keeps the one figure
    alone = {"name": "my-energy", "study": "energy", "config": {"sweep": {"radius": list(radii)}}}
    (one,) = figures_for(alone)
    assert "step angle" not in one.title and one.draw is specs[0].draw.__wrapped__
