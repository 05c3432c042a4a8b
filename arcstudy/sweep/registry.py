"""The kinds of study a config can name, the tables each writes, and how to run one point.

A study is a function ``run(robot, gait, options) -> {table: [row, ...]}`` that maps one point of a
sweep to rows of its declared tables; every row has ``status`` (``"ok"`` or a named physical
outcome). A table with many rows may come as columns instead (a mapping of equal-length arrays, a
single value standing for every row, or a pyarrow Table / RecordBatch): the runner checks them
column-wise against the declaration and writes them without a dict per row. Each table is declared once as an ``arcstudy.declare.Table`` (the built-in ones in the
physics-free ``arcstudy.studies.tables``): the runner checks every row against it, the store writes
it with that explicit schema, ``arcstudy schema`` documents it. The sweep layer owns everything else
(configs, expansion, parallel running, resume, storage).

Adding a study kind is one entry in ``STUDIES``: a ``LazyStudy`` naming its module (imported on
first call, so ``arcstudy --help`` and ``validate`` never import the physics), its tables and, if it
takes options, a pydantic model for its config section::

    "energy": _spec("energy", options.EnergyOptions, [tables.ENERGY],
                    "Actuator work per cyclic step (Fig 12)."),

Tests and plug-ins can register more studies without editing this file: the environment variable
``ARCSTUDY_EXTRA_STUDIES`` holds comma-separated ``module:attr`` references, each naming a
``StudySpec`` or a mapping ``name -> StudySpec``. It is read again whenever it changes, so a worker
process that inherits the variable sees the same studies as its parent.
"""

from __future__ import annotations

import importlib
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel

from arcstudy.declare import Table
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.studies import passive as passive_study  # its table only: the physics loads per point
from arcstudy.studies import optimize_tables, rough_ground_tables, soft_contact_tables, tables
from arcstudy.sweep import options, soft_contact_options

#: Signature of a study's point function: (robot, gait, options or None) -> {table: [row, ...]}.
RunPoint = Callable[[RobotParams, GaitParams, Any], Mapping[str, Any]]

EXTRA_STUDIES_ENV = "ARCSTUDY_EXTRA_STUDIES"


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
    warm_up : str or None
        ``"module:function"`` that compiles (or loads) the study's numba kernels; the runner calls it
        once before starting workers, so that cold workers do not each compile them.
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
        tables over the whole sweep (the optimize study's decision), made from the staged tables
        after the sweep and published with them; each is declared in ``tables`` and no point
        returns it.
    """

    name: str
    table: str
    run: RunPoint
    options_section: str | None = None
    options_model: type[BaseModel] | None = None
    solver_module: str | None = None
    description: str = ""
    tables: tuple[Table | str, ...] = ()
    warm_up: str | None = None
    run_batch: Callable[..., Mapping[str, Any]] | None = None
    batch_refusal: Callable[[RobotParams, GaitParams], str | None] | None = None
    summarize: str | None = None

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


@dataclass(frozen=True)
class LazyStudy:
    """``arcstudy.studies.<module>.run_point(robot, gait, options)``, imported on first call.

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


def _no_slip_only(robot: RobotParams, gait: GaitParams) -> str | None:
    """The batched stability map solves the impact without slip: gait.friction must be null (inf)."""
    if math.isfinite(gait.friction):
        return (f"the batched map covers the no-slip impact only (gait.friction: null), this point has "
                f"friction {gait.friction:g}; set batched: false")
    return None


def _spec(name, options_model, declared, description, warm_up=None, summarize=None, run=None):
    first = declared[0].name if isinstance(declared[0], Table) else declared[0]
    return StudySpec(name=name, table=first, run=LazyStudy(run or name), options_section=name,
                     options_model=options_model, solver_module=f"arcstudy.studies.{name}",
                     description=description, tables=tuple(declared), warm_up=warm_up, summarize=summarize)


STUDIES: dict[str, StudySpec] = {
    "stability": StudySpec(
        name="stability",
        table="stability",
        run=LazyStudy("stability"),
        options_section="stability",
        options_model=options.StabilityOptions,
        solver_module="arcstudy.studies.stability",
        tables=(tables.STABILITY,),
        description="Analytic Poincaré map: delta_ss, delta_sigma, delta^2, V, xi_c, case, basin edge.",
        run_batch=LazyBatch("stability"),
        batch_refusal=_no_slip_only,
    ),
    "calibration": _spec("calibration", options.CalibrationOptions, [tables.CALIBRATION],
                         "Torso angle at impact that gives the cycle a target xi_c (Table 2)."),
    "profile": _spec("profile", options.ProfileOptions, [tables.PROFILE],
                     "delta_ss, V, I_sigma and xi over one step (Fig 7)."),
    "energy": _spec("energy", options.EnergyOptions, [tables.ENERGY],
                    "Actuator work per cyclic step, net and absolute, cost of transport (Fig 12)."),
    "com": _spec("com", options.ComOptions, [tables.COM, tables.COM_PATH],
                 "CoM path over a step and CoM velocity across the impact (Figs 5-6)."),
    "basin": _spec("basin", options.BasinOptions, [tables.BASIN, tables.BASIN_GRID, tables.BASIN_CHECKS],
                   "Basin of attraction: xi_min, xi_max, map iterations, simulation checks (Fig 10)."),
    "simulation": _spec("simulation", options.SimulationOptions, [tables.SIMULATION, tables.TRAJECTORY],
                        "Full-order hybrid simulation, step by step against the analytic map (Figs 3, 4, 11)."),
    "floquet": _spec("floquet", options.FloquetOptions, [tables.FLOQUET],
                     "Eigenvalues of the full-order step map at the cycle, against delta2."),
    "passive": _spec("passive", options.PassiveOptions, [passive_study.PASSIVE],
                     "Passive compass gait with arc feet on a slope: gait, speed and totter modes, basin.",
                     warm_up="arcstudy.analysis.passive:warm_up"),
    "optimize": _spec("optimize", options.OptimizeOptions, [*optimize_tables.TABLES, optimize_tables.DECISION, optimize_tables.RADIUS_SCORES],
                      "Optimised reference path under friction, force, clearance, torque and speed "
                      "limits, checked by the full simulation (issue 11); with require: the front of cost "
                      "against MFPT and the decision (issue 20).",
                      summarize="arcstudy.studies.optimize_front:summarize"),
    "step_height": _spec("step_height", options.StepHeightOptions, [rough_ground_tables.STEP_HEIGHT,
                                                                     rough_ground_tables.STEP_HEIGHT_EDGES],
                         "Largest single step down and up that the cycle survives (rough ground)."),
    "terrain": _spec("terrain", options.TerrainOptions,
                     [rough_ground_tables.TERRAIN, rough_ground_tables.TERRAIN_RUNS, rough_ground_tables.TERRAIN_SURVIVAL,
                      rough_ground_tables.TERRAIN_STEPS, rough_ground_tables.POLICY],
                     "Steps to a fall on random ground: Monte Carlo, Markov chain, gait sensitivity norm.",
                     run="terrain_controlled"),  # a controller list or a gait library first
    "soft_contact": _spec("soft_contact", soft_contact_options.SoftContactOptions, list(soft_contact_tables.TABLES),
                          "The same gait on MuJoCo's soft-contact plant: cycle, period, speed, delta2 (issue 24)."),
}

_extra_cache: tuple[str, dict[str, StudySpec]] = ("", {})


def _extra_studies() -> dict[str, StudySpec]:
    """Studies named by ``ARCSTUDY_EXTRA_STUDIES`` (cached per value of the variable)."""
    global _extra_cache
    value = os.environ.get(EXTRA_STUDIES_ENV, "").strip()
    if value == _extra_cache[0]:
        return _extra_cache[1]
    found: dict[str, StudySpec] = {}
    for reference in filter(None, (part.strip() for part in value.split(","))):
        module_name, _, attr = reference.partition(":")
        if not attr:
            raise ValueError(f"{EXTRA_STUDIES_ENV}: {reference!r} is not of the form module:attr")
        target = getattr(importlib.import_module(module_name), attr)
        specs = [target] if isinstance(target, StudySpec) else list(dict(target).values())
        for spec in specs:
            if not isinstance(spec, StudySpec):
                raise TypeError(f"{EXTRA_STUDIES_ENV}: {reference!r} holds {type(spec).__name__}, not StudySpec")
            found[spec.name] = spec
    _extra_cache = (value, found)
    return found


def available_studies() -> dict[str, StudySpec]:
    """All registered studies: the built-in ones, then those from ``ARCSTUDY_EXTRA_STUDIES``."""
    return {**STUDIES, **_extra_studies()}


def get_study(name: str) -> StudySpec:
    """The study called ``name``; ``KeyError`` naming the known ones if there is none."""
    studies = available_studies()
    try:
        return studies[name]
    except KeyError:
        raise KeyError(f"unknown study {name!r}; expected one of: {', '.join(sorted(studies))}") from None
