"""Columns instead of row dicts (issue 13): a study may hand the runner arrays or Arrow tables;
they are checked column-wise with the guarantees of ``Table.conform`` and give the same table as
rows do. Batched studies: ``run_batch`` for chunks of points, point by point when it raises."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from arcstudy.declare import RowSchemaError, table_of
from arcstudy.sweep import runner
from arcstudy.sweep.config import ConfigError, coordinate_columns, expand, parse_config
from arcstudy.sweep.runner import ERROR_STATUS, run_point_tables, run_sweep
from arcstudy.sweep.store import PartStore

RADII = [0.0, 0.1, 0.2, 0.3, 0.4, 0.9]


def _config(study, **extra):
    return parse_config({"study": study, "sweep": {"radius": RADII, "step_angle": [0.12, 0.24]}, **extra},
                        default_name=study)


def test_columns_give_the_table_rows_give(tmp_path, fake_studies):
    """The same values as row dicts and as columns (numpy, a scalar for every row, an Arrow table,
    a NaN among floats, strings, bools): equal tables, dtypes included, error rows alike."""
    rows = run_sweep(_config("fake_rows"), tmp_path / "rows", progress=False)
    columns = run_sweep(_config("fake_columns"), tmp_path / "columns", progress=False)
    for name in ("fake", "series"):
        want = pd.read_parquet(rows.out_dir / f"{name}.parquet")
        got = pd.read_parquet(columns.out_dir / f"{name}.parquet")
        pd.testing.assert_frame_equal(got, want, check_exact=True)
    series = pd.read_parquet(columns.out_dir / "series.parquet")
    assert len(series) == 40 * (len(RADII) - 1) * 2 and series["y"].isna().sum() == (len(RADII) - 1) * 2
    assert rows.status_counts == columns.status_counts and columns.errors == 2  # FAIL_RADIUS, both step angles


TABLE = table_of("t", "test", ("x", "float64", "m", "a float"), ("n", "int64", "-", "an int"),
                 ("s", "string", "-", "a string"), ("b", "bool", "-", "a bool"))


@pytest.mark.parametrize("columns, message", [
    ({"x": [1.0, 2.0]}, "no 'status'"),
    ({"x": [1.0, 2.0], "z": [1, 2], "status": "ok"}, "undeclared columns ['z']"),
    ({"x": [1.0, 2.0], "n": [1, 2, 3], "status": "ok"}, "unequal lengths"),
    ({"x": 1.0, "status": "ok"}, "no column is an array"),
    ({"x": ["a", "b"], "status": "ok"}, "column 'x' is float64"),
    ({"n": [1.5, 2.0], "status": "ok"}, "column 'n' is int64"),
    ({"b": [1, 0], "status": "ok"}, "column 'b' is bool"),
    ({"s": [1, 2], "status": "ok"}, "column 's' is string"),
    ({"x": np.zeros((2, 2)), "status": "ok"}, "1-d array"),
])
def test_columns_that_break_the_declaration_are_refused(columns, message):
    with pytest.raises(RowSchemaError, match=message.replace("[", r"\[").replace("]", r"\]")):
        TABLE.conform_columns(columns)


def test_columns_are_coerced_to_their_declared_dtypes():
    import pyarrow as pa

    n, values = TABLE.conform_columns({"x": np.array([1, 2], np.int32), "n": [3.0, 4.0], "s": np.array(["a", "b"]),
                                       "b": pa.array([True, None]), "status": "ok"})
    assert n == 2 and values["x"].dtype == np.float64 and values["n"].tolist() == [3, 4]
    assert values["s"].tolist() == ["a", "b"] and values["status"].tolist() == ["ok", "ok"]
    assert values["b"].type == pa.bool_() and values["b"].null_count == 1 and values["error"] is None


def test_a_study_whose_columns_break_the_declaration_gets_an_error_row(fake_studies):
    def broken(robot, gait, options=None):
        return {"fake": {"value": [1.0, 2.0], "typo": [0, 1], "status": "ok"}}

    config = _config("fake_columns")
    record = run_point_tables(replace(config.spec, run=broken), None, expand(config)[0])
    assert record["status"] == ERROR_STATUS and "undeclared columns ['typo']" in record["tables"]["fake"][0]["error"]


def test_a_batched_study_runs_chunks_and_falls_back_point_by_point(tmp_path, fake_studies, monkeypatch):
    """The batch raises on the chunk holding FAIL_RADIUS: that chunk runs point by point, and only
    that point is an error row; the table equals the point-by-point study's."""
    log = tmp_path / "calls.log"
    monkeypatch.setenv("ARCSTUDY_FAKE_LOG", str(log))
    monkeypatch.setattr(runner, "BATCH_CHUNK", 4)
    batched = run_sweep(_config("fake_batched"), tmp_path / "batched", progress=False, batch_size=12)
    per_point = run_sweep(_config("fake_batched", fake_batched={"batched": False}), tmp_path / "plain", progress=False)
    pd.testing.assert_frame_equal(batched.read_table(), per_point.read_table(), check_exact=True)
    assert batched.errors == 2 and batched.read_table().query("status == 'error'")["radius"].tolist() == [0.3, 0.3]
    calls = log.read_text().splitlines()
    assert sum(line.startswith("batch") for line in calls) == 3  # chunks of 4 points: 0-3, 4-7 (raises), 8-11


def test_batched_stability_equals_the_point_by_point_map(tmp_path, monkeypatch):
    """``stability: {batched: true}`` in a sweep: the table of the per-point route to round-off
    (1e-9 relative, tests/test_stability_batch.py for why), strings and statuses equal; and the
    batch really ran (no silent fall-back to the points one by one)."""
    batches = []
    conform = runner.conform_batch
    monkeypatch.setattr(runner, "conform_batch", lambda result, spec, points: batches.append(len(points))
                        or conform(result, spec, points))
    sweep = {"radius": [0.0, 0.4, 0.8, 1.2], "step_angle": [0.05, 0.24, 0.5], "torso_angle": [-0.3, 0.0, 0.2]}
    gait = {"final_slopes": [-2.0, 0.0, 0.0, 0.0]}  # steep: some impacts inadmissible, some lift the trailing foot
    plain = run_sweep(parse_config({"study": "stability", "gait": gait, "sweep": sweep}, default_name="plain"),
                      tmp_path, progress=False)
    batched = run_sweep(parse_config({"study": "stability", "gait": gait, "stability": {"batched": True},
                                      "sweep": sweep}, default_name="batched"), tmp_path, progress=False, batch_size=12)
    want, got = plain.read_table(), batched.read_table()
    assert sum(batches) == batched.points == 36
    assert list(got.columns) == list(want.columns) and (got.dtypes == want.dtypes).all()
    assert set(want["status"]) >= {"ok", "impact_inadmissible"} and set(want["impact_case"]) >= {"both_stay", "lift_off"}
    for name in want.columns:
        a, b = want[name], got[name]
        if a.dtype.kind == "f" and not name.startswith("friction_"):
            scale = np.maximum(np.abs(a), 1e-6 if name != "th3_crest" else 1.0)
            tol = 1e-9 / np.maximum(1e-3, np.abs(1 - want["delta2"].fillna(0))) if name == "xi_c" else 1e-9
            close = ((a - b).abs() <= tol * scale) | (a.isna() & b.isna()) | (a == b)
            assert close.all(), name
        elif a.dtype.kind != "f":
            assert a.equals(b), name


@pytest.mark.parametrize("extra, message", [
    ({"gait": {"friction": 0.8}}, "no-slip impact only"),
    ({"stability": {"batched": True, "limits": True}}, "limits along the stance need batched: false"),
])
def test_batched_stability_refuses_what_it_does_not_compute(extra, message):
    data = {"study": "stability", "stability": {"batched": True}, "sweep": {"radius": [0.2, 0.5]}, **extra}
    if "stability" in extra:
        data["stability"] = extra["stability"]
    with pytest.raises(ConfigError, match=message):
        expand(parse_config(data, default_name="refused"))


def test_a_point_committed_twice_is_written_once(tmp_path, fake_studies):
    """A batch dask runs again after losing its worker commits its points a second time (other part
    boundaries): the final table holds each point once, equal to a clean run's."""
    config = _config("fake_columns")
    spec, points, coords = config.spec, expand(config), coordinate_columns(config)
    records = [run_point_tables(spec, None, point) for point in points]
    store = PartStore(tmp_path / "twice")
    tables = [(name, spec.declaration(name)) for name in spec.table_names()]
    for chunk in ([0, 1, 2, 3], [2, 3, 4, 5, 6], list(range(6, 12)), [5, 6, 7]):
        store.write_part([records[i] for i in chunk], tables, coords)
    clean = run_sweep(config, tmp_path / "clean", progress=False)
    for name in ("fake", "series"):
        store.stream_table(tmp_path / "twice" / f"{name}.parquet", name, spec.declaration(name), coords, {})
        got = pd.read_parquet(tmp_path / "twice" / f"{name}.parquet")
        pd.testing.assert_frame_equal(got, pd.read_parquet(clean.out_dir / f"{name}.parquet"), check_exact=True)
    assert math.isfinite(len(store.load_index()))


def test_an_interrupted_batched_sweep_resumes_to_the_clean_table(tmp_path, fake_studies, monkeypatch):
    """Ctrl-C inside a batch (at radius 0.4): the chunks finished before it are committed, the
    rerun computes only the rest, and the table equals a clean run's."""
    monkeypatch.setattr(runner, "BATCH_CHUNK", 2)
    monkeypatch.setattr(runner, "COMMIT_SECONDS", 0.0)  # a part after every chunk
    monkeypatch.setenv("ARCSTUDY_FAKE_INTERRUPT", "0.4")
    config = _config("fake_batched")
    with pytest.raises(runner.SweepInterrupted) as caught:
        run_sweep(config, tmp_path, progress=False, batch_size=12)
    assert 0 < caught.value.done < len(RADII) * 2
    monkeypatch.delenv("ARCSTUDY_FAKE_INTERRUPT")
    resumed = run_sweep(config, tmp_path, progress=False, batch_size=12)
    assert (resumed.resumed, resumed.computed) == (caught.value.done, len(RADII) * 2 - caught.value.done)
    clean = run_sweep(config, tmp_path / "clean", progress=False)
    pd.testing.assert_frame_equal(resumed.read_table(), clean.read_table(), check_exact=True)
