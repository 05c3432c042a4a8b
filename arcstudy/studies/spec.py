"""What a study kind is: ``StudySpec``, the one object each study package exports as ``SPEC``.

A study package (``arcstudy/studies/<kind>/``) holds the study's options model (``options.py``), its
table declarations (``tables.py``), its point function (``point.py``: ``run_point``, with a batch
function ``run_batch`` where it has one, and ``SOLVER_SETTINGS``), and in ``__init__.py`` the
``SPEC`` that ties them together: the name a config gives as ``study:``, the tables, the compiled
kernels its simulations need, the tables made over the whole sweep. The package's ``__init__`` and
``options``/``tables`` modules import no physics, so the sweep layer (which lists the packages in
``arcstudy.sweep.registry``), ``arcstudy --help`` and ``validate`` stay quick; the point function
is imported by name (``LazyStudy``) in the process that runs a point.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel

from ..declare import Table
from ..model.params import GaitParams, RobotParams

#: Signature of a study's point function: (robot, gait, options or None) -> {table: [row, ...]}.
RunPoint = Callable[[RobotParams, GaitParams, Any], Mapping[str, Any]]

#: The compiled entry point of the fast simulator that a simulating study needs (its ``Simulator.run``
#: is the compiled step loop; every other entry point compiles on its first call).
SIMULATOR_KERNELS = ("run_steps",)

#: The paper's items any study's folder may reproduce: Table 1, the robot's parameters, read from the
#: config alone.
REPRODUCED_BY_ANY_STUDY = ("table01",)


@dataclass(frozen=True)
class StudySpec:
    """How the sweep layer runs one kind of study.

    Parameters
    ----------
    name : str
        The value of ``study:`` in a config.
    table : str
        Stem of the parquet file of its main table (``OUT/<name>/<table>.parquet``).
    run : callable
        ``run(robot, gait, options) -> {table: [row, ...]}``; a module-level function or a
        ``LazyStudy``, so that it pickles by reference into worker processes.
    options_section : str or None
        Name of the config section holding this study's options (``simulation:``), if any.
    options_model : type of pydantic.BaseModel or None
        Model validating that section (``extra="forbid"``, units in descriptions). When given, the
        section is optional and defaults to the model's defaults.
    solver_module : str or None
        Module whose optional ``SOLVER_SETTINGS`` dict (quadrature nodes, tolerances…) is recorded
        in the provenance of every table.
    description : str
        One line for ``arcstudy schema``.
    tables : tuple of Table (or str)
        The declarations of every table the study writes, its main one first (the first row of
        the main table carries the point's status). A bare name (a study not yet declared) is
        written with the columns its rows happen to have, unchecked.
    kernels : tuple of str
        Entry points of the compiled simulator (``arcstudy.sim.compile``) that the study's
        simulations call when its options say ``engine: fast``; compiled (or loaded) once before
        the workers start (``warm``). Empty for a study that simulates nothing (an analytic one).
    warm_up : str or None
        ``"module:function"`` that compiles (or loads) any other numba kernels of the study (the
        passive walker's); called by ``warm`` once before starting workers, so that cold workers do
        not each compile them.
    run_batch : callable or None
        ``run_batch([(robot, gait), ...], options) -> {table: columns}``: many points in one call
        (a ``LazyBatch``), used by the runner for chunks of points when the study's options say
        ``batched: true``. Each table's columns carry ``batch_index``, the position in the chunk of
        the point a row belongs to (non-decreasing; every point has a main-table row). If the call
        raises or breaks the declaration, the runner runs the chunk point by point instead.
    batch_refusal : callable or None
        ``batch_refusal(robot, gait) -> str or None``: why a point cannot take the batched route
        (physics-free; checked when the config is expanded, so a refusal is a config error).
    summarize : str or None
        ``"module:function"``, ``function({table: parquet file}, options) -> {table: DataFrame}``:
        the derived tables, over the whole sweep (the optimize study's decision), made from the
        staged tables after the sweep and published with them; each is declared in ``tables`` and
        no point returns it.
    reproduces : tuple of str
        The paper's figures and tables this study's tables can reproduce (``("fig08", "fig09")``,
        numbered with two digits); a config says which of them it does in its ``reproduces:`` key,
        which is validated against these (and ``REPRODUCED_BY_ANY_STUDY``). The report draws a
        paper figure for a folder only when its config names it.
    """

    name: str
    table: str
    run: RunPoint
    options_section: str | None = None
    options_model: type[BaseModel] | None = None
    solver_module: str | None = None
    description: str = ""
    tables: tuple[Table | str, ...] = ()
    kernels: tuple[str, ...] = ()
    warm_up: str | None = None
    run_batch: Callable[..., Mapping[str, Any]] | None = None
    batch_refusal: Callable[[RobotParams, GaitParams], str | None] | None = None
    summarize: str | None = None
    reproduces: tuple[str, ...] = ()

    def batched(self, options: Any) -> bool:
        """Whether the runner evaluates chunks of points with ``run_batch`` (``batched: true``)."""
        return self.run_batch is not None and bool(getattr(options, "batched", False))

    def table_names(self) -> tuple[str, ...]:
        """Every table the study writes; the first is its main one (one status per point)."""
        return tuple(t.name if isinstance(t, Table) else t for t in self.tables) or (self.table,)

    def declaration(self, table: str) -> Table | None:
        """The declared ``Table`` called ``table``, or None for an undeclared one."""
        return next((t for t in self.tables if isinstance(t, Table) and t.name == table), None)

    def solver_settings(self) -> dict:
        """The study module's ``SOLVER_SETTINGS`` (a dict; ``{}`` when absent)."""
        if self.solver_module is None:
            return {}
        module = importlib.import_module(self.solver_module)
        return dict(getattr(module, "SOLVER_SETTINGS", {}) or {})

    def needed_kernels(self, options: Any) -> tuple[str, ...]:
        """The compiled simulator's entry points that points of these options call: ``kernels``
        when the options choose the fast engine, else none."""
        return self.kernels if getattr(options, "engine", None) == "fast" else ()

    def loads_without_compiling(self, options: Any) -> bool:
        """Whether a worker would only load this study's kernels: the cache holds
        ``needed_kernels(options)`` compiled (~0.05 s to tell, without importing the study), and the
        study has no warm-up function of its own."""
        if self.warm_up:
            return False
        kernels = self.needed_kernels(options)
        if not kernels:
            return True
        from ..sim.compile import is_compiled  # numba: only for a study that simulates

        return is_compiled(kernels)

    def warm(self, options: Any, workers: int = 1) -> None:
        """Compile (or load) the numba kernels the study's points will call, once in this process
        rather than in every cold worker: ``needed_kernels(options)``, then ``warm_up``.

        With several workers and those kernels compiled in the cache already, this process (which
        runs no point) does not load them: each worker loads them anyway, and loading them here
        too cost ~2 s of CPU before the workers could start, at every sweep and every resume.
        """
        kernels = self.needed_kernels(options)
        if kernels:
            from ..sim.compile import is_compiled, warm_up  # numba: only for a study that simulates

            if workers == 1 or not is_compiled(kernels):
                warm_up(kernels)
        if self.warm_up:
            module, _, function = self.warm_up.partition(":")
            getattr(importlib.import_module(module), function)()


@dataclass(frozen=True)
class LazyStudy:
    """``arcstudy.studies.<module>.run_point(robot, gait, options)``, imported on first call
    (``module`` is relative to ``arcstudy.studies``: ``"stability.point"``).

    A frozen dataclass pickles by value (just the module name), so worker processes import the
    physics themselves, and ``arcstudy --help`` and ``validate`` never do.
    """

    module: str

    def __call__(self, robot: RobotParams, gait: GaitParams, options: Any = None) -> Mapping[str, list]:
        return importlib.import_module(f"arcstudy.studies.{self.module}").run_point(robot, gait, options)


@dataclass(frozen=True)
class LazyBatch:
    """``arcstudy.studies.<module>.run_batch(pairs, options)``, imported on first call (pickles by name)."""

    module: str

    def __call__(self, pairs: list, options: Any = None) -> Mapping[str, Any]:
        return importlib.import_module(f"arcstudy.studies.{self.module}").run_batch(pairs, options)


def study(name: str, options_model: type[BaseModel] | None, tables, description: str, *,
          point: str = "point", **fields) -> StudySpec:
    """The spec of the built-in study package ``arcstudy.studies.<name>``: its point function is
    ``<name>.<point>.run_point`` (``SOLVER_SETTINGS`` in the same module), its options the
    ``<name>:`` section, its main table the first of ``tables``; ``fields``: any other
    ``StudySpec`` field (``kernels``, ``summarize``, ``run_batch``...)."""
    tables = tuple(tables)
    first = tables[0].name if isinstance(tables[0], Table) else tables[0]
    return StudySpec(name=name, table=first, run=LazyStudy(f"{name}.{point}"),
                     options_section=name if options_model is not None else None,
                     options_model=options_model, solver_module=f"arcstudy.studies.{name}.{point}",
                     description=description, tables=tables, **fields)
