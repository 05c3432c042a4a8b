"""Which paper figure a result folder gets is data: its config's ``reproduces:`` (validated against
the items its study can reproduce, ``StudySpec.reproduces``), carried by the resolved config into the
manifest and read back by the report through the typed manifest, never guessed from the folder's
name. (The config errors themselves are in ``test_config.BAD_CONFIGS``.)"""

from __future__ import annotations

from pathlib import Path

import yaml

from arcstudy.report import build_report, reproduces_of
from arcstudy.report.figures import FIGURE_SETS
from arcstudy.report.sections import PAPER_QUESTIONS
from arcstudy.studies.spec import REPRODUCED_BY_ANY_STUDY
from arcstudy.sweep import config_hash, parse_config, resolved_config, run_sweep
from arcstudy.sweep.registry import STUDIES

PAPER_CONFIGS = sorted((Path(__file__).resolve().parent.parent / "configs" / "paper").glob("*.yaml"))


def test_what_a_study_can_reproduce_is_what_the_report_draws_for_it():
    """The sweep validates ``reproduces:`` against each spec's list, the report draws from its
    figure sets: the two must name the same paper items per study kind, or a valid config would get
    no figure (or a drawable one would be refused)."""
    drawn: dict[str | None, set[str]] = {}
    for figures in FIGURE_SETS:
        if figures.applies is None:
            drawn.setdefault(figures.study, set()).update(figures.paper)
    for kind, spec in STUDIES.items():
        assert set(spec.reproduces) == drawn.get(kind, set()), kind
    assert set(REPRODUCED_BY_ANY_STUDY) == drawn[None]


def test_every_paper_item_is_reproduced_by_exactly_one_paper_config():
    """configs/paper/ holds the paper's figures and tables: each config declares what it reproduces,
    and each figure and table of the paper with a report question (Table 1, the robot, is a table of
    every report) is declared once."""
    declared = []
    for path in PAPER_CONFIGS:
        config = parse_config(yaml.safe_load(path.read_text()), file=str(path), default_name=path.stem)
        assert config.reproduces, path.name
        declared += config.reproduces
    assert sorted(declared) == sorted(set(PAPER_QUESTIONS) - {"table01"})


def test_reproduces_is_in_the_resolved_config_only_when_given():
    plain = parse_config({"study": "stability", "sweep": {"radius": [0.1, 0.2]}})
    declared = parse_config({"study": "stability", "reproduces": ["fig09", "fig08"], "sweep": {"radius": [0.1, 0.2]}})
    assert "reproduces" not in resolved_config(plain)  # a config without it keeps the hash it had
    assert resolved_config(declared)["reproduces"] == ["fig09", "fig08"]
    assert parse_config(resolved_config(declared)).reproduces == ("fig09", "fig08")
    assert config_hash(declared) != config_hash(plain)  # a new declaration is a new manifest


def test_a_folder_gets_the_figures_its_config_declares_whatever_its_name(tmp_path):
    """Two real sweeps of one stability config: named like Fig. 9's folder but declaring nothing, it
    gets the generic figure and sits among the other folders; named anyhow but declaring Fig. 9, it
    gets Fig. 9 and sits with the paper reproduced."""
    base = {"study": "stability", "gait": {"step_angle": 0.24}, "sweep": {"radius": [0.0, 0.4, 0.8, 1.0]}}
    named = run_sweep(parse_config({**base, "name": "fig09-stability"}), tmp_path / "out", workers=1, progress=False)
    declared = run_sweep(parse_config({**base, "name": "edge-check", "reproduces": ["fig09"]}), tmp_path / "out",
                         workers=1, progress=False)
    from arcstudy.report.build import read_manifest

    assert reproduces_of(read_manifest(named.out_dir)) == ()
    assert reproduces_of(read_manifest(declared.out_dir)) == ("fig09",)
    html = build_report([named.out_dir, declared.out_dir], tmp_path / "r.html").read_text(encoding="utf-8")
    paper_part = html.index("Part 1.</span> The paper reproduced")
    other_part = html.index("Part 2.</span> Other result folders")
    fig09 = html.index("<h3>Fig. 9 — ")
    generic = html.index("<h3>Stability of the cyclic motion")
    assert paper_part < fig09 < other_part < generic
    assert html.count("<h3>Fig. 9 — ") == 1
