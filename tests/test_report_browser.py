"""The report as a reader sees it: rendered by headless Chromium, every figure drawn, no console error.

Chromium is Debian's ``chromium`` (``.ci/run`` installs it when missing). Without it the test is
skipped on a developer's machine and fails in CI (``CI`` set), so CI cannot pass it silently.
"""

import json
import os
import re
import shutil
import subprocess

import pytest

from arcstudy.report import build_report
from arcstudy.sweep import parse_config, run_sweep

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

#: Appended to a copy of the report: measures every SVG once the page is laid out.
CHECKER = """<script>
document.body.insertAdjacentHTML('beforeend', '<pre id="svg-check">' + JSON.stringify(
  [...document.querySelectorAll('figure svg, svg.figure, section svg')].map(s => {
    const r = s.getBoundingClientRect(); return [r.width, r.height, s.querySelectorAll('path').length];
  })) + '</pre>');
// the contents sidebar stays in view when the reader is at the end of the page
window.scrollTo(0, document.documentElement.scrollHeight);
const nav = document.querySelector('nav.contents').getBoundingClientRect();
document.body.insertAdjacentHTML('beforeend', '<pre id="nav-check">' + JSON.stringify(
  {top: nav.top, bottom: nav.bottom, scrolled: window.scrollY, viewport: window.innerHeight,
   tables: document.querySelectorAll('details.table').length,
   open: document.querySelectorAll('details.table[open]').length}) + '</pre>');
</script>"""


def small_results(tmp_path):
    """Two real sweeps: a stability sweep (figures) and a calibration (Table 2, a table)."""
    dirs = []
    for data in (
        {"name": "fig08-small", "study": "stability", "reproduces": ["fig08"],
         "sweep": {"step_angle": [0.12, 0.24], "radius": [0.0, 0.4, 0.8, 1.0]}},
        {"name": "fig09-small", "study": "stability", "reproduces": ["fig09"], "sweep": {"radius": [0.0, 0.5, 0.8, 1.0, 1.2]}},
        {"name": "table02-small", "study": "calibration", "reproduces": ["table02"], "sweep": {"radius": [0.0, 0.4, 0.8]}},
    ):
        result = run_sweep(parse_config(data), tmp_path / "out", workers=1, progress=False)
        dirs.append(result.out_dir)
    return dirs


def test_report_renders_in_headless_chromium(tmp_path):
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed: .ci/run should have installed it")
        pytest.skip("chromium not installed (CI installs it)")
    html = build_report(small_results(tmp_path), tmp_path / "report.html")
    text = html.read_text(encoding="utf-8")
    n_figures = text.count("<svg")
    assert n_figures >= 2
    probe = tmp_path / "probe.html"
    probe.write_text(text.replace("</body>", CHECKER + "</body>"), encoding="utf-8")
    done = subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         f"--user-data-dir={tmp_path / 'profile'}", "--enable-logging=stderr", "--v=0",
         "--virtual-time-budget=5000", "--window-size=1400,1000", "--dump-dom", probe.as_uri()],
        capture_output=True, text=True, timeout=120,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    # the last match: the first is the checker's own source text
    found = re.findall(r'<pre id="svg-check">(\[.*?\])</pre>', done.stdout, re.S)
    assert found, "the page did not run to its end"
    sizes = json.loads(found[-1])
    assert len(sizes) == n_figures
    for width, height, paths in sizes:
        assert width > 100 and height > 50 and paths > 0  # laid out, and something drawn in it
    nav = json.loads(re.findall(r'<pre id="nav-check">(\{.*?\})</pre>', done.stdout, re.S)[-1])
    assert nav["scrolled"] > 2 * nav["viewport"], nav  # the page is long enough to scroll away...
    assert nav["top"] == 0 and nav["bottom"] > 0, nav  # ...and the contents are still at the top of the view
    assert nav["tables"] == 3 and nav["open"] == 0, nav  # each study's tables folded under its figures
    console = [line for line in done.stderr.splitlines() if "CONSOLE" in line]
    assert not console, console
    assert "net::ERR" not in done.stderr  # nothing tried to load from anywhere
