"""The generic stability figure of a sweep over several coordinates (``configs/examples/heavy-torso.yaml``:
leg length x torso mass x radius) draws one line per combination of the other coordinates against
the radius, and its finding gives the crossing of each line, not artefacts of joining lines.

The table is synthetic: delta2 = 1 + (R - l) / 2 crosses 1 exactly at R = l for every line, the
mass shifts V only, so each line's crossing is known in closed form.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from arcstudy.report.figures import stability_overview, stability_overview_finding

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
    legend = [text.get_text() for text in fig.legends[0].get_texts()]
    assert "leg length, torso mass:" in legend and "0.7 m, 10 kg" in legend and "0.9 m, 25 kg" in legend


def test_the_finding_gives_each_lines_crossing():
    found = stability_overview_finding({"stability": _table()}, MANIFEST)
    for leg in LEGS:
        for mass in MASSES:
            assert f"at R = {leg:.2f} m for leg length {leg:g} m, torso mass {mass:g} kg" in found, found
    assert "δ² crosses 1 at l =" not in found
    assert "The first crossing lies 0.00 m above the leg length of its line." in found
