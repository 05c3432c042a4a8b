"""The config reference (``docs/config.md``), generated from the pydantic models.

Run ``arcstudy schema`` (or ``make docs``) after changing a model; a test checks the committed file
is up to date.
"""

from __future__ import annotations

import math
import types
import typing
from collections.abc import Iterator

import annotated_types
from pydantic import AllowInfNan, BaseModel
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

from arcstudy.sweep.config import (
    MAX_POINTS,
    SWEEP_KEYS,
    ExperimentConfig,
    GaitConfig,
    RobotConfig,
    RunConfig,
    SweepRange,
    option_sweep_keys,
)
from arcstudy.studies.options import ControlOptions
from arcstudy.studies.spec import REPRODUCED_BY_ANY_STUDY
from arcstudy.sweep.registry import available_studies

_BOUNDS = ((annotated_types.Gt, "gt", ">"), (annotated_types.Ge, "ge", ">="),
           (annotated_types.Lt, "lt", "<"), (annotated_types.Le, "le", "<="))


def _type_name(annotation) -> str:
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin in (typing.Union, types.UnionType):
        names = [_type_name(arg) for arg in args if arg is not type(None)]
        return " or ".join(names) + (" or null" if type(None) in args else "")
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"list of {_type_name(args[0])}"
        if len(set(args)) == 1:
            return f"list of {len(args)} {_type_name(args[0])}s"
        return "list"
    if origin is typing.Annotated:
        return _type_name(args[0])
    if origin is typing.Literal:
        return " or ".join(f"`{value}`" for value in args)
    return {float: "float", int: "int", str: "string", bool: "bool"}.get(annotation, getattr(annotation, "__name__", str(annotation)))


def _number(value) -> str:
    if isinstance(value, float) and math.isinf(value):
        return ".inf" if value > 0 else "-.inf"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _exact(value) -> str:
    return _number(value) if isinstance(value, float) and math.isinf(value) else repr(value)


def _range(info: FieldInfo) -> str:
    parts = []
    finite = False
    items = list(info.metadata)
    for member in typing.get_args(info.annotation):  # a number's bounds in `float or paper`
        if typing.get_origin(member) is typing.Annotated and typing.get_args(member)[0] is float:
            for extra in typing.get_args(member)[1:]:
                items += getattr(extra, "metadata", [extra])
    for item in items:
        if isinstance(item, AllowInfNan):
            finite = not item.allow_inf_nan
        for kind, attr, symbol in _BOUNDS:
            if isinstance(item, kind):
                parts.append(f"{symbol} {_number(getattr(item, attr))}")
        pattern = getattr(item, "pattern", None)
        if pattern:
            parts.append(f"matches `{pattern}`")
    if _type_name(info.annotation) in ("float",) and not finite:
        parts.append(".inf allowed")
    return ", ".join(dict.fromkeys(parts))


def _default(info: FieldInfo) -> str:
    if info.default is PydanticUndefined and info.default_factory is None:
        return "required"
    if info.default is PydanticUndefined:
        return ""
    if isinstance(info.default, tuple):
        return "[" + ", ".join(_exact(v) for v in info.default) + "]"
    if info.default is None:
        return "null"
    return _exact(info.default)


def _rows(model: type[BaseModel], prefix: str) -> Iterator[tuple[str, str, str, str, str]]:
    for name, info in model.model_fields.items():
        if info.exclude:  # set from elsewhere (a walking study's control: the top-level section)
            continue
        annotation = info.annotation
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            yield from _rows(annotation, f"{prefix}{name}.")
            continue
        yield f"`{prefix}{name}`", _type_name(annotation), _default(info), _range(info), info.description or ""
        # an optional section (``Model | None``): its own row, then its keys
        for arg in typing.get_args(annotation):
            if isinstance(arg, type) and issubclass(arg, BaseModel):
                yield from _rows(arg, f"{prefix}{name}.")


def _table(rows) -> list[str]:
    lines = ["| key | type | default | range | description |", "|---|---|---|---|---|"]
    lines += ["| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |" for row in rows]
    return lines


def schema_markdown(studies: dict | None = None) -> str:
    """The documented config keys as Markdown: key path, type, default, range, description [unit].

    Parameters
    ----------
    studies : mapping name -> StudySpec, optional
        Default: every registered study.
    """
    studies = available_studies() if studies is None else studies
    top = ExperimentConfig.model_fields
    lines = [
        "# Config reference",
        "",
        "Generated by `arcstudy schema` from the pydantic models in `arcstudy/sweep/config.py`;",
        "do not edit by hand (`make docs` rewrites it).",
        "",
        "A config is one YAML mapping. Only `study` is required; every other key has a default.",
        "Unknown keys are errors, anywhere. Numbers must be numbers (`0.5`, `1e-5`), not strings.",
        "Units are in brackets; angles are in radians.",
        "",
        "## Top level",
        "",
        *_table([
            ("`name`", "string", "the file's stem", _range(top["name"]), top["name"].description),
            ("`study`", "string", "required", "one of: " + ", ".join(f"`{s}`" for s in sorted(studies)),
             top["study"].description),
            ("`reproduces`", "list of string", "[] (none)", "its study's paper items (Studies, below)",
             top["reproduces"].description),
            ("`robot`", "mapping", "", "", "the machine (below)"),
            ("`gait`", "mapping", "", "", "the gait and contact model (below)"),
            ("`sweep`", "mapping", "{} (one point)", "", "swept keys (below)"),
            ("`run`", "mapping", "", "", "how to run (below)"),
            ("`control`", "mapping", "null (the designed path)", "", "step-to-step control of the walking "
             "studies (below)"),
        ]),
        "",
        "## robot",
        "",
        *_table(_rows(RobotConfig, "robot.")),
        "",
        "## gait",
        "",
        *_table(_rows(GaitConfig, "gait.")),
        "",
        "`gait: {path: {from: OUT/NAME/optimize.parquet, point: K}}` takes the gait of an optimize study's",
        "point K (the path relative to the config file; keys written beside `path` win). `robot.radius` and",
        "`robot.leg_length` are the optimum's unless the config states or sweeps them, and a calibrated study",
        "keeps the optimum's torso angle unless its section states `calibrate_xi` or `calibrate_speed`;",
        "the manifest's `composed_from.gait` records the table and point. On the command line:",
        "`--set gait.path={from: TABLE, point: K}` (or `--set gait.path.from=TABLE --set gait.path.point=K`),",
        "the path relative to the working directory.",
        "",
        "## run",
        "",
        "Not part of the science: excluded from the config hash. Command-line options override these.",
        "",
        *_table(_rows(RunConfig, "run.")),
        "",
        "## control",
        "",
        ControlOptions.__doc__.strip().replace("``", "`"),
        "",
        *_table(_rows(ControlOptions, "control.")),
        "",
        "## sweep",
        "",
        "Each key names one scalar of `robot` or `gait` (bare, as below, or with its section prefix,",
        "`robot.torso.mass`); its value is a non-empty list of values, or a range:",
        "",
        *_table(_rows(SweepRange, "sweep.<key>.")),
        "",
        "The points are the Cartesian product of the axes in the order written, the last key fastest;",
        f"each point is validated as a full config before anything runs (at most {MAX_POINTS:,} points).",
        "",
        "Sweepable keys: " + ", ".join(f"`{key}`" for key in SWEEP_KEYS) + ".",
        "",
        "## Studies",
        "",
        "| study | table | options section | reproduces | description |",
        "|---|---|---|---|---|",
        *[f"| `{spec.name}` | {', '.join(f'`{t}.parquet`' for t in spec.table_names())} | {f'`{spec.options_section}`' if spec.options_section else '—'} "
          f"| {', '.join(f'`{key}`' for key in spec.reproduces) or '—'} "
          f"| {spec.description} |" for spec in sorted(studies.values(), key=lambda s: s.name)],
        "",
        f"Any study may also reproduce {', '.join(f'`{key}`' for key in REPRODUCED_BY_ANY_STUDY)} (the robot's parameters).",
    ]
    for spec in sorted(studies.values(), key=lambda s: s.name):
        if spec.options_section and spec.options_model is not None:
            lines += ["", f"## {spec.options_section} (study `{spec.name}`)", "",
                      *_table(_rows(spec.options_model, f"{spec.options_section}."))]
            sweepable = option_sweep_keys(spec)
            if sweepable:
                lines += ["", f"With `study: {spec.name}` a sweep may also name: "
                          + ", ".join(f"`{key}`" for key in sweepable)
                          + f" (bare or as `{spec.options_section}.<key>`)."]
    lines += _tables_markdown(studies)
    return "\n".join(lines) + "\n"


def _tables_markdown(studies: dict) -> list[str]:
    """The declared columns of every table, as the store writes them (dtype and unit in the schema)."""
    lines = ["", "## Tables", "",
             "Every table starts with `point` (int64) and the sweep's coordinates (float64, named by",
             "their sweep key, with the unit above) and ends with `status` (string: `ok`, a named",
             "physical outcome, or `error` for a point that raised) and `error` (string: the exception).",
             "Each parquet file carries these units and descriptions in its field metadata."]
    for spec in sorted(studies.values(), key=lambda s: s.name):
        for name in spec.table_names():
            table = spec.declaration(name)
            if table is None:
                continue
            lines += ["", f"### `{name}.parquet` (study `{spec.name}`)", "", table.description + ".", "",
                      "| column | dtype | unit | description |", "|---|---|---|---|",
                      *(f"| `{c.name}` | {c.dtype} | {c.unit} | {c.description.replace('|', chr(92) + '|')} |"
                        for c in table.columns)]
    return lines
