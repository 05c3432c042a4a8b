"""The report's section "Does the foot still matter under feedback?" (issue 21): its figure, table
and finding from a terrain table of several controllers (made here, not from a run)."""

from __future__ import annotations

import pandas as pd

from arcstudy.report.figures.feedback import feedback_finding, feedback_mfpt, feedback_numbers
from arcstudy.report.figures import figures_for


def _table():
    rows = []
    for radius, base in ((0.0, 10.0), (0.5, 30.0), (0.8, 20.0)):
        for std, scale in ((0.01, 3.0), (0.015, 1.0)):
            for (controller, information), gain in ((("fixed", "none"), 1.0), (("renormalised", "none"), 0.8),
                                                    (("event", "proprioceptive"), 1.1), (("library", "preview"), 2.0)):
                m = base * scale * gain * (1.5 if controller == "library" and radius == 0.0 else 1.0)
                rows.append({"radius": radius, "height_std": std, "controller": controller, "information": information,
                             "mfpt_markov": m, "mfpt_mc": 1.1 * m, "mfpt_mc_low": 0.7 * m, "mfpt_mc_high": 1.8 * m,
                             "work_positive": 6.0 - radius, "cot_positive_work": 0.2 + 0.1 * radius * gain,
                             "cot_actuator_abs": 0.3, "cot_electrical": 0.9, "status": "ok"})
    return pd.DataFrame(rows)


def test_the_feedback_section_draws_and_says_what_feedback_changes():
    tables = {"terrain": _table()}
    manifest = {"name": "feedback-foot-radius", "study": "terrain", "config": {"control": [{"phase": "fixed"}]}}
    assert [spec.draw for spec in figures_for(manifest)] == [feedback_mfpt, feedback_numbers]
    fig = feedback_mfpt(tables, manifest)
    assert len(fig.axes) == 2 and all(ax.get_yscale() == "log" for ax in fig.axes)
    numbers = feedback_numbers(tables, manifest)
    assert len(numbers) == 24 and "MFPT Monte Carlo [steps]" in numbers
    assert {"CoT positive work [-]", "CoT electrical [-]", "positive work per step [J]"} <= set(numbers)
    # every MFPT with its Monte Carlo interval: the chain's 30 at R = 0.5, sigma = 15 mm, fixed path
    row = numbers[(numbers["R [m]"] == 0.5) & (numbers["σ [mm]"] == 15) & (numbers["controller"] == "fixed path")]
    assert row["MFPT chain [steps]"].item() == "30" and row["MFPT Monte Carlo [steps]"].item() == "33 [21, 54]"
    text = feedback_finding(tables, manifest)
    # the best controller at the roughest ground is the library with preview, longest at R = 0.5
    assert text.startswith("Under feedback the choice of radius stays")
    assert "gait library + preview" in text.split(".")[0] + text.split(".")[1]
    assert "R = 0.5 m" in text.split(";")[0] + text
    assert "at 24 of 24 settings" in text
    # the MFPTs the finding names carry their Monte Carlo intervals, and the energy is positive work's
    assert "chain MFPT 60 steps, Monte Carlo 66 [42, 108]" in text
    assert "cost of transport (positive work)" in text


def test_the_other_terrain_results_keep_their_generic_figures():
    names = [spec.draw.__name__ for spec in figures_for({"name": "rough-ground-terrain", "study": "terrain"})]
    assert "feedback_mfpt" not in names and names


def test_a_setting_without_falls_agrees_when_the_chain_clears_the_interval_s_low_end():
    """No walk fell: the Monte Carlo interval is [low, inf); the chain agrees with it when it is at
    least 0.75 low (the interval widened by 25 %), and the table shows the open interval."""
    table = _table()
    inf = float("inf")
    first = table.index[0]
    table.loc[first, ["mfpt_mc", "mfpt_mc_low", "mfpt_mc_high"]] = [inf, 80.0, inf]
    for chain, agreeing in ((100.0, 24), (61.0, 24), (59.0, 23)):
        table.loc[first, "mfpt_markov"] = chain
        text = feedback_finding({"terrain": table}, {})
        assert f"at {agreeing} of 24 settings" in text, (chain, text)
    numbers = feedback_numbers({"terrain": table}, {})
    assert "inf [80, inf]" in set(numbers["MFPT Monte Carlo [steps]"])
