"""The passive side-by-side figure's findings: the crossing of two monotone eigenvalue lines, the
branch end, and reading the controlled biped's table from another result directory."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from arcstudy.report.figures import passive as fp


def _rows(x, rising, falling, slope=0.01):
    """Rows as the study writes them: a real mode rising, a complex pair's modulus falling; below
    the crossing the speed mode is one of the pair (speed == totter), above it the real mode."""
    rows = []
    for xi, r, p in zip(x, rising, falling):
        speed, totter = (p, p) if r < p else (r, p)
        moduli = sorted([r, p, p], reverse=True)
        rows.append({"radius": xi, "radius_ratio": xi, "slope": slope, "gait_found": True,
                     "eig1_abs": moduli[0], "eig2_abs": moduli[1], "eig3_abs": moduli[2],
                     "speed_mode": speed, "totter_mode": totter, "basin_low": 0.9 - 0.1 * xi,
                     "basin_high": 1.1 + 0.1 * xi, "status": "ok"})
    return rows


def test_crossing_of_a_rising_real_mode_and_a_falling_pair():
    x = np.linspace(0.0, 0.8, 9)
    frame = pd.DataFrame(_rows(x, 0.2 + 0.8 * x, 0.6 - 0.5 * x))
    # both lines are linear, so interpolating their gap between samples is exact: 0.4 / 1.3
    assert fp.mode_crossing(frame) == pytest.approx(0.4 / 1.3, abs=1e-12)


def test_no_crossing_when_the_speed_mode_is_largest_from_zero():
    x = np.linspace(0.0, 0.8, 9)
    assert fp.mode_crossing(pd.DataFrame(_rows(x, 0.8 + 0.2 * x, 0.35 - 0.1 * x))) is None


def test_branch_end_is_the_last_row_with_a_gait():
    x = np.linspace(0.0, 0.8, 9)
    rows = _rows(x, 0.2 + 0.8 * x, 0.6 - 0.5 * x)
    rows += [{"radius": 0.9, "radius_ratio": 0.9, "slope": 0.01, "gait_found": False, "status": "no_gait"}]
    assert fp.branch_end(pd.DataFrame(rows)) == (pytest.approx(0.8), 0.9)


def test_figure_reads_the_controlled_biped_from_another_directory():
    x = np.linspace(0.0, 0.8, 9)
    passive = {"passive": pd.DataFrame(_rows(x, 0.2 + 0.8 * x, 0.6 - 0.5 * x))}
    manifest = {"name": "passive-walking", "study": "passive"}
    alone = fp.passive_side_by_side(passive, manifest)
    assert isinstance(alone, Figure) and fp.controlled_delta2() is None
    radius = np.linspace(0.0, 0.8, 5)
    stability = pd.DataFrame({"radius": radius, "step_angle": 0.24, "delta2": 0.8 + 0.25 * radius, "status": "ok"})
    other = ({"name": "fig08-stability", "study": "stability", "config": {"robot": {"leg_length": 0.8}}},
             {"stability": stability})
    together = fp.passive_side_by_side(passive, manifest, others=[other])
    x_d2, d2, leg = fp.controlled_delta2([other])
    assert leg == 0.8
    np.testing.assert_allclose(x_d2, radius / 0.8)
    labels = [line.get_label() for line in together.axes[0].lines]
    assert any(label.startswith("controlled biped") for label in labels)


def test_the_report_build_hands_the_passive_figure_the_stability_folder(tmp_path):
    """Through build_report: the passive section's caption quotes the controlled δ² of the
    stability folder beside it (and only of a study kind the figure reads), with no other channel."""
    import json

    from test_report import stability_table, write_result_dir

    from arcstudy.report import build_report

    x = np.linspace(0.0, 0.8, 9)
    passive = tmp_path / "passive-walking"
    passive.mkdir()
    pd.DataFrame(_rows(x, 0.2 + 0.8 * x, 0.6 - 0.5 * x)).to_parquet(passive / "passive.parquet", index=False)
    (passive / "manifest.json").write_text(json.dumps({
        "name": "passive-walking", "study": "passive", "config": {"name": "passive-walking", "study": "passive"},
        "tables": {"passive": "passive.parquet"}, "points": 9}))
    alone = build_report([passive], tmp_path / "alone.html").read_text(encoding="utf-8")
    assert "controlled δ² rises" not in alone
    stability = write_result_dir(tmp_path, "fig08-stability", stability_table(fail=False), reproduces=("fig08",))
    both = build_report([passive, stability], tmp_path / "both.html").read_text(encoding="utf-8")
    assert "controlled δ² rises at" in both


def test_the_points_past_the_branch_end_are_its_outcome_not_failures():
    x = np.linspace(0.0, 0.8, 9)
    rows = _rows(x, 0.2 + 0.8 * x, 0.6 - 0.5 * x)
    rows += [{"radius": r, "radius_ratio": r, "slope": 0.01, "gait_found": False, "status": "no_gait"} for r in (0.9, 1.0)]
    frame = pd.DataFrame(rows).assign(point=range(len(rows)))
    assert fp.passive_expected({"passive": frame}, {}) == {9, 10}
    frame.loc[3, ["gait_found", "status"]] = [False, "no_gait"]  # a hole inside the branch stays a failure
    assert fp.passive_expected({"passive": frame}, {}) == {9, 10}
