"""The report's typed manifest (report/manifest.py) reads back every config the report runs.

A sweep records ``resolved_config(config)`` in its manifest; the report validates it again with the
sweep's schema. For each of the report's configs (and with the heavy-torso robot file), the typed
record gives the same robot, gait and study options as the config the sweep ran, including the
studies that read only some robot keys (the passive walker), whose resolved record still holds
them all. No physics runs.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from conftest import REPO_ROOT

from arcstudy.report.manifest import ManifestConfigError, typed_config
from arcstudy.sweep.compose import load_composed
from arcstudy.sweep.config import expand, resolved_config

CONFIGS = sorted((REPO_ROOT / "configs" / "paper").glob("*.yaml")) + sorted(
    (REPO_ROOT / "configs" / "beyond-paper").glob("*.yaml"))


@pytest.mark.parametrize("robot_file", [None, REPO_ROOT / "robots" / "heavy-torso.yaml"], ids=["paper", "heavy-torso"])
@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_the_manifest_record_reads_back_as_the_config_the_sweep_ran(path: Path, robot_file):
    config = load_composed(path, robot_file=robot_file)
    manifest = {"name": config.name, "study": config.study, "config": resolved_config(config)}
    typed = typed_config(manifest)
    assert typed.options == config.options
    assert list(typed.sweep) == list(config.sweep)
    first = expand(config)[0]
    swept = set(config.sweep)
    for name in ("leg_length", "gravity", "torso_mass", "torso_com", "thigh_mass", "shank_com"):
        if name not in swept and name.replace("_", ".", 1) not in swept:
            assert getattr(typed.robot, name) == getattr(first.robot, name), name
    if "step_angle" not in swept:
        assert typed.gait.step_angle == first.gait.step_angle


def test_a_record_that_no_longer_validates_is_refused_naming_the_key():
    config = load_composed(REPO_ROOT / "configs" / "paper" / "fig08-stability.yaml")
    record = resolved_config(config)
    record["stability"] = {"no_such_option": 1}
    with pytest.raises(ManifestConfigError, match="no_such_option"):
        typed_config({"name": config.name, "study": config.study, "config": record})
