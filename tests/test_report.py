"""The HTML report over synthetic result directories (no physics run: the tables are made up).

Synthetic stability data (plausible shapes, not the model's numbers):
``delta_sigma = 1 - 0.3 (l - R) a`` (equal to 1 at R = l, eqs. 54-56), ``delta_ss = 1 - 0.002 a``
(slightly below 1), so ``delta2 = delta_ss^2 delta_sigma^2`` crosses 1 a little above R = l, at
``R = l + (1 / delta_ss - 1) / (0.3 a)`` ~ 0.807 m; ``V = xi_c (1 - delta2)`` with ``xi_c = 16.27``.
"""

from __future__ import annotations

import json
import re
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import write_sweep_table
from matplotlib.figure import Figure

from arcstudy.report import build_report, figures_for, paper_key
from arcstudy.report.figures.stability import fig08_poincare_slope, fig09_stability_property, stability_overview
from arcstudy.report.findings import case_intervals, crossings

LEG = 0.8
XI_C = 16.27
STEP_ANGLES = (0.04, 0.12, 0.24, 0.40)
RADII = np.round(np.linspace(0.0, 1.0, 21), 10)
FAILED = {"radius": 0.35, "step_angle": 0.12}
CONFIG_HASH = "3f9c2a7e5b1d4c08"


def stability_table(step_angles=STEP_ANGLES, radii=RADII, torso_angles=(-0.018,), fail=True) -> pd.DataFrame:
    rows = []
    point = 0
    for a in step_angles:
        for torso in torso_angles:
            for r in radii:
                d_ss = 1.0 - 0.002 * a * (1.0 + 10.0 * (torso + 0.018))
                d_sigma = 1.0 - 0.3 * (LEG - r) * a
                d2 = d_ss**2 * d_sigma**2
                v = XI_C * (1.0 - d2)
                case = "stable" if d2 < 1 and v > 0 else "unstable" if d2 > 1 and v < 0 else "no_cycle"
                rows.append({
                    "point": point, "radius": r, "step_angle": a, "torso_angle": torso,
                    "delta_ss": d_ss, "delta_sigma": d_sigma, "delta2": d2, "V": v, "xi_c": XI_C,
                    "case": case, "xi_min": 0.1 * XI_C, "status": "ok", "error": "",
                })
                point += 1
    table = pd.DataFrame(rows)
    if fail:
        bad = np.isclose(table["radius"], FAILED["radius"]) & np.isclose(
            table["step_angle"], FAILED["step_angle"])
        assert bad.sum() == 1
        for name in ("delta_ss", "delta_sigma", "delta2", "V", "xi_c", "xi_min"):
            table.loc[bad, name] = np.nan
        table.loc[bad, "case"] = None
        table.loc[bad, "status"] = "impact_inadmissible"
        table.loc[bad, "error"] = "old stance foot vertical impulse -0.31 N s < 0 in both impact cases"
    return table


def write_result_dir(root: Path, name: str, table: pd.DataFrame, *, study: str = "stability",
                     config_hash: str = CONFIG_HASH, sweep: dict | None = None, reproduces: tuple = ()) -> Path:
    result_dir = root / name.replace("<", "").replace(">", "").replace("/", "")
    result_dir.mkdir(parents=True)
    write_sweep_table(table, result_dir / "stability.parquet", config_hash)
    failed = table.loc[table["status"] != "ok", "status"].value_counts().to_dict()
    manifest = {
        "name": name, "study": study,
        "config": {"name": re.sub(r"[^A-Za-z0-9._-]", "", name), "study": study, "robot": {"leg_length": LEG, "torso": {"mass": 15.0}},
                   "sweep": sweep or {"radius": list(RADII), "step_angle": list(STEP_ANGLES)},
                   **({"reproduces": list(reproduces)} if reproduces else {})},
        "config_hash": config_hash, "arcstudy_version": "0.1.0", "git_commit": "614286d",
        "versions": {"numpy": np.__version__, "pandas": pd.__version__},
        "tables": {"stability": "stability.parquet"},
        "points": len(table), "failed": failed, "wall_time_s": 12.5,
        "created": "2024-01-01T00:00:00+00:00",
    }
    (result_dir / "manifest.json").write_text(json.dumps(manifest))
    return result_dir


def expected_crossing(table: pd.DataFrame, step_angle: float) -> float:
    """delta2 = 1 by np.interp (delta2 increases with R here): an independent route to the caption."""
    rows = table[np.isclose(table["step_angle"], step_angle) & (table["status"] == "ok")]
    rows = rows.sort_values("radius")
    return float(np.interp(1.0, rows["delta2"], rows["radius"]))


class _Page(HTMLParser):
    """Collects ids, href/src attributes and the contents-list links of a page."""

    def __init__(self):
        super().__init__()
        self.ids: list[str] = []
        self.links: list[tuple[str, str]] = []  # (attribute, value)
        self.nav_links: list[str] = []
        self._in_nav = 0

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "nav":
            self._in_nav += 1
        if "id" in attrs:
            self.ids.append(attrs["id"])
        for key, value in attrs.items():
            if key in ("href", "src", "xlink:href") and value is not None:
                self.links.append((key, value))
                if self._in_nav and tag == "a":
                    self.nav_links.append(value)

    handle_startendtag = handle_starttag

    def handle_endtag(self, tag):
        if tag == "nav":
            self._in_nav -= 1


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    root = tmp_path_factory.mktemp("results")
    fig08_table = stability_table()
    dirs = [
        write_result_dir(root, "fig08-stability", fig08_table, reproduces=("fig08",)),
        write_result_dir(root, "fig09-stability-property", stability_table(step_angles=(0.24,), fail=False),
                         reproduces=("fig09",)),
        write_result_dir(root, "my-sweep", stability_table(step_angles=(0.12, 0.24), fail=False)),
    ]
    html_path = build_report(dirs, root / "report" / "report.html")
    html = html_path.read_text(encoding="utf-8")
    page = _Page()
    page.feed(html)
    return {"path": html_path, "html": html, "page": page, "fig08_table": fig08_table}


def test_report_file_has_one_svg_per_figure(report):
    assert report["path"].exists()
    # fig08 -> Fig. 8, fig09 -> Fig. 9, my-sweep -> the generic stability figure
    assert report["html"].count("<svg") == 3
    assert "<?xml" not in report["html"] and "<!DOCTYPE svg" not in report["html"]


def test_contents_links_resolve_and_ids_are_unique(report):
    page = report["page"]
    assert len(page.ids) == len(set(page.ids)), "duplicate ids (SVG ids must be prefixed per figure)"
    assert len(page.nav_links) >= 3 * 3  # each dir: figure, table, provenance
    for link in page.nav_links:
        assert link.startswith("#") and link[1:] in page.ids, link
    # every in-page reference, including those inside the SVGs, resolves
    for _, value in page.links:
        if value.startswith("#"):
            assert value[1:] in page.ids, value


def test_summary_first_then_each_study_with_its_tables_folded(report):
    html = report["html"]
    claims, findings = html.index("Paper vs arcstudy</h2>"), html.index("Key findings</h2>")
    first_study = html.index('<section id="d1-')
    assert claims < findings < first_study
    # one key finding per figure with a finding, each linking to its figure
    summary = html[findings:first_study]
    assert summary.count("<li>") == 3 and summary.count('<a href="#d') == 3
    assert "δ² crosses 1" in summary or "δ² − 1 changes sign" in summary
    # every table sits in a closed <details>, after its section's figures
    sections = re.split(r'<section id="d\d+-[a-z0-9-]+">\s*<h2>', html)[1:]
    assert len(sections) == 3
    for section in sections:
        assert section.count('<details class="table"') == 1 and "<details class=\"table\" open" not in section
        assert section.index("</figure>") < section.index('<details class="table"')
    assert "position: sticky" in html  # the contents stay in view (checked in a browser: test_report_browser)


def test_page_fetches_nothing(report):
    html = report["html"]
    for attribute, value in report["page"].links:
        assert not re.match(r"\s*(https?:)?//", value), (attribute, value)
    assert not re.search(r"""(src|href)\s*=\s*["']\s*(https?:)?//""", html)
    assert "@import" not in html and not re.search(r"url\(\s*['\"]?(https?:)?//", html)
    assert "<script" not in html and "<link" not in html


def test_fig08_caption_gives_crossing_radius_per_step_angle(report):
    html = report["html"]
    found = html[html.index("δ² crosses 1 at R = "):]
    found = found[: found.index("of the leg length at impact")]
    for i, a in enumerate(STEP_ANGLES):
        r = expected_crossing(report["fig08_table"], a)
        assert 0.80 < r < 0.82
        assert (f"R = {r:.2f} m for step angle {a:.2f} rad" if i == 0 else f"{r:.2f} m for {a:.2f} rad") in found


def test_captions_say_how_many_points_failed_and_why(report):
    html = report["html"]
    assert "1 of 84 points failed" in html
    assert "impact_inadmissible" in html
    assert "old stance foot vertical impulse" in html


def test_fig09_caption_gives_case_intervals(report):
    html = report["html"]
    assert "For step angle 0.24 rad" in html
    assert "stable for R from 0.00 to 0.80 m and unstable for R from 0.85 to 1.00 m" in html


def test_provenance_shows_config_hash_and_run_facts(report):
    html = report["html"]
    provenance = html[html.index('id="d1-fig08-stability-provenance"'):]
    provenance = provenance[: provenance.index("</section>")]
    assert CONFIG_HASH in provenance
    assert "614286d" in provenance
    assert "12.5 s" in provenance
    assert "impact_inadmissible: 1" in provenance


def test_large_table_is_summarised(report):
    html = report["html"]
    assert "84 rows × 13 columns: summarised" in html


def test_small_table_shown_whole_and_manifest_text_escaped(tmp_path):
    name = "fig08 <script>alert('x')</script>"
    table = stability_table(step_angles=(0.24,), radii=np.linspace(0.0, 1.0, 6), fail=False)
    table.loc[0, "error"] = "<b>not bold</b>"
    result_dir = write_result_dir(tmp_path, name, table, config_hash="<hash&>", reproduces=("fig08",))
    html = build_report([result_dir], tmp_path / "r.html").read_text()
    assert "<script>" not in html
    assert "&lt;script&gt;alert(" in html
    assert "<b>not bold</b>" not in html and "&lt;b&gt;not bold&lt;/b&gt;" in html
    assert "&lt;hash&amp;&gt;" in html
    assert "6 rows × 13 columns." in html  # small: shown whole, not summarised
    assert html.count("<svg") == 1


def test_broken_figure_stops_the_report_naming_it(tmp_path):
    """A figure that raises is a bug: FigureError names the folder and the figure; nothing is written."""
    from arcstudy.report.build import FigureError

    table = stability_table().drop(columns=["radius"])
    result_dir = write_result_dir(tmp_path, "fig08-broken", table, reproduces=("fig08",))
    with pytest.raises(FigureError) as caught:
        build_report([result_dir], tmp_path / "r.html")
    assert all(line.startswith(f"{result_dir}: ") for line in caught.value.lines)
    assert any(": Fig. 8" in line and "KeyError" in line for line in caught.value.lines), caught.value.lines
    assert "Traceback" in caught.value.tracebacks[0]
    assert not (tmp_path / "r.html").exists()


def test_unknown_study_gets_tables_and_provenance_only(tmp_path):
    result_dir = write_result_dir(tmp_path, "custom", stability_table(), study="something_new")
    html = build_report([result_dir], tmp_path / "r.html").read_text()
    assert "<svg" not in html
    assert "No figure is registered" in html and CONFIG_HASH in html


@pytest.mark.parametrize("draw", [fig08_poincare_slope, fig09_stability_property, stability_overview])
def test_figures_are_figure_objects_with_units_on_every_axis(draw):
    manifest = {"study": "stability", "config": {"robot": {"leg_length": LEG}}}
    fig = draw({"stability": stability_table()}, manifest)
    assert isinstance(fig, Figure)
    for ax in fig.axes:
        assert re.search(r"\[.+\]", ax.get_xlabel()) or ax.get_shared_x_axes().get_siblings(ax) != [ax]
        assert re.search(r"\[.+\]", ax.get_ylabel()), ax.get_ylabel()


# --------------------------------------------------------------------------------------------------
# the helpers behind the captions

@pytest.mark.parametrize(
    ("x", "y", "level", "expected"),
    [
        # y = 2x - 1 crosses 0 at x = 0.5 exactly, between samples 0.4 and 0.6
        (np.linspace(0, 1, 6), 2 * np.linspace(0, 1, 6) - 1, 0.0, [0.5]),
        # delta2 = 0.9 + 0.125 R crosses 1 at R = 0.8 (between 0.75 and 1.0)
        ([0.0, 0.25, 0.5, 0.75, 1.0], [0.9 + 0.125 * r for r in (0.0, 0.25, 0.5, 0.75, 1.0)], 1.0, [0.8]),
        # decreasing, unsorted input
        ([1.0, 0.0, 0.5], [-1.0, 1.0, 0.0], 0.0, [0.5]),
        # exact hit on a sample counts once
        ([0.0, 1.0, 2.0], [-1.0, 0.0, 1.0], 0.0, [1.0]),
        # a touch without a change of side is not a crossing
        ([0.0, 1.0, 2.0], [1.0, 0.0, 1.0], 0.0, []),
        # NaN pairs are dropped: crossing between 0 and 2
        ([0.0, 1.0, 2.0], [-1.0, np.nan, 3.0], 0.0, [0.5]),
        # two crossings
        ([0.0, 1.0, 2.0], [-1.0, 1.0, -1.0], 0.0, [0.5, 1.5]),
    ],
)
def test_crossings(x, y, level, expected):
    assert crossings(x, y, level) == pytest.approx(expected, abs=1e-12)


def test_case_intervals():
    runs = case_intervals([0.2, 0.0, 0.1, 0.3, 0.4], ["unstable", "stable", "stable", "unstable", None])
    assert runs == [("stable", 0.0, 0.1), ("unstable", 0.2, 0.3)]


@pytest.mark.parametrize(
    ("name", "key"),
    [("fig08", "fig08"), ("fig8", "fig08"), ("paper/fig09_x", "fig09"),
     ("Table2-calibration", "table02"), ("my-sweep", None), ("figure", None)],
)
def test_paper_key(name, key):
    assert paper_key(name) == key


def test_registry_gives_the_declared_paper_figures_and_falls_back_to_study():
    """The paper figures come from the config's ``reproduces:``, in its order, never from the name."""
    def keys(name, study, reproduces=None):
        config = {"reproduces": list(reproduces)} if reproduces is not None else {}
        return [s.key for s in figures_for({"name": name, "study": study, "config": config})]

    assert keys("my-sweep", "stability", ["fig08"]) == ["fig08"]
    assert keys("x", "stability", ["fig09", "fig08"]) == ["fig09", "fig08"]
    assert keys("fig08-stability", "stability") == ["stability"]  # a name alone declares nothing
    assert keys("x", "stability", ["fig08", "table01"]) == ["fig08", "table01"]
    assert figures_for({"name": "x", "study": "unknown"}) == []


def test_svg_is_reproducible_and_has_no_prolog_or_metadata():
    from arcstudy.report import figure_to_svg

    tables, manifest = {"stability": stability_table()}, {"study": "stability", "config": {}}
    first = figure_to_svg(fig09_stability_property(tables, manifest), id_prefix="f")
    second = figure_to_svg(fig09_stability_property(tables, manifest), id_prefix="f")
    assert first == second
    assert first.startswith("<svg") and "<metadata>" not in first and "<?xml" not in first


def test_columns_as_the_sweep_writes_them(tmp_path):
    """The step angle may be fixed in the config's gait section instead of swept (and its column absent)."""
    table = stability_table(step_angles=(0.24,), fail=False)
    table = table.drop(columns=["step_angle"])
    result_dir = write_result_dir(tmp_path, "fig09-stability", table, sweep={"radius": list(RADII)},
                                  reproduces=("fig09",))
    manifest_path = result_dir / "manifest.json"
    manifest = json.loads(manifest_path.read_text())
    manifest["config"]["gait"] = {"step_angle": 0.24}
    manifest["git_dirty"] = True
    manifest_path.write_text(json.dumps(manifest))
    html = build_report([result_dir], tmp_path / "r.html").read_text()
    r = float(np.interp(1.0, table["delta2"], table["radius"]))
    assert f"For step angle 0.24 rad: δ² − 1 changes sign at R = {r:.2f} m" in html
    assert "uncommitted changes" in html
