"""Experiment configs: YAML -> validated pydantic models -> a list of sweep points.

A config names a study, sets the robot and gait (every parameter has a default), and sweeps any
scalar of either over a list or a ``{start, stop, num}`` range. The sweep is the Cartesian product
of its axes, in the order the keys are written, last key fastest. Every point is validated as a
full config before anything runs, and every error names the file and the key path.

Example
-------
>>> config = load_config("configs/paper/fig09-stability.yaml")   # doctest: +SKIP
>>> points = expand(config)                                       # doctest: +SKIP
>>> points[3].coords, points[3].robot.radius                      # doctest: +SKIP
({'radius': 0.06}, 0.06)
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import math
import re
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import yaml
from pydantic import (
    AfterValidator,
    AllowInfNan,
    BaseModel,
    ConfigDict,
    Field,
    Strict,
    StringConstraints,
    ValidationError,
    create_model,
    model_validator,
)

from arcstudy.declare import Column, Param
from arcstudy.model.params import (
    GAIT,
    ROBOT,
    ROBOT_GROUPS,
    GaitParams,
    RobotParams,
    extra_coefficients_problem,
    gait_from_config,
    robot_from_config,
)
from arcstudy.studies.options import CONTROL_FIELD, LIBRARY_NAME, ControlOptions
from arcstudy.studies.spec import REPRODUCED_BY_ANY_STUDY
from arcstudy.sweep.registry import StudySpec, available_studies

#: A finite real number; YAML strings and booleans are refused rather than coerced.
Real = Annotated[float, Strict(), AllowInfNan(False)]
Count = Annotated[int, Strict()]
#: Also the name of the output folder, hence no path separators.
Name = Annotated[str, StringConstraints(pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*$", max_length=128)]

#: Refuse sweeps that are certainly typos (a million points of 50 ms is 14 CPU-hours).
MAX_POINTS = 1_000_000


class ConfigError(Exception):
    """An invalid config: the file, the key path and what was expected.

    Parameters
    ----------
    file : str or None
        The config file (as given by the user), or None for a config built in memory.
    key : str
        Dotted key path (``robot.torso.mass``, ``sweep.radius[2]``); ``""`` for the whole file.
    message : str
        What is wrong and what was expected.
    more : list of (key, message), optional
        Further errors found in the same file.
    """

    def __init__(self, file: str | None, key: str, message: str, more: Sequence[tuple[str, str]] = ()):
        self.file = file
        self.key = key
        self.message = message
        self.errors = [(key, message), *more]
        super().__init__(self.lines()[0])

    def lines(self) -> list[str]:
        """One ``<file>: <key path>: <message>`` line per error."""
        return [": ".join(part for part in (self.file, key, message) if part) for key, message in self.errors]

    def __str__(self) -> str:
        return "\n".join(self.lines())


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _checked_extra_coefficients(value: tuple) -> tuple:
    problem = extra_coefficients_problem(value)
    if problem is not None:
        raise ValueError(problem)
    return value


def _field(param: Param) -> tuple[Any, Any]:
    """(annotation, pydantic Field) of one declared parameter: its default, bounds, description [unit]."""
    description = f"{param.description} [{param.unit}]"
    if param.default == ():  # a list of per-output lists (gait.extra_coefficients), checked whole
        return (Annotated[tuple[tuple[Real, ...], ...], AfterValidator(_checked_extra_coefficients)],
                Field((), description=description))
    if isinstance(param.default, tuple):
        return tuple[(Real,) * len(param.default)], Field(tuple(param.default), description=description)
    if param.nullable:  # null stands for the declared default (friction: null = no limit)
        return Real | None, Field(None, description=description, **param.bounds())
    return Real, Field(param.default, description=description, **param.bounds())


def _section_model(name: str, params: tuple[Param, ...], groups: Mapping[str, str], doc: str) -> type[_Section]:
    """A strict pydantic section with one field per ``Param`` (dotted keys -> sub-sections), in order."""
    fields: dict[str, Any] = {}
    nested: dict[str, dict[str, Any]] = {}
    for param in params:
        head, _, rest = param.key.partition(".")
        if rest:
            if head not in fields:
                nested[head] = {}
                fields[head] = None  # keeps the place of the sub-section among the fields
            nested[head][rest] = _field(param)
        else:
            fields[head] = _field(param)
    for head, sub_fields in nested.items():
        sub = create_model(f"{head.capitalize()}Config", __base__=_Section, __module__=__name__,
                           __doc__=groups[head].capitalize() + ".", **sub_fields)
        globals()[sub.__name__] = sub  # TorsoConfig …: module attributes, so that they pickle
        fields[head] = (sub, Field(default_factory=sub, description=groups[head]))
    return create_model(name, __base__=_Section, __module__=__name__, __doc__=doc, **fields)


#: ``robot:`` and ``gait:``, generated from the declarations in ``arcstudy.model.params``.
RobotConfig = _section_model("RobotConfig", ROBOT, ROBOT_GROUPS,
                             "The machine; every default is ``RobotParams()``'s (docs/model.md §1).")
GaitConfig = _section_model("GaitConfig", GAIT, {},
                            "The reference path's design data (docs/model.md §3) and the contact model.")
RobotConfig.to_params = lambda self: robot_from_config(self.model_dump())
RobotConfig.to_params.__doc__ = "The physics' parameter object (``RobotParams``)."
GaitConfig.to_params = lambda self: gait_from_config(self.model_dump())
GaitConfig.to_params.__doc__ = "The physics' parameter object (``friction: null`` is its default, no limit)."


class RunConfig(_Section):
    """How to run (not part of the science: excluded from the config hash)."""

    workers: Count | None = Field(None, ge=1, description="worker processes [-]; `--workers` overrides; default 1")
    batch_size: Count | None = Field(
        None, ge=1, description="points per task and per part file [-]; `--batch-size` overrides; default automatic",
    )
    point_timeout: Annotated[float, AllowInfNan(False)] | None = Field(
        600.0, gt=0, description="seconds one point may run before it is stopped and becomes a row of status "
                                 "`timeout` (a result, exit 1) [s]; `--point-timeout` overrides; null for no limit",
    )


class SweepRange(_Section):
    """``num`` evenly spaced values from ``start`` to ``stop`` inclusive (``numpy.linspace``)."""

    start: Real = Field(description="first value [unit of the swept key]")
    stop: Real = Field(description="last value, >= start [unit of the swept key]")
    num: Count = Field(ge=1, le=MAX_POINTS, description="number of values [-]")

    @model_validator(mode="after")
    def _ordered(self) -> "SweepRange":
        if self.stop < self.start:
            raise ValueError(f"reversed range: stop ({self.stop}) < start ({self.start})")
        if self.num > 1 and self.stop == self.start:
            raise ValueError(f"empty range: start == stop ({self.start}) with num = {self.num} repeats one value")
        return self

    def values(self) -> list[float]:
        return [float(v) for v in np.linspace(self.start, self.stop, self.num)]


class ExperimentConfig(_Section):
    """A validated experiment: one study over the points of a sweep.

    ``sweep`` is already resolved: canonical keys (``radius``, ``torso.mass``) to the tuple of
    values, ranges expanded. Build one with ``load_config`` or ``parse_config``.
    """

    name: Name = Field(description="output folder OUT/<name>/ [-]; default: the config file's stem")
    study: str = Field(description="study kind, one of the registry's (`stability`) [-]")
    reproduces: tuple[str, ...] = Field(
        (), description="the paper's figures and tables this config reproduces (`[fig05, fig06]`), of those "
                        "its study can: the report draws them for its folder and places its section with "
                        "the paper's; none: the study's own figures [-]")
    robot: RobotConfig = Field(default_factory=RobotConfig, description="the machine")
    gait: GaitConfig = Field(default_factory=GaitConfig, description="the gait and contact model")
    sweep: dict[str, tuple[Real, ...]] = Field(
        default_factory=dict, description="swept keys -> values (resolved); see the sweep section",
    )
    run: RunConfig = Field(default_factory=RunConfig, description="how to run")
    options: BaseModel | None = Field(None, exclude=True, description="the study's own section, validated")
    origin: dict = Field(default_factory=dict, exclude=True,
                         description="what the config was composed from (robot file, --set); not hashed")
    warnings: tuple[str, ...] = Field((), exclude=True,
                                      description="what composition found odd but not wrong; not hashed")

    @property
    def spec(self) -> StudySpec:
        return available_studies()[self.study]

    @property
    def num_points(self) -> int:
        return math.prod(len(values) for values in self.sweep.values())


@dataclass(frozen=True)
class Point:
    """One point of a sweep: its index, its sweep coordinates and the resolved parameters."""

    index: int
    coords: dict[str, float] = field(hash=False)
    robot: RobotParams
    gait: GaitParams
    #: The study's options at this point, when the sweep sets some of them (``option_sweep_keys``);
    #: None: the config's.
    options: Any = field(default=None, hash=False)


# --- sweep keys -----------------------------------------------------------------------------------

def _sweep_keys() -> dict[str, tuple[str, tuple[str, ...]]]:
    """Canonical sweep key -> (section, path inside the section), from the declared scalars."""
    return {param.key: (section, tuple(param.key.split(".")))
            for section, params in (("robot", ROBOT), ("gait", GAIT)) for param in params if param.sweepable}


#: The declared parameter of every sweepable key.
SWEEP_PARAMS: dict[str, Param] = {param.key: param for param in (*ROBOT, *GAIT) if param.sweepable}


def coordinate_columns(config: "ExperimentConfig") -> list[Column]:
    """The sweep's coordinates as table columns, named by their key: a robot/gait key with its
    parameter's unit, a study option (``slope``) with the unit its field's description ends with."""
    columns = []
    for key in config.sweep:
        if key in SWEEP_PARAMS:
            columns.append(SWEEP_PARAMS[key].column())
            continue
        description = config.spec.options_model.model_fields[key].description or ""
        text, _, unit = description.rstrip("]").rpartition(" [")
        columns.append(Column(key, "float64", unit or "-", text or description))
    return columns


#: Every key a sweep may name: ``radius``, ``torso.mass``, ``step_angle`` … (also accepted with a
#: ``robot.`` or ``gait.`` prefix).
SWEEP_KEYS = _sweep_keys()


def canonical_sweep_key(key: str) -> str | None:
    """``robot.torso.mass`` / ``torso.mass`` -> ``torso.mass``; None if not sweepable."""
    if key in SWEEP_KEYS:
        return key
    section, _, rest = key.partition(".")
    if rest in SWEEP_KEYS and SWEEP_KEYS[rest][0] == section:
        return rest
    return None


def option_sweep_keys(spec: StudySpec) -> tuple[str, ...]:
    """The fields of a study's options a sweep may name: those its options model lists in a
    ``SWEEPABLE`` class attribute (``PassiveOptions.SWEEPABLE = ("slope",)``); accepted bare
    (``slope``) or with the section's prefix (``passive.slope``)."""
    model = spec.options_model
    keys = tuple(getattr(model, "SWEEPABLE", ())) if model is not None else ()
    clash = [key for key in keys if key in SWEEP_KEYS]
    if clash:  # a sweep coordinate names one value; robot/gait keys own their bare names
        raise ValueError(f"{model.__name__}.SWEEPABLE: {clash} are robot/gait sweep keys already")
    return keys


def _canonical_option_key(key: str, spec: StudySpec | None) -> str | None:
    if spec is None:
        return None
    keys = option_sweep_keys(spec)
    if key in keys:
        return key
    section, _, rest = key.partition(".")
    return rest if section == spec.options_section and rest in keys else None


# --- pydantic errors -> key paths -----------------------------------------------------------------

def _key_path(loc: Sequence[str | int]) -> str:
    path = ""
    for part in loc:
        path += f"[{part}]" if isinstance(part, int) else (f".{part}" if path else str(part))
    return path


def _field_at(model: type[BaseModel], loc: Sequence[str | int]):
    """(model holding the last named field, its FieldInfo or None), walking ``loc`` from ``model``."""
    current: Any = model
    info = None
    holder = model
    for part in loc:
        if isinstance(part, int) or not (isinstance(current, type) and issubclass(current, BaseModel)):
            continue
        info = current.model_fields.get(part)
        if info is None:
            return current, None
        holder = current
        current = info.annotation
    return holder, info


def _message(error: dict, model: type[BaseModel], loc: Sequence[str | int], extra_keys: Sequence[str] = ()) -> str:
    kind = error["type"]
    if kind == "extra_forbidden":
        holder, parent = _field_at(model, loc[:-1])
        if parent is not None and isinstance(parent.annotation, type) and issubclass(parent.annotation, BaseModel):
            holder = parent.annotation
        allowed = [name for name in holder.model_fields if name not in INTERNAL_FIELDS]
        if holder is model:
            allowed += list(extra_keys)
        unknown = str(loc[-1])
        close = difflib.get_close_matches(unknown, allowed, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        return f"unknown key {unknown!r}{hint}; expected one of: {', '.join(allowed)}"
    if kind == "missing" and loc and isinstance(loc[-1], int):
        _, info = _field_at(model, loc[:-1])
        count = _tuple_length(info.annotation) if info is not None else None
        return (f"too few values: expected {count}" if count else "too few values") + (
            f" [{info.description}]" if info is not None else "")
    if kind == "missing":
        _, info = _field_at(model, loc)
        what = f" ({info.description})" if info is not None and info.description else ""
        return f"required key is missing{what}"
    if kind in ("too_short", "too_long") and isinstance(error.get("input"), (list, tuple)):
        context = error.get("ctx") or {}
        bound = context.get("min_length") if kind == "too_short" else context.get("max_length")
        message = (f"{'too few' if kind == 'too_short' else 'too many'} values: expected "
                   f"{'at least' if kind == 'too_short' else 'at most'} {bound}, got {len(error['input'])}")
    else:
        message = error["msg"].removeprefix("Value error, ").replace("a valid tuple", "a list")
    if "input" in error and not isinstance(error["input"], Mapping) and kind not in ("too_short", "too_long"):
        value = error["input"]
        shown = f"{value!r}" if not isinstance(value, (dict, list)) or not value else type(value).__name__
        message += f", got {shown}"
    _, info = _field_at(model, [p for p in loc if not isinstance(p, int)])
    if info is not None and info.description:
        message += f" [{info.description}]"
    return message


def _raise_validation(exc: ValidationError, model: type[BaseModel], file: str | None,
                      prefix: Sequence[str | int] = (), extra_keys: Sequence[str] = ()) -> None:
    errors = validation_errors(exc, model, prefix, extra_keys)
    raise ConfigError(file, errors[0][0], errors[0][1], errors[1:]) from None


def _bare(annotation: Any) -> Any:
    while typing.get_origin(annotation) is Annotated:
        annotation = typing.get_args(annotation)[0]
    return annotation


def _members(annotation: Any) -> list | None:
    """The members of a union annotation other than None (None if it is not a union)."""
    annotation = _bare(annotation)
    if typing.get_origin(annotation) not in (typing.Union, types.UnionType):
        return None
    return [_bare(arg) for arg in typing.get_args(annotation) if arg is not type(None)]


def _tuple_length(annotation: Any) -> int | None:
    """The length of the fixed-length tuple an annotation is or has among its union members."""
    for member in _members(annotation) or [_bare(annotation)]:
        args = typing.get_args(member)
        if typing.get_origin(member) is tuple and args and args[-1] is not Ellipsis:
            return len(args)
    return None


def _untagged(model: type[BaseModel], loc: Sequence[str | int]) -> tuple[tuple[str | int, ...], int | None, str]:
    """``loc`` without pydantic's union-member tags (``height_std.constrained-float``), the length
    of the key path at which a tag was dropped (None when there was none), and that tag."""
    current: Any = model
    clean: list[str | int] = []
    tagged, tag = None, ""
    for part in loc:
        members = _members(current) if current is not None else None
        if members is not None and len(members) == 1:
            current = members[0]  # X | None: pydantic tags no member
        elif members is not None and isinstance(part, str):
            if tagged is None:
                tagged, tag = len(clean), part
            current = next((m for m in members if _is_list(m) == _is_list_tag(part)), None)
            continue
        clean.append(part)
        current = _bare(current)
        if isinstance(part, int):
            args = typing.get_args(current) if typing.get_origin(current) is tuple else ()
            current = args[0] if len(args) == 2 and args[1] is Ellipsis else (args[part] if part < len(args) else None)
        elif isinstance(current, type) and issubclass(current, BaseModel):
            info = current.model_fields.get(part)
            current = info.annotation if info is not None else None
        else:
            current = None
    return tuple(clean), tagged, tag


def _is_list(member: Any) -> bool:
    return typing.get_origin(_bare(member)) is tuple


def _is_list_tag(tag: str) -> bool:
    """Whether a union-member tag of pydantic's names a list (tuple) member."""
    return "tuple[" in tag


def _mismatch(error: dict) -> bool:
    """Whether an error says only that the value is not of a member's type."""
    return error["type"].endswith(("_type", "_parsing")) or error["type"] == "literal_error"


def _alternatives(errors: Sequence[dict]) -> str:
    """One message for a value that fits no member of a union: what each member expected."""
    wanted = []
    for error in errors:
        text = error["msg"].removeprefix("Input should be ").replace("a valid tuple", "a list")
        if text not in wanted:
            wanted.append(text)
    return "Input should be " + " or ".join(wanted)


def validation_errors(exc: ValidationError, model: type[BaseModel], prefix: Sequence[str | int] = (),
                       extra_keys: Sequence[str] = ()) -> list[tuple[str, str]]:
    """``(key path, message)`` of each error, naming keys as a config writes them.

    pydantic reports a value that fits no member of a union (``height_std: 0.01`` or a list) once
    per member, each under the member's tag; a key path shows no tag. When the value took the form
    of one member (a list, with an item out of range), only that member's errors are kept; when it
    fits none, one message says what each member expected.
    """
    located = [(error, *_untagged(model, tuple(error["loc"]))) for error in exc.errors()]
    unions: dict[tuple, list] = {}
    for error, clean, tagged, tag in located:
        if tagged is not None:
            unions.setdefault(clean[:tagged], []).append((error, len(clean) > tagged, tag))
    errors: list[tuple[str, str]] = []
    for error, clean, tagged, _ in located:
        if tagged is not None:
            # The value has the form of one member (a list, or a number): what that member says
            # of it is the message (a list's item out of range; a number out of range, not that it
            # is no list nor `paper`). A value of no member's type gets one message for all.
            group = unions[clean[:tagged]]
            listed = any(_is_list_tag(t) and (deeper or isinstance(e.get("input"), (list, tuple)))
                         for e, deeper, t in group)
            telling = [e for e, deeper, t in group
                       if _is_list_tag(t) == listed and (deeper or not _mismatch(e))]
            if not telling:
                if error is not group[0][0]:
                    continue
                error = {**error, "type": "union", "msg": _alternatives([e for e, _, _ in group])}
            elif not any(error is e for e in telling):
                continue
        loc = clean
        if error["type"] == "missing" and loc and isinstance(loc[-1], int):
            loc = loc[:-1]  # one message for a short tuple, not one per missing item
        entry = (_key_path((*prefix, *loc)), _message(error, model, clean, extra_keys))
        if entry not in errors:
            errors.append(entry)
    return errors


# --- parsing --------------------------------------------------------------------------------------

class YamlLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing duplicate keys and reading ``1e-5`` as a float."""


def _construct_mapping(loader: YamlLoader, node: yaml.MappingNode, deep: bool = False):
    seen: set = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark,
            )
        seen.add(key)
    return loader.construct_mapping(node, deep=deep)


YamlLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
# YAML 1.1 reads 1e-5 and 1.0e5 as strings; scientists write them as numbers.
YamlLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def read_yaml(path: Path, file: str) -> Any:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(file, "", "no such file") from None
    except IsADirectoryError:
        raise ConfigError(file, "", "is a directory, not a config file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(file, "", f"cannot read: {exc}") from None
    try:
        return yaml.load(text, Loader=YamlLoader)  # noqa: S506 -- YamlLoader is a SafeLoader
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError(file, where, f"malformed YAML: {problem}") from None


def _parse_sweep(raw: Any, file: str | None, study: StudySpec | None = None) -> dict[str, tuple[float, ...]]:
    if raw is None:
        return {}
    if not isinstance(raw, Mapping):
        raise ConfigError(file, "sweep", f"expected a mapping key -> list or {{start, stop, num}}, got {type(raw).__name__}")
    axes: dict[str, tuple[float, ...]] = {}
    for key, spec in raw.items():
        path = f"sweep.{key}"
        canonical = canonical_sweep_key(key) if isinstance(key, str) else None
        if canonical is None and isinstance(key, str):
            canonical = _canonical_option_key(key, study)
        if canonical is None:
            close = [k for k in SWEEP_KEYS if k.endswith(f".{key}")] or difflib.get_close_matches(
                str(key), list(SWEEP_KEYS), n=3)
            hint = f" (did you mean {' or '.join(map(repr, close))}?)" if close else ""
            raise ConfigError(file, path, f"unknown sweep key {key!r}{hint}; sweepable keys: {', '.join(SWEEP_KEYS)}")
        if canonical in axes:
            raise ConfigError(file, path, f"sweeps {canonical!r} twice")
        if isinstance(spec, Mapping):
            try:
                values = SweepRange.model_validate(dict(spec)).values()
            except ValidationError as exc:
                _raise_validation(exc, SweepRange, file, prefix=("sweep", key))
        elif isinstance(spec, list):
            if not spec:
                raise ConfigError(file, path, "empty list: give at least one value")
            for i, value in enumerate(spec):
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                    raise ConfigError(file, f"{path}[{i}]", f"expected a finite number, got {value!r}")
            values = [float(value) for value in spec]
        else:
            raise ConfigError(
                file, path,
                f"expected a list of values or a mapping {{start, stop, num}}, got {spec!r}; "
                f"to fix a value without sweeping it, set it under "
                f"{SWEEP_KEYS[canonical][0] if canonical in SWEEP_KEYS else study.options_section}:",
            )
        axes[canonical] = tuple(values)
    return axes


def parse_config(data: Any, file: str | None = None, default_name: str | None = None) -> ExperimentConfig:
    """Validate a config already read into Python objects.

    Parameters
    ----------
    data : mapping
        The config as YAML would give it (sweep axes as lists or ranges).
    file : str, optional
        Shown in error messages.
    default_name : str, optional
        The name to use when ``data`` has none (``load_config`` passes the file's stem); else the
        study's name.

    Returns
    -------
    ExperimentConfig

    Raises
    ------
    ConfigError
        On any invalid key or value, and when some point of the sweep is invalid.
    """
    if data is None:
        raise ConfigError(file, "", "empty config: expected at least `study:`")
    if not isinstance(data, Mapping):
        raise ConfigError(file, "(top level)", f"expected a mapping of keys (study, robot, gait, sweep), got {type(data).__name__}")
    data = dict(data)
    studies = available_studies()
    study = data.get("study")
    if study is None:
        raise ConfigError(file, "study", f"required key is missing; expected one of: {', '.join(sorted(studies))}")
    if not isinstance(study, str) or study not in studies:
        raise ConfigError(file, "study", f"unknown study {study!r}; expected one of: {', '.join(sorted(studies))}")
    spec = studies[study]

    options = None
    extra_keys = [spec.options_section] if spec.options_section else []
    if spec.options_model is not None and CONTROL_FIELD in spec.options_model.model_fields:
        extra_keys.append(CONTROL_FIELD)
    if "options" in data:
        raise ConfigError(file, "options", "unknown key 'options'; a study's options go in its own section"
                          + (f" `{spec.options_section}:`" if spec.options_section else " (this study has none)"))
    for key in INTERNAL_FIELDS:
        if key in data:  # set by composition only: a config cannot state its own provenance
            allowed = [name for name in ExperimentConfig.model_fields if name not in INTERNAL_FIELDS]
            raise ConfigError(file, key, f"unknown key {key!r}; expected one of: {', '.join(allowed + extra_keys)}")
    control = _parse_control(data.pop("control", None), file, spec)
    if spec.options_section and spec.options_model is not None:
        section = data.pop(spec.options_section, None)
        if isinstance(section, Mapping) and CONTROL_FIELD in section:
            raise ConfigError(file, f"{spec.options_section}.{CONTROL_FIELD}",
                              "the controller is the top-level `control:` section, not a key of the study's")
        try:
            options = spec.options_model.model_validate({} if section is None else section)
        except ValidationError as exc:
            _raise_validation(exc, spec.options_model, file, prefix=(spec.options_section,))
        if control is not None:
            options = options.model_copy(update={CONTROL_FIELD: control})
    errors: list[tuple[str, str]] = []
    try:
        sweep = _parse_sweep(data.pop("sweep", None), file, spec)
    except ConfigError as exc:
        errors, sweep = exc.errors, {}
    errors += _parse_reproduces(data, file, spec)
    data.setdefault("name", default_name or study)
    for key in ("robot", "gait", "run"):
        if data.get(key, ...) is None:  # an empty section in YAML (`robot:`) means all defaults
            data.pop(key)
    try:
        config = ExperimentConfig.model_validate({**data, "sweep": sweep, "options": options})
    except ValidationError as exc:
        errors = validation_errors(exc, ExperimentConfig, extra_keys=extra_keys) + errors
    errors += _unread_keys(spec, data, sweep)
    if errors:
        raise ConfigError(file, errors[0][0], errors[0][1], errors[1:])
    if config.num_points > MAX_POINTS:
        raise ConfigError(file, "sweep", f"{config.num_points} points is more than the limit of {MAX_POINTS}")
    _validate_sweep_values(config, file)
    expand(config, file=file)
    return config


_PAPER_ITEM = re.compile(r"^(?P<kind>fig|table)[-_ ]?0*(?P<number>\d+)$", re.IGNORECASE)


def _parse_reproduces(data: dict, file: str | None, spec: StudySpec) -> list[tuple[str, str]]:
    """Check ``reproduces:`` in ``data`` (a bare key is a list of one) against the paper items
    ``spec`` can reproduce; leaves the tuple of keys in ``data``. Returns the errors, each naming
    its entry (``reproduces[1]``) and what was expected."""
    value = data.pop("reproduces", None)
    if value is None:
        return []
    allowed = tuple(spec.reproduces) + REPRODUCED_BY_ANY_STUDY
    expected = ("expected a list of the paper's figures and tables that study "
                f"{spec.name!r} reproduces, of: {', '.join(allowed)}")
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, (list, tuple)):
        return [("reproduces", f"{expected}; got {value!r}")]
    errors = []
    for index, key in enumerate(value):
        where = f"reproduces[{index}]"
        if isinstance(key, str) and key in allowed:
            if key in value[:index]:
                errors.append((where, f"{key!r} is listed twice"))
            continue
        hint = ""
        match = _PAPER_ITEM.match(key) if isinstance(key, str) else None
        if match:
            normal = f"{match['kind'].lower()}{int(match['number']):02d}"
            others = sorted(name for name, other in available_studies().items() if normal in other.reproduces)
            if normal in allowed:
                hint = f" (did you mean {normal!r}?)"
            elif others:
                hint = f" ({normal} is reproduced by study {' or '.join(others)})"
        errors.append((where, f"{key!r} is not one of the paper's items study {spec.name!r} reproduces{hint}; "
                              f"expected one of: {', '.join(allowed)}"))
    if not errors:
        data["reproduces"] = tuple(value)
    return errors


#: Fields of ``ExperimentConfig`` that parsing and composition fill in; never read from a config.
INTERNAL_FIELDS = ("options", "origin", "warnings")


def study_reads(spec: StudySpec) -> tuple[str, ...] | None:
    """The robot and gait keys a study reads (``robot.radius`` …), from its options model's
    ``APPLIES``; None: all of them."""
    applies = getattr(spec.options_model, "APPLIES", None) if spec.options_model is not None else None
    return None if applies is None else tuple(applies)


def dotted_keys(section: Any, prefix: str) -> list[str]:
    """``{"torso": {"mass": 20}, "radius": 0.5}`` -> ``["robot.torso.mass", "robot.radius"]``."""
    if not isinstance(section, Mapping):
        return []
    keys = []
    for key, value in section.items():
        if isinstance(value, Mapping) and value:
            keys += dotted_keys(value, f"{prefix}.{key}")
        else:
            keys.append(f"{prefix}.{key}")
    return keys


def _unread_keys(spec: StudySpec, data: Mapping, sweep: Mapping) -> list[tuple[str, str]]:
    """The robot and gait keys a config sets or sweeps that its study never reads: every point
    would give the rows of the defaults, so such a key is an error."""
    reads = study_reads(spec)
    if reads is None:
        return []
    what = (f"the {spec.name} study reads only {', '.join(reads)} of the robot and gait"
            + (f" (and its `{spec.options_section}:` section)" if spec.options_section else ""))
    errors = [(key, f"{what}: this key would change nothing; remove it")
              for section in ("robot", "gait") for key in dotted_keys(data.get(section), section)
              if key not in reads]
    for key in sweep:
        if key in SWEEP_KEYS and f"{SWEEP_KEYS[key][0]}.{key}" not in reads:
            errors.append((f"sweep.{key}", f"{what}: every point of this axis would give the same rows"))
    return errors


def _parse_control(raw: Any, file: str | None, spec: StudySpec):
    """The top-level ``control:`` section, validated: a ``ControlOptions``, or (terrain study) a
    tuple of them, one per controller compared; None when absent or null."""
    if raw is None:
        return None
    model = spec.options_model
    if model is None or CONTROL_FIELD not in model.model_fields:
        walking = sorted(name for name, s in available_studies().items()
                         if s.options_model is not None and CONTROL_FIELD in s.options_model.model_fields)
        raise ConfigError(file, "control", f"study {spec.name!r} does not walk: a controller applies to "
                                           f"{', '.join(walking)}")
    if isinstance(raw, list):
        if spec.name != "terrain":
            raise ConfigError(file, "control", f"a list of controllers is compared by the terrain study, not "
                                               f"study {spec.name!r}: give one mapping")
        if not raw:
            raise ConfigError(file, "control", "empty list: give at least one controller")
        return tuple(_one_control(entry, file, spec, ("control", k)) for k, entry in enumerate(raw))
    return _one_control(raw, file, spec, ("control",))


def _one_control(raw: Any, file: str | None, spec: StudySpec, prefix: tuple) -> ControlOptions:
    where = _key_path(prefix)
    if not isinstance(raw, Mapping):
        raise ConfigError(file, where, f"expected a mapping (phase, event, library), got {type(raw).__name__}")
    try:
        control = ControlOptions.model_validate(dict(raw))
    except ValidationError as exc:
        _raise_validation(exc, ControlOptions, file, prefix=prefix)
    if control.library is not None and spec.name != "terrain":
        raise ConfigError(file, f"{where}.library", f"a gait library is switched on the terrain study's Markov "
                                                    f"chain, not in study {spec.name!r}")
    for k, entry in enumerate(control.library or ()):
        if "path" in entry:
            raise ConfigError(file, f"{where}.library[{k}].path", "an optimize row as a library gait is read "
                                                                  "when the config file is composed "
                                                                  "(arcstudy.sweep.compose.compose / load_config)")
        if "name" in entry and not (isinstance(entry["name"], str) and entry["name"]):
            raise ConfigError(file, f"{where}.library[{k}].name", f"expected a non-empty string naming the gait, "
                                                                  f"got {entry['name']!r}")
        try:
            GaitConfig.model_validate({key: value for key, value in entry.items() if key != LIBRARY_NAME})
        except ValidationError as exc:
            _raise_validation(exc, GaitConfig, file, prefix=(*prefix, "library", k))
    return control


def control_of(config: "ExperimentConfig") -> ControlOptions | None:
    """The config's ``control:`` section (None: absent)."""
    return getattr(config.options, CONTROL_FIELD, None)


# --- points ---------------------------------------------------------------------------------------

def _with_values(config: ExperimentConfig, coords: Mapping[str, float]) -> tuple[dict, dict]:
    sections = {"robot": config.robot.model_dump(), "gait": config.gait.model_dump()}
    for key, value in coords.items():
        if key not in SWEEP_KEYS:
            continue  # a study option (_options_at)
        section, path = SWEEP_KEYS[key]
        target = sections[section]
        for part in path[:-1]:
            target = target[part]
        target[path[-1]] = value
    return sections["robot"], sections["gait"]


def _options_at(config: ExperimentConfig, coords: Mapping[str, float]):
    """The study's options with the swept option fields of ``coords`` set (None if it sweeps none);
    pydantic's ValidationError if a value is out of its field's bounds."""
    changes = {key: value for key, value in coords.items() if key not in SWEEP_KEYS}
    if not changes:
        return None
    control = control_of(config)
    if control is not None:  # excluded from the dump: carried over as it is
        changes[CONTROL_FIELD] = control
    return config.spec.options_model.model_validate({**config.options.model_dump(), **changes})


def _validate_sweep_values(config: ExperimentConfig, file: str | None) -> None:
    """Each swept value against its field, so an error names the axis and the value."""
    for key, values in config.sweep.items():
        if key not in SWEEP_KEYS:
            spec = config.spec
            for i, value in enumerate(values):
                try:
                    _options_at(config, {key: value})
                except ValidationError as exc:
                    error = exc.errors()[0]
                    raise ConfigError(
                        file, f"sweep.{key}[{i}]",
                        f"value {value!r} is invalid for {spec.options_section}.{key}: "
                        f"{_message(error, spec.options_model, error['loc'])}",
                    ) from None
            continue
        section, path = SWEEP_KEYS[key]
        model = RobotConfig if section == "robot" else GaitConfig
        for i, value in enumerate(values):
            robot, gait = _with_values(config, {key: value})
            try:
                model.model_validate(robot if section == "robot" else gait)
            except ValidationError as exc:
                error = exc.errors()[0]
                raise ConfigError(
                    file, f"sweep.{key}[{i}]",
                    f"value {value!r} is invalid for {section}.{'.'.join(path)}: {_message(error, model, error['loc'])}",
                ) from None


def expand(config: ExperimentConfig, file: str | None = None) -> list[Point]:
    """The sweep's points: the Cartesian product of its axes, last axis fastest.

    Parameters
    ----------
    config : ExperimentConfig
    file : str, optional
        Shown in error messages.

    Returns
    -------
    list of Point
        ``index`` 0..n-1 in that order; a config without sweep has one point.

    Raises
    ------
    ConfigError
        If a point is not a valid config.
    """
    keys = list(config.sweep)
    # A point's robot depends only on the swept robot keys, its gait on the gait keys, its options on
    # the option keys: each is validated once per distinct value (a 150 x 200 grid has 150 robots and
    # 200 gaits), the same objects shared by the points (they are frozen). Validating each point's
    # own took ~0.1 ms a point, in the parent, before any worker started.
    groups = {"robot": [], "gait": [], "options": []}
    for key in keys:
        groups[SWEEP_KEYS[key][0] if key in SWEEP_KEYS else "options"].append(key)
    made: dict[tuple, Any] = {}

    def once(kind, coords, make):
        subset = tuple(coords[key] for key in groups[kind])
        if (kind, subset) not in made:
            made[kind, subset] = make({key: coords[key] for key in groups[kind]})
        return made[kind, subset]

    points = []
    for index, values in enumerate(itertools.product(*(config.sweep[key] for key in keys))):
        coords = dict(zip(keys, values))
        try:
            robot_params = once("robot", coords, lambda sub: RobotConfig.model_validate(_with_values(config, sub)[0]).to_params())
            gait_params = once("gait", coords, lambda sub: GaitConfig.model_validate(_with_values(config, sub)[1]).to_params())
            options = once("options", coords, lambda sub: _options_at(config, sub))
        except ValidationError as exc:
            error = exc.errors()[0]
            raise ConfigError(file, "sweep", f"point {index} {coords}: {error['msg']}") from None
        points.append(Point(index=index, coords=coords, robot=robot_params, gait=gait_params, options=options))
    spec = config.spec
    if spec.batch_refusal is not None and spec.batched(config.options):
        for point in points:
            why = spec.batch_refusal(point.robot, point.gait)
            if why:
                raise ConfigError(file, f"{spec.options_section}.batched", f"point {point.index} {point.coords}: {why}")
    return points


# --- identity -------------------------------------------------------------------------------------

def resolved_config(config: ExperimentConfig) -> dict:
    """The config with every default filled in and ranges expanded, as plain JSON-able data.

    ``parse_config(resolved_config(c))`` gives back ``c`` (less the ``run`` section, which says how
    to run, not what).
    """
    resolved = {
        "name": config.name,
        "study": config.study,
        **({"reproduces": list(config.reproduces)} if config.reproduces else {}),  # absent: the hash as before
        "robot": config.robot.model_dump(),
        "gait": _lists(config.gait.model_dump()),
        "sweep": {key: list(values) for key, values in config.sweep.items()},
    }
    spec = config.spec
    if config.options is not None and spec.options_section:
        resolved[spec.options_section] = _lists(config.options.model_dump())
    control = control_of(config)
    if control is not None:  # absent: the config and its hash are what they were before control existed
        resolved["control"] = ([_nested_lists(c.model_dump()) for c in control] if isinstance(control, tuple)
                               else _nested_lists(control.model_dump()))
    return resolved


def _nested_lists(data: Any) -> Any:
    """``_lists`` through nested sections."""
    if isinstance(data, dict):
        return {key: _nested_lists(value) for key, value in data.items()}
    return _list(data) if isinstance(data, tuple) else data


def _lists(data: dict) -> dict:
    """Tuples as lists, so that the resolved config equals its JSON round trip."""
    return {key: _list(value) if isinstance(value, tuple) else value for key, value in data.items()}


def _list(value: tuple) -> list:
    return [_list(item) if isinstance(item, tuple) else item for item in value]


def canonical_json(data: Any) -> str:
    """Sorted keys, no whitespace, floats by ``repr`` (exact)."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True)


def config_hash(config: ExperimentConfig) -> str:
    """sha256 of the canonical JSON of the resolved config (the sweep's key order kept)."""
    resolved = resolved_config(config)
    resolved["sweep"] = [[key, values] for key, values in resolved["sweep"].items()]
    return hashlib.sha256(canonical_json(resolved).encode()).hexdigest()
