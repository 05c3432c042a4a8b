"""The report never hides a failure (issue 18, build 5).

A figure or caption that raises is a bug: `arcstudy report` exits 3 and names the folder and the
figure, and writes no page. A table the manifest names that is missing, empty, unreadable, written
for another config or of another row count than the manifest records: exit 2, naming the file. And
`make report` stops on both (its report step is the same command, run by make, which stops on a
non-zero status). The folders are real sweeps (three stability points each), broken afterwards.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import matplotlib.axes
import pandas as pd
import pytest
from click.testing import CliRunner

from conftest import REPO_ROOT, subprocess_env

from arcstudy.cli import main

CONFIG = "study: stability\ngait: {step_angle: 0.24, torso_angle: -0.018}\nsweep:\n  radius: [0.0, 0.5, 1.0]\n"


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory) -> dict[str, Path]:
    """Two real result folders of different configs: ``small`` (3 radii) and ``other`` (2)."""
    root = tmp_path_factory.mktemp("sweeps")
    (root / "small.yaml").write_text(CONFIG)
    (root / "other.yaml").write_text(CONFIG.replace("[0.0, 0.5, 1.0]", "[0.2, 0.4]"))
    for name in ("small", "other"):
        result = CliRunner().invoke(main, ["sweep", str(root / f"{name}.yaml"), "--out", str(root / "out"), "-q",
                                           "--workers", "1"])
        assert result.exit_code in (0, 1), result.output
    return {name: root / "out" / name for name in ("small", "other")}


def _copy(folder: Path, tmp_path: Path) -> Path:
    target = tmp_path / folder.name
    shutil.copytree(folder, target)
    return target


def _report(folder: Path, html: Path):
    return CliRunner().invoke(main, ["report", str(folder), "--html", str(html)])


def _errors(result) -> list[str]:
    return [line for line in result.stderr.splitlines() if line.startswith("error: ")]


def test_the_real_folder_reports_cleanly(sweeps, tmp_path):
    result = _report(sweeps["small"], tmp_path / "r.html")
    assert result.exit_code == 0, result.output
    assert (tmp_path / "r.html").stat().st_size > 0


def test_a_plotting_call_that_raises_is_exit_3_naming_the_figure(sweeps, tmp_path, monkeypatch):
    """An exception injected into matplotlib's plot call: every figure that plots fails, each is named
    with its folder, no traceback without --debug, no page."""
    def broken(self, *args, **kwargs):
        raise RuntimeError("injected plotting failure")

    monkeypatch.setattr(matplotlib.axes.Axes, "plot", broken)
    html = tmp_path / "r.html"
    result = _report(sweeps["small"], html)
    assert result.exit_code == 3, result.output
    lines = _errors(result)
    assert any(str(sweeps["small"]) in line and "Stability of the cyclic motion" in line
               and "RuntimeError: injected plotting failure" in line for line in lines), lines
    assert "Traceback" not in result.stderr
    assert "figure(s) raised" in result.stderr
    assert not html.exists()


def test_a_caption_that_raises_is_exit_3_naming_it(sweeps, tmp_path, monkeypatch):
    from arcstudy.report.figures import stability

    def broken(tables, manifest):
        raise ValueError("injected caption failure")

    specs = stability.FIGURES.generic
    monkeypatch.setattr(stability.FIGURES, "generic", [replace(spec, caption=broken) for spec in specs])
    result = _report(sweeps["small"], tmp_path / "r.html")
    assert result.exit_code == 3, result.output
    assert any("caption: ValueError: injected caption failure" in line and "Stability of the cyclic motion" in line
               for line in _errors(result)), _errors(result)


def _missing(folder: Path, other: Path) -> None:
    (folder / "stability.parquet").unlink()


def _empty(folder: Path, other: Path) -> None:
    (folder / "stability.parquet").write_bytes(b"")


def _unreadable(folder: Path, other: Path) -> None:
    data = (folder / "stability.parquet").read_bytes()
    (folder / "stability.parquet").write_bytes(data[: len(data) // 2])  # torn: no footer


def _foreign(folder: Path, other: Path) -> None:
    shutil.copy(other / "stability.parquet", folder / "stability.parquet")  # another config's table


def _no_provenance(folder: Path, other: Path) -> None:
    pd.read_parquet(folder / "stability.parquet").to_parquet(folder / "stability.parquet", index=False)  # same rows


def _row_count(folder: Path, other: Path) -> None:
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest["rows"]["stability"] += 1
    (folder / "manifest.json").write_text(json.dumps(manifest))


@pytest.mark.parametrize(("damage", "words"), [
    (_missing, "missing"), (_empty, "empty file"), (_unreadable, "cannot read it"),
    (_foreign, "written for another config"), (_no_provenance, "no arcstudy provenance"), (_row_count, "3 rows, the manifest records 4"),
])
def test_a_broken_table_is_exit_2_naming_the_file(sweeps, tmp_path, damage, words):
    folder = _copy(sweeps["small"], tmp_path)
    damage(folder, sweeps["other"])
    html = tmp_path / "r.html"
    result = _report(folder, html)
    assert result.exit_code == 2, result.output
    (line,) = _errors(result)
    assert line.startswith(f"error: {folder / 'stability.parquet'}: ") and words in line, line
    assert "Traceback" not in result.stderr
    assert not html.exists()


def test_a_manifest_whose_config_no_longer_validates_is_exit_2_naming_it(sweeps, tmp_path):
    folder = _copy(sweeps["small"], tmp_path)
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest["config"]["stability"] = {"no_such_option": 1}
    (folder / "manifest.json").write_text(json.dumps(manifest))
    result = _report(folder, tmp_path / "r.html")
    assert result.exit_code == 2, result.output
    (line,) = _errors(result)
    assert line.startswith(f"error: {folder / 'manifest.json'}: its config does not validate") and "no_such_option" in line


def _make_report(tmp_path: Path, config: Path, out: Path, **env) -> subprocess.CompletedProcess:
    """`make report`'s page step for one config's folder (the sweep step is not run: the folder is
    given), with the page written into tmp_path."""
    bin_dir = Path(sys.executable).parent
    html = tmp_path / "report.html"
    return subprocess.run(
        ["make", "--no-print-directory", "-s", str(html), f"REPORT_CONFIGS={config}", f"RESULTS={out}",
         f"REPORT_HTML={html}", f"BIN={bin_dir}"],
        cwd=REPO_ROOT, env=subprocess_env(**env), capture_output=True, text=True, timeout=600)


@pytest.mark.slow
def test_make_report_stops_on_a_broken_table_and_on_a_figure_that_raises(sweeps, tmp_path):
    config = tmp_path / "small.yaml"
    config.write_text(CONFIG)
    out = tmp_path / "out"
    folder = _copy(sweeps["small"], out)
    done = _make_report(tmp_path, config, out)
    assert done.returncode == 0 and (tmp_path / "report.html").exists(), done.stderr
    (tmp_path / "report.html").unlink()

    # a figure that raises: a plug-in module replaces the plot call before the report runs
    (tmp_path / "break_plots.py").write_text(
        "import matplotlib.axes\n"
        "def _broken(self, *args, **kwargs):\n    raise RuntimeError('injected plotting failure')\n"
        "matplotlib.axes.Axes.plot = _broken\n")
    (tmp_path / "sitecustomize.py").write_text("import break_plots  # noqa: F401\n")
    broken = _make_report(tmp_path, config, out, PYTHONPATH=str(tmp_path) + ":" + subprocess_env()["PYTHONPATH"])
    assert broken.returncode != 0, broken.stdout
    assert "injected plotting failure" in broken.stderr and "figure(s) raised" in broken.stderr
    assert not (tmp_path / "report.html").exists()

    pd.read_parquet(folder / "stability.parquet")  # the folder itself is fine; now break its table
    (folder / "stability.parquet").unlink()
    missing = _make_report(tmp_path, config, out)
    assert missing.returncode != 0, missing.stdout
    assert f"error: {folder / 'stability.parquet'}: missing" in missing.stderr
    assert not (tmp_path / "report.html").exists()
