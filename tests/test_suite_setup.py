"""The suite's own set-up under pytest-xdist (D340): every worker warms every kernel set, a second
worker starts on other kernels than the first, and the heaviest files are queued first."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import conftest


def _order(monkeypatch, worker):
    if worker is None:
        monkeypatch.delenv("PYTEST_XDIST_WORKER", raising=False)
    else:
        monkeypatch.setenv("PYTEST_XDIST_WORKER", worker)
    return [name for name, _ in conftest._warm_up_steps()]


def test_each_worker_warms_everything_and_the_second_starts_elsewhere(monkeypatch):
    alone = _order(monkeypatch, None)
    assert alone == _order(monkeypatch, "gw0") == ["model_s", "fast_kernels_s", "passive_kernels_s"]
    second = _order(monkeypatch, "gw1")
    assert sorted(second) == sorted(alone)
    assert second[0] == "passive_kernels_s"  # compiled while the first worker holds the biped's lock
    assert second.index("model_s") < second.index("fast_kernels_s")


class _Item(SimpleNamespace):
    def get_closest_marker(self, name):
        return name if name in self.marks else None


def test_the_heaviest_files_are_queued_first_each_in_its_own_order():
    def items(name, fast, slow):
        path = Path(f"tests/{name}.py")
        return [_Item(path=path, name=f"{name}::fast{i}", marks=()) for i in range(fast)] + \
               [_Item(path=path, name=f"{name}::slow{i}", marks=("slow",)) for i in range(slow)]
    collected = items("test_a", 40, 0) + items("test_b", 2, 2) + items("test_c", 5, 0)
    config = SimpleNamespace(option=SimpleNamespace(numprocesses=2))
    conftest.pytest_collection_modifyitems(config, collected)
    assert [item.path.stem for item in collected] == ["test_b"] * 4 + ["test_a"] * 40 + ["test_c"] * 5
    assert [item.name for item in collected[:4]] == ["test_b::fast0", "test_b::fast1", "test_b::slow0", "test_b::slow1"]
    serial = items("test_a", 40, 0) + items("test_b", 2, 2)
    before = [item.name for item in serial]
    conftest.pytest_collection_modifyitems(SimpleNamespace(option=SimpleNamespace(numprocesses=None)), serial)
    assert [item.name for item in serial] == before  # without xdist the order is pytest's
