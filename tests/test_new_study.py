"""A new study is one folder and one registry line: a toy study package, written here into a
temporary folder exactly as docs/architecture.md says a study is built (options.py, tables.py,
point.py, an ``__init__`` exporting ``SPEC``, a figure), registered by the plug-in hook alone
(``ARCSTUDY_EXTRA_STUDIES=toy_contact``), runs through ``arcstudy sweep`` and ``arcstudy report``
as a user would run them, without a line of the package edited.

The toy's quantity is the distance between the two contact points at impact, which the toy takes
from the model's impact configuration (through the stability study's point function) and the
test checks against the closed form d = 2 (l - R) sin(h/2) of two arc feet of radius R on legs of
length l opened by the step angle h.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap

import pandas as pd
import pytest

from conftest import REPO_ROOT, subprocess_env

TOY = {
    "__init__.py": '''
        """A toy study: the distance between the feet's contact points at impact."""

        from arcstudy.studies.spec import StudySpec

        from . import point
        from .options import ToyOptions
        from .tables import TOY

        SPEC = StudySpec(name="toy_contact", table="toy_contact", run=point.run_point,
                         options_section="toy_contact", options_model=ToyOptions,
                         solver_module=point.__name__, description="toy: contact distance at impact",
                         tables=(TOY,))
        ''',
    "options.py": '''
        from pydantic import Field

        from arcstudy.studies.options import Real, StudyOptions


        class ToyOptions(StudyOptions):
            """``toy_contact:`` section."""

            scale: Real = Field(1.0, gt=0, description="multiplies the distance [-]")
        ''',
    "tables.py": '''
        from arcstudy.declare import Column, Table
        from arcstudy.studies.quantities import quantity

        TOY = Table("toy_contact", "One gait: the distance between the contact points at impact", (
            quantity("radius"), quantity("step_angle"), quantity("leg_length"),
            Column("contact_distance", "float64", "m", "distance between the contact points at impact"),
            quantity("reason"),
        ))
        ''',
    "point.py": '''
        import math

        SOLVER_SETTINGS = {"method": "closed form"}


        def run_point(robot, gait, options):
            """One row: the stability study's contact distance (the model's impact), times scale."""
            from arcstudy.studies.stability.point import run_point as stability

            row = stability(robot, gait)["stability"][0]
            return {"toy_contact": [{
                "radius": robot.radius, "step_angle": gait.step_angle, "leg_length": robot.leg_length,
                "contact_distance": options.scale * row["contact_distance"],
                "reason": "", "status": row["status"]}]}
        ''',
    "figures.py": '''
        from matplotlib.figure import Figure

        from arcstudy.report.registry import FigureSet

        FIGURES = FigureSet("toy_contact")  # the report finds it here: <study package>.figures.FIGURES


        @FIGURES.generic_figure("toy_contact", title="Toy: contact distance against the foot radius",
                                shows="The distance between the contact points at impact against R.")
        def toy_figure(tables, manifest):
            table = tables["toy_contact"]
            fig = Figure(figsize=(4, 3))
            ax = fig.subplots()
            ax.plot(table["radius"], table["contact_distance"], marker="o")
            ax.set_xlabel("foot radius R [m]")
            ax.set_ylabel("contact distance d [m]")
            return fig


        @FIGURES.caption(generic=True)
        def toy_caption(tables, manifest):
            d = tables["toy_contact"]["contact_distance"]
            return f"The toy's contact distance falls from {d.max():.3f} m to {d.min():.3f} m as R grows."
        ''',
}

CONFIG = """name: toy-contact
study: toy_contact
toy_contact: {scale: 2.0}
gait: {step_angle: 0.24}
sweep:
  radius: [0.0, 0.3, 0.6]
"""


@pytest.mark.slow
def test_a_toy_study_in_its_own_folder_runs_through_sweep_and_report(tmp_path):
    package = tmp_path / "plugins" / "toy_contact"
    package.mkdir(parents=True)
    for name, text in TOY.items():
        (package / name).write_text(textwrap.dedent(text).lstrip())
    config = tmp_path / "toy.yaml"
    config.write_text(CONFIG)
    env = subprocess_env(ARCSTUDY_EXTRA_STUDIES="toy_contact")  # the one registry line
    env["PYTHONPATH"] = f"{tmp_path / 'plugins'}:{env['PYTHONPATH']}"
    cli = [sys.executable, "-m", "arcstudy.cli"]

    schema = subprocess.run([*cli, "schema"], env=env, cwd=REPO_ROOT, capture_output=True, text=True)
    assert schema.returncode == 0, schema.stderr
    assert "`toy_contact`" in schema.stdout and "toy_contact.scale" in schema.stdout

    sweep = subprocess.run([*cli, "sweep", str(config), "--out", str(tmp_path / "out"), "-q", "--workers", "2"],
                           env=env, cwd=REPO_ROOT, capture_output=True, text=True)
    assert sweep.returncode == 0, sweep.stderr
    folder = tmp_path / "out" / "toy-contact"
    table = pd.read_parquet(folder / "toy_contact.parquet")
    assert list(table["radius"]) == [0.0, 0.3, 0.6] and set(table["status"]) == {"ok"}
    l, h = 0.8, 0.24  # the default leg length at impact, the config's step angle
    expected = [2.0 * 2.0 * (l - r) * math.sin(h / 2.0) for r in (0.0, 0.3, 0.6)]  # scale x d
    assert table["contact_distance"].tolist() == pytest.approx(expected, rel=1e-9)
    manifest = json.loads((folder / "manifest.json").read_text())
    assert manifest["study"] == "toy_contact"

    html = tmp_path / "report.html"
    report = subprocess.run([*cli, "report", str(folder), "--html", str(html)], env=env, cwd=REPO_ROOT,
                            capture_output=True, text=True)
    assert report.returncode == 0, report.stderr
    page = html.read_text()
    assert "Toy: contact distance against the foot radius" in page  # its figure's title
    assert "<svg" in page and "contact distance d [m]" in page       # drawn, with its axis
    assert f"falls from {max(expected):.3f} m to {min(expected):.3f} m" in page  # its caption, from its table


def test_every_built_in_study_is_one_package_exporting_its_spec():
    """Each name of the registry's list is a package holding the study's parts: its options model
    in its options.py, its tables in its tables.py, its point function and solver settings inside
    it; the registry's studies are those specs, in that order."""
    import importlib

    from arcstudy.studies.spec import LazyStudy
    from arcstudy.sweep.registry import STUDIES, STUDY_PACKAGES

    assert list(STUDIES) == list(STUDY_PACKAGES)
    for package in STUDY_PACKAGES:
        spec = importlib.import_module(f"arcstudy.studies.{package}").SPEC
        assert STUDIES[package] is spec and spec.name == package
        assert spec.options_model.__module__ == f"arcstudy.studies.{package}.options", package
        declared = vars(importlib.import_module(f"arcstudy.studies.{package}.tables")).values()
        assert all(any(table is d for d in declared) for table in spec.tables), package
        assert isinstance(spec.run, LazyStudy) and spec.run.module.startswith(f"{package}."), package
        assert spec.solver_module.startswith(f"arcstudy.studies.{package}."), package


def test_the_registry_imports_no_physics():
    """Listing the studies (``arcstudy --help``, ``validate``, ``schema``) reads their specs only."""
    code = ("import sys, arcstudy.sweep.registry as r; r.available_studies(); "
            "print(sorted(m for m in sys.modules if m.startswith(('arcstudy.analysis', 'arcstudy.sim', "
            "'arcstudy.control', 'numba', 'scipy', 'sympy'))))")
    found = subprocess.run([sys.executable, "-c", code], env=subprocess_env(), cwd=REPO_ROOT,
                           capture_output=True, text=True)
    assert found.returncode == 0, found.stderr
    assert found.stdout.strip() == "[]"
