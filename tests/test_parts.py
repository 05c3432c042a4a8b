"""Columnar parts: each worker commits Arrow IPC parts at least every COMMIT_SECONDS of work,
whatever the batch size, and the final table is streamed from them in point order, the same table
as a clean run's whatever the parts' order or interleaving, whether it is written as the parts come
(``TableStream``) or after the sweep."""

from __future__ import annotations

import pandas as pd
import pyarrow.parquet as pq
import pytest

from arcstudy.sweep import runner
from arcstudy.sweep.config import coordinate_columns, expand, parse_config
from arcstudy.sweep.runner import SweepInterrupted, run_point_tables, run_sweep
from arcstudy.sweep.store import PARTS_DIR, PartStore, TableStream


def _config(radii, name="parts"):
    return parse_config({"study": "fake", "sweep": {"radius": radii, "step_angle": [0.12, 0.24]}}, default_name=name)


def test_a_long_batch_is_committed_every_few_seconds_of_work(tmp_path, fake_studies, monkeypatch):
    """One batch of 10 points of 0.15 s, interrupted at its 9th point: commits every 0.4 s of work
    kept all the points before it, in several parts, though the batch never finished."""
    monkeypatch.setattr(runner, "COMMIT_SECONDS", 0.4)
    monkeypatch.setenv("ARCSTUDY_FAKE_SLEEP", "0.15")
    monkeypatch.setenv("ARCSTUDY_FAKE_INTERRUPT", "0.4")
    config = _config([0.0, 0.1, 0.2, 0.4, 0.5], name="long")
    with pytest.raises(SweepInterrupted) as caught:
        run_sweep(config, tmp_path, batch_size=10, progress=False)
    parts_dir = tmp_path / "long" / PARTS_DIR
    index_files = sorted(parts_dir.glob("part-*.json"))
    # points 0..5 precede radius 0.4; 0.15 s each -> a commit every 3 points
    assert caught.value.done == 6 and len(index_files) >= 2
    assert {p.name.split(".")[1] for p in parts_dir.glob("part-*.arrow")} == {"fake"}

    monkeypatch.delenv("ARCSTUDY_FAKE_INTERRUPT")
    monkeypatch.delenv("ARCSTUDY_FAKE_SLEEP")
    resumed = run_sweep(config, tmp_path, batch_size=10, progress=False)
    assert (resumed.resumed, resumed.computed) == (6, 4)
    clean = run_sweep(config, tmp_path / "clean", progress=False)
    pd.testing.assert_frame_equal(resumed.read_table(), clean.read_table())


def test_interleaved_parts_stream_in_point_order(tmp_path, fake_studies):
    """Parts whose point ranges interleave (as a resume after out-of-order batches leaves them)."""
    config = _config([0.0, 0.1, 0.2, 0.4])
    spec, points = config.spec, expand(config)
    coords = coordinate_columns(config)
    records = [run_point_tables(spec, None, point) for point in points]
    store = PartStore(tmp_path / "manual")
    tables = [(name, spec.declaration(name)) for name in spec.table_names()]
    for chunk in ([5, 7], [0, 3, 6], [1, 2], [4]):
        store.write_part([records[i] for i in chunk], tables, coords)
    store.stream_table(tmp_path / "manual" / "fake.parquet", "fake", spec.declaration("fake"), coords, {"x": 1})
    streamed = pd.read_parquet(tmp_path / "manual" / "fake.parquet")
    assert streamed["point"].tolist() == list(range(8))

    clean = run_sweep(config, tmp_path / "clean", progress=False).read_table()
    pd.testing.assert_frame_equal(streamed, clean)
    assert pq.read_schema(tmp_path / "manual" / "fake.parquet").field("radius").metadata[b"unit"] == b"m"


def test_a_part_without_its_index_does_not_count(tmp_path, fake_studies):
    """The index is written last: a parquet part whose index is missing (a crash between the two)
    is ignored, and its points are run again."""
    config = _config([0.0, 0.1], name="torn")
    spec, points = config.spec, expand(config)
    store = PartStore(tmp_path / "torn")
    index = store.write_part([run_point_tables(spec, None, p) for p in points[:2]],
                             [(n, spec.declaration(n)) for n in spec.table_names()], coordinate_columns(config))
    index.unlink()
    assert store.load_index() == {} and store.table_parts("fake") == []
    result = run_sweep(config, tmp_path, progress=False)
    assert (result.resumed, result.computed) == (0, 4)
    assert result.read_table()["point"].tolist() == [0, 1, 2, 3]


def _manual_parts(tmp_path, chunks, config):
    spec, points = config.spec, expand(config)
    coords = coordinate_columns(config)
    records = [run_point_tables(spec, None, point) for point in points]
    store = PartStore(tmp_path / "manual")
    tables = [(name, spec.declaration(name)) for name in spec.table_names()]
    for chunk in chunks:
        store.write_part([records[i] for i in chunk], tables, coords)
    return store, tables, coords


def test_a_table_streamed_as_the_parts_come_is_the_one_written_after_the_sweep(tmp_path, fake_studies):
    """Parts committed out of order (as two workers do): the stream appends each once the points
    before it are in, and gives the file stream_table writes from the same parts, row groups included."""
    config = _config([0.0, 0.1, 0.2, 0.4])
    store, tables, coords = _manual_parts(tmp_path, [[2, 3]], config)
    stream = TableStream(store, tables, coords, {"x": 1})
    stream.advance()
    assert stream.frontier == 0 and not stream.abandoned  # points 0-1 are missing: nothing written yet
    for chunk in ([0, 1], [6, 7], [4, 5]):
        store.write_part([run_point_tables(config.spec, None, expand(config)[i]) for i in chunk], tables, coords)
        stream.advance()
    assert stream.frontier == 8
    done = stream.finish(store.scan().parts, 8)
    streamed_file, rows = done["fake"]
    after, after_rows = store.stream_table(tmp_path / "after.parquet", "fake", config.spec.declaration("fake"),
                                           coords, {"x": 1})
    assert rows == after_rows == 8
    pd.testing.assert_frame_equal(pd.read_parquet(streamed_file), pd.read_parquet(after))
    assert pq.ParquetFile(streamed_file).metadata.num_row_groups == pq.ParquetFile(after).metadata.num_row_groups == 4
    assert pq.read_schema(streamed_file).metadata == pq.read_schema(after).metadata  # provenance, pandas' key


def test_parts_that_interleave_abandon_the_stream_and_leave_no_file(tmp_path, fake_studies):
    """Interleaved point ranges cannot be appended in order: the stream gives up, removes what it had
    written, and the table is then written after the sweep as before."""
    config = _config([0.0, 0.1, 0.2, 0.4])
    store, tables, coords = _manual_parts(tmp_path, [[0, 1], [2, 4], [3, 5]], config)
    stream = TableStream(store, tables, coords, {"x": 1})
    stream.advance()
    assert stream.abandoned and stream.finish(store.scan().parts, 6) is None
    assert not list((tmp_path / "manual").glob(".fake.parquet.*"))
