"""The report's performance section, read from make bench's bench.json."""

import json

from arcstudy.report import build_report
from arcstudy.report.build import performance_section
from arcstudy.sweep import parse_config, run_sweep


def test_performance_section_from_bench_json(tmp_path):
    bench = tmp_path / "bench.json"
    bench.write_text(json.dumps({
        "machine": {"date": "2026-12-14", "cpu_count": 2, "python": "3.11.7"},
        "real_time_factor": 483.2, "rhs_us": 0.5, "parallel_efficiency_2_workers": 0.78,
        "targets": {"real_time_factor": ">= 100", "parallel_efficiency_2_workers": ">= 0.8"},
        "targets_met": {"real_time_factor": True, "parallel_efficiency_2_workers": False},
    }))
    table = performance_section(bench)["table"]
    assert list(table["figure"]) == ["real_time_factor", "rhs_us", "parallel_efficiency_2_workers"]
    assert list(table["met"]) == ["yes", "—", "no"]
    assert table.loc[table["figure"] == "rhs_us", "measured"].item() == "0.5 µs"
    assert performance_section(tmp_path / "absent.json") == {}

    result = run_sweep(parse_config({"name": "tiny", "study": "stability", "sweep": {"radius": [0.0, 0.5]}}),
                       tmp_path / "out", progress=False)
    with_bench = build_report([result.out_dir], tmp_path / "a.html", bench=bench).read_text()
    without = build_report([result.out_dir], tmp_path / "b.html").read_text()
    assert 'id="performance"' in with_bench and "483.2" in with_bench
    assert "Performance" not in without
