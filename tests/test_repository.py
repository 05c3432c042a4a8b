"""The repository explains itself: no code, test or doc points at files a clone does not have."""

from __future__ import annotations

import subprocess

from conftest import REPO_ROOT

#: Spelled in two parts so that this file does not match itself.
OUTSIDE = ("MODEL" + ".md", "../" + "shared", "shared/" + "design")


def test_nothing_points_outside_the_repository():
    tracked = subprocess.run(["git", "ls-files", "arcstudy", "docs", "tests", "README.md", "configs", "robots"],
                             cwd=REPO_ROOT, capture_output=True, text=True, check=True).stdout.split()
    offenders = []
    for name in tracked:
        path = REPO_ROOT / name
        if not path.is_file():
            continue
        text = path.read_text(encoding="utf-8", errors="replace")
        offenders += [f"{name}: {needle}" for needle in OUTSIDE if needle in text]
    assert offenders == []
