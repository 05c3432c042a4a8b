"""Config composition: robot files and command-line overrides, applied to the raw YAML data.

A config is composed before it is validated, so the composed result is validated, hashed and
recorded exactly like a config written out by hand: a sweep run with ``--set robot.torso.mass=20``
and one whose file says ``torso: {mass: 20}`` have the same config hash and the same tables.

Four sources, applied in this order:

1. ``robot: {from: robots/NAME.yaml, ...}`` in a config: the robot file's values, then the keys
   written beside ``from`` (they win). A relative path resolves against the config file.
2. ``--robot FILE`` (``robot_file=``): replaces each config's ``robot:`` section by the file.
3. ``gait: {path: {from: OUT/NAME/optimize.parquet, point: K}}``: an optimum's gait
   (``gait_source``), keys beside ``path`` winning; relative to the config file.
4. ``--set KEY=VALUE`` (``overrides=``): dotted keys, any config value; the value is read as YAML.

A robot file holds at its top level the keys of a config's ``robot:`` section (``leg_length``,
``radius``, ``torso``, ``thigh``, ``shank``, ``gravity``, each optional) and, optionally,
``calibrate_speed`` [m/s]. Any config composed with a robot file calibrates its torso angle to
that speed (the ``calibrate_speed`` option of the calibrated studies) instead of to xi_c = 16.27,
a number that only means something for the paper's robot; a file that states no speed gets
``calibrate_speed: paper``, the paper robot's speed on its calibrated cycle, which the study
resolves (composition runs no physics), and the CoM study takes its impact velocities at the
robot's own cycle (``com.xi: null``).

Example
-------
>>> config = load_composed("configs/paper/fig12-energy.yaml", robot_file="robots/heavy-torso.yaml",
...                        overrides=["gait.step_angle=0.2"])          # doctest: +SKIP
"""

from __future__ import annotations

import copy
import difflib
import types
import typing
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from .config import (
    INTERNAL_FIELDS,
    ConfigError,
    ExperimentConfig,
    RobotConfig,
    YamlLoader,
    read_yaml,
    validation_errors,
    canonical_sweep_key,
    dotted_keys,
    parse_config,
    study_reads,
)
from ..model.paper import PAPER_SPEED
from .gait_source import PATH_KEY, compose_gait_path, compose_library_paths
from .registry import available_studies

#: The key of a config's robot section that names a robot file.
FROM_KEY = "from"
#: The robot file's own key beside the robot section's.
SPEED_KEY = "calibrate_speed"
#: The robot file's motors (the electrical energy measure), which go to the study's option of that name.
ACTUATORS_KEY = "actuators"
#: The study option a robot's speed goes to.
SPEED_OPTION = "calibrate_speed"


# --- robot files ----------------------------------------------------------------------------------

def read_robot_file(path: str | Path, shown: str | None = None, with_actuators: bool = False) -> tuple:
    """A robot file's ``robot:`` values and its ``calibrate_speed`` (None when it states none), and
    with ``with_actuators`` its ``actuators:`` section (None when it has none) third.

    Parameters
    ----------
    path : path
        The robot file (YAML).
    shown : str, optional
        How to name the file in errors (default: ``path`` as given).

    Raises
    ------
    ConfigError
        Naming the robot file and the key path: a missing file, malformed YAML, an unknown key or
        a value out of range.
    """
    shown = str(path) if shown is None else shown
    data = read_yaml(Path(path), shown)
    if data is None or data == {}:  # a wrong or unsaved file would otherwise be the paper's robot
        raise ConfigError(shown, "(top level)", "empty robot file: expected at least one of leg_length, radius, "
                                                f"torso, thigh, shank, gravity, {SPEED_KEY} (the paper's robot "
                                                "is robots/paper.yaml)")
    if not isinstance(data, Mapping):
        raise ConfigError(shown, "(top level)", "expected a mapping of robot keys (leg_length, radius, torso, "
                                                f"thigh, shank, gravity, {SPEED_KEY}), got {type(data).__name__}")
    robot = dict(data)
    speed = robot.pop(SPEED_KEY, None)
    actuators = robot.pop(ACTUATORS_KEY, None)
    if actuators is not None:
        from ..studies.options import ActuatorOptions
        try:
            ActuatorOptions.model_validate(actuators)
        except ValidationError as exc:
            errors = validation_errors(exc, ActuatorOptions)
            raise ConfigError(shown, f"{ACTUATORS_KEY}.{errors[0][0]}", errors[0][1]) from None
    if speed is not None and (isinstance(speed, bool) or not isinstance(speed, (int, float)) or not speed > 0
                              or speed == float("inf")):
        raise ConfigError(shown, SPEED_KEY, f"expected a positive number of metres per second, got {speed!r} "
                                            "[average walking speed the studies calibrate to, m/s]")
    try:
        RobotConfig.model_validate(robot)
    except ValidationError as exc:
        errors = validation_errors(exc, RobotConfig, extra_keys=[SPEED_KEY, ACTUATORS_KEY])
        raise ConfigError(shown, errors[0][0], errors[0][1], errors[1:]) from None
    speed = None if speed is None else float(speed)
    return (robot, speed, actuators) if with_actuators else (robot, speed)


def _merge(base: Mapping, top: Mapping) -> dict:
    """``top`` over ``base``, mapping by mapping (a link's keys merge; a scalar replaces)."""
    merged = copy.deepcopy(dict(base))
    for key, value in top.items():
        if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
            merged[key] = _merge(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def _robot_origin(file: Path, shown: str, speed: float | None) -> dict:
    return {"name": file.stem, "file": shown, "calibrate_speed": speed,
            "speed_source": "robot file" if speed is not None else "paper robot"}


# --- --set ----------------------------------------------------------------------------------------

def parse_override(text: str) -> tuple[str, Any]:
    """``"robot.torso.mass=20"`` -> ``("robot.torso.mass", 20.0)``; the value is read as YAML.

    Raises
    ------
    ConfigError
        Without ``=``, with an empty key, or a value that is not YAML (named ``--set KEY``).
    """
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError("--set", key or repr(text),
                          "expected KEY=VALUE: a dotted config key and a YAML value "
                          "(--set robot.torso.mass=20, --set sweep.radius=[0.2,0.4])")
    try:
        value = yaml.load(raw, Loader=YamlLoader)  # noqa: S506 -- YamlLoader is a SafeLoader
    except yaml.YAMLError as exc:
        raise ConfigError("--set", key, f"value {raw!r} is not YAML: {getattr(exc, 'problem', exc)}") from None
    return key, value


def _section_model(annotation: Any) -> Any:
    """The model of an optional section (``RequireOptions | None`` -> ``RequireOptions``), else the
    annotation itself."""
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if typing.get_origin(annotation) in (typing.Union, types.UnionType) and len(args) == 1:
        return args[0]
    return annotation


def _model_at(model: type[BaseModel], parts: Sequence[str], prefix: Sequence[str] = ()) -> str | None:
    """None if ``parts`` is a key path of ``model``, else what is wrong with it."""
    current: Any = model
    parts = [*prefix, *parts]
    for depth, part in enumerate(parts):
        if depth < len(prefix):
            continue
        current = _section_model(current)
        if not (isinstance(current, type) and issubclass(current, BaseModel)):
            return f"{'.'.join(parts[:depth])} is a value, not a section: it has no key {part!r}"
        fields = [name for name in current.model_fields if name not in INTERNAL_FIELDS]
        if part not in fields:
            close = difflib.get_close_matches(part, fields, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            where = ".".join(parts[:depth]) or "the top level"
            return f"unknown key {part!r} in {where}{hint}; expected one of: {', '.join(fields)}"
        current = current.model_fields[part].annotation
    return None


def check_override_key(key: str, study: str | None) -> None:
    """Refuse an override whose key is not a config key of this study (names ``--set KEY``)."""
    parts = key.split(".")
    studies = available_studies()
    spec = studies.get(study) if isinstance(study, str) else None
    top = parts[0]
    if top == "sweep":
        if len(parts) < 2 or canonical_sweep_key(".".join(parts[1:])) is None:
            raise ConfigError("--set", key, "expected sweep.<key> with a sweepable key (sweep.radius, "
                                            "sweep.torso.mass); see docs/config.md")
        return
    if spec is not None and spec.options_section and top == spec.options_section:
        problem = _model_at(spec.options_model, parts[1:], prefix=[top]) if spec.options_model is not None else None
    elif top in ("name", "study") and len(parts) == 1:
        problem = None
    else:
        problem = _model_at(ExperimentConfig, parts)
        sections = [s for s in ("robot", "gait") if canonical_sweep_key(f"{s}.{key}") is not None]
        if problem and sections:
            problem = f"unknown top-level key {top!r} (did you mean {sections[0]}.{key}?)"
        if problem and len(parts) == 1 and spec is not None and spec.options_section:
            problem += f"; this study's options are under {spec.options_section}."
    if problem:
        raise ConfigError("--set", key, problem)


def apply_override(data: dict, key: str, value: Any) -> None:
    """Set ``data[key path] = value`` in place, creating sections on the way (``robot.torso``)."""
    parts = key.split(".")
    if parts[0] == "sweep" and len(parts) > 2:
        parts = ["sweep", ".".join(parts[1:])]
    target = data
    for part in parts[:-1]:
        if not isinstance(target.get(part), Mapping):
            target[part] = {}
        target[part] = dict(target[part])
        target = target[part]
    target[parts[-1]] = value


# --- composition ----------------------------------------------------------------------------------

def compose(data: Any, file: str | Path | None = None, *, robot_file: str | Path | None = None,
            overrides: Sequence[str] = ()) -> tuple[Any, dict]:
    """Apply robot files and overrides to a config's raw data.

    Parameters
    ----------
    data : mapping
        The config as YAML gave it.
    file : path, optional
        The config file: ``robot: {from: ...}`` resolves against its folder; shown in errors.
    robot_file : path, optional
        Replaces the config's ``robot:`` section (``--robot``), relative to the working directory.
    overrides : sequence of str
        ``KEY=VALUE`` strings (``--set``), applied last.

    Returns
    -------
    (data, origin)
        The composed data, and what it was composed from (robot file, its speed and where that
        speed came from, the overrides), for the provenance; the origin does not enter the hash.

    Raises
    ------
    ConfigError
        Naming the robot file or ``--set KEY`` and the key path.
    """
    if not isinstance(data, Mapping):
        return data, {}
    data = copy.deepcopy(dict(data))
    shown = None if file is None else str(file)
    origin: dict[str, Any] = {}
    written_section = _options_section(data)  # as written, before a robot file's speed goes in
    spec = available_studies().get(data.get("study")) if isinstance(data.get("study"), str) else None
    robot_origin = None
    if robot_file is not None:
        robot_path = Path(robot_file)
        robot, speed, actuators = read_robot_file(robot_path, str(robot_file), with_actuators=True)
        robot_origin = _robot_origin(robot_path, str(robot_file), speed)
        data["robot"] = _only_read(robot, spec, robot_origin)
    elif isinstance(data.get("robot"), Mapping) and FROM_KEY in data["robot"]:
        section = dict(data["robot"])
        named = section.pop(FROM_KEY)
        if not isinstance(named, str) or not named:
            raise ConfigError(shown, f"robot.{FROM_KEY}", f"expected the path of a robot file, got {named!r}")
        robot_path = Path(named)
        if not robot_path.is_absolute() and file is not None:
            robot_path = Path(file).parent / robot_path
        robot, speed, actuators = read_robot_file(robot_path, str(robot_path), with_actuators=True)
        robot_origin = _robot_origin(robot_path, str(robot_path), speed)
        data["robot"] = _merge(_only_read(robot, spec, robot_origin), section)
    if robot_origin is not None:
        origin["robot"] = robot_origin
        _calibrate_to_speed(data, robot_origin)
        _give_actuators(data, actuators, robot_origin)
    _refuse_unread_gait_path(data, shown, spec)
    gait_overrides = [text for text in overrides if parse_override(text)[0].split(".")[:2] == ["gait", PATH_KEY]]
    if gait_overrides:
        _apply_gait_path_overrides(data, gait_overrides, spec)
    try:
        gait_origin = compose_gait_path(  # gait: {path: {from: optimize.parquet, point: K}}
            data, file, written_section, spec.options_section if spec else None,
            bool(spec and spec.options_model is not None and SPEED_OPTION in spec.options_model.model_fields))
    except ConfigError as exc:
        if not gait_overrides:
            raise
        raise ConfigError("--set", exc.key, exc.message) from None  # the path was given on the command line
    if gait_origin is not None:
        origin["gait"] = gait_origin
    library_origin = compose_library_paths(data, file)  # control: {library: [{path: {from, point}}]}
    if library_origin:
        origin["library"] = library_origin
    applied = list(gait_overrides)
    for text in overrides:
        if text in gait_overrides:
            continue
        key, value = parse_override(text)
        check_override_key(key, data.get("study"))
        if key.split(".")[0] in ("robot", "gait") and canonical_sweep_key(key) in _swept(data):
            raise ConfigError("--set", key, f"this config sweeps {canonical_sweep_key(key)!r}: "
                                            f"set its values with --set sweep.{canonical_sweep_key(key)}=[...]")
        apply_override(data, key, value)
        applied.append(text)
    if applied:
        origin["overrides"] = applied
    return data, origin


def _only_read(robot: Mapping, spec, where: dict) -> dict:
    """A robot file's values less the keys the study never reads (the passive walker reads its
    radius and gravity only), named in ``where["ignored"]``: a warning, not an error, as one robot
    file serves every study (``make report ROBOT=...``). Keys written beside ``from`` are not the
    file's: they stay, and are refused if unread."""
    reads = study_reads(spec) if spec is not None else None
    if reads is None:
        return dict(robot)

    def keep(section: Mapping, prefix: str) -> dict:
        kept = {}
        for key, value in section.items():
            path = f"{prefix}.{key}"
            if path in reads:
                kept[key] = value
            elif isinstance(value, Mapping) and any(r.startswith(path + ".") for r in reads):
                kept[key] = keep(value, path)
        return kept

    kept = keep(robot, "robot")
    ignored = [key for key in dotted_keys(robot, "robot") if key not in dotted_keys(kept, "robot")]
    if ignored:
        where["ignored"] = ignored
        where["ignored_because"] = f"the {spec.name} study reads only {', '.join(reads)}"
    return kept


def _refuse_unread_gait_path(data: Mapping, shown: str | None, spec) -> None:
    gait = data.get("gait")
    reads = study_reads(spec) if spec is not None else None
    if reads is None or not (isinstance(gait, Mapping) and PATH_KEY in gait):
        return
    if not any(key.startswith("gait.") for key in reads):
        raise ConfigError(shown, f"gait.{PATH_KEY}", f"the {spec.name} study reads only {', '.join(reads)} of "
                                                    "the robot and gait: an optimum's gait would change nothing")


def _apply_gait_path_overrides(data: dict, texts: Sequence[str], spec) -> None:
    """``--set gait.path={from: T, point: K}`` or ``--set gait.path.from=T --set gait.path.point=K``,
    applied before the optimum is read; a relative table path is the working directory's, as
    ``--robot``'s is (the config's own ``gait.path.from`` is relative to the config)."""
    for text in texts:
        key, value = parse_override(text)
        parts = key.split(".")
        if len(parts) > 3 or (len(parts) == 3 and parts[2] not in ("from", "point")):
            raise ConfigError("--set", key, f"expected --set gait.{PATH_KEY}={{from: OUT/NAME/optimize.parquet, "
                                            f"point: K}}, or gait.{PATH_KEY}.from=... and gait.{PATH_KEY}.point=...")
        if len(parts) == 2:
            if not isinstance(value, Mapping):
                raise ConfigError("--set", key, f"expected a YAML mapping {{from: OUT/NAME/optimize.parquet, "
                                                f"point: K}}, got {value!r}")
            value = dict(value)
        else:
            value = {parts[2]: value}
        if isinstance(value.get("from"), str) and value["from"] and not Path(value["from"]).is_absolute():
            value["from"] = str(Path.cwd() / value["from"])
        gait = dict(data.get("gait") or {}) if isinstance(data.get("gait"), Mapping) else {}
        section = gait.get(PATH_KEY) if len(parts) == 3 and isinstance(gait.get(PATH_KEY), Mapping) else {}
        gait[PATH_KEY] = {**section, **value}
        data["gait"] = gait
    _refuse_unread_gait_path(data, "--set", spec)


def _options_section(data: Mapping) -> dict | None:
    """The study's options section as the config wrote it (a copy), or None."""
    spec = available_studies().get(data.get("study")) if isinstance(data.get("study"), str) else None
    if spec is None or not spec.options_section or not isinstance(data.get(spec.options_section), Mapping):
        return None
    return copy.deepcopy(dict(data[spec.options_section]))


def _swept(data: Mapping) -> set[str]:
    sweep = data.get("sweep")
    if not isinstance(sweep, Mapping):
        return set()
    return {canonical_sweep_key(k) for k in sweep if isinstance(k, str)} - {None}


def _give_actuators(data: dict, actuators, robot_origin: dict) -> None:
    """Put a robot file's ``actuators:`` into the study's section, where the study has that option
    and the config names none itself."""
    if actuators is None:
        return
    spec = available_studies().get(data.get("study")) if isinstance(data.get("study"), str) else None
    if spec is None or not spec.options_section or spec.options_model is None:
        return
    if ACTUATORS_KEY not in spec.options_model.model_fields:
        return
    section = data.get(spec.options_section)
    section = dict(section) if isinstance(section, Mapping) else {}
    if section.get(ACTUATORS_KEY) is None:
        section[ACTUATORS_KEY] = copy.deepcopy(actuators)
        robot_origin["actuators"] = "robot file"
    data[spec.options_section] = section


def _calibrate_to_speed(data: dict, robot_origin: dict) -> None:
    """Point a calibrated study at the robot's speed instead of the paper's xi_c: the robot file's,
    or ``paper`` (the paper robot's, which the study computes: composing a config runs no physics).

    Only where the study calibrates (its section does not say ``calibrate_xi: null``) and the
    config does not already name a speed.
    """
    spec = available_studies().get(data.get("study")) if isinstance(data.get("study"), str) else None
    if spec is None or not spec.options_section or spec.options_model is None:
        return
    if SPEED_OPTION not in spec.options_model.model_fields:
        return
    section = data.get(spec.options_section)
    section = dict(section) if isinstance(section, Mapping) else {}
    if section.get(SPEED_OPTION) is not None:
        return
    if "calibrate_xi" in section and section["calibrate_xi"] is None:
        return
    speed = robot_origin["calibrate_speed"]
    section[SPEED_OPTION] = PAPER_SPEED if speed is None else speed
    if "xi" in spec.options_model.model_fields:
        section["xi"] = None  # the CoM study's impact velocities: at the robot's own cycle, not xi = 16.27
    data[spec.options_section] = section


def load_composed(path: str | Path, *, robot_file: str | Path | None = None,
                  overrides: Sequence[str] = ()) -> ExperimentConfig:
    """Read, compose and validate a config; its ``origin`` says what it was composed from.

    A value an override set that turns out invalid is reported as ``--set KEY`` with the
    validation message, so the user sees which argument to fix.
    """
    path = Path(path)
    raw = read_yaml(path, str(path))
    data, origin = compose(raw, path, robot_file=robot_file, overrides=overrides)
    try:
        config = parse_config(data, file=str(path), default_name=path.stem)
    except ConfigError as exc:
        keys = [parse_override(text)[0] for text in overrides]
        lines = []
        for key, message in exc.errors:
            # (A robot file's own values were validated when it was read: what is left is the config's.)
            overridden = any(key == k or key.startswith(k + ".") or key.startswith(k + "[") for k in keys)
            lines.append((f"--set {key}" if overridden else key, message))
        raise ConfigError(str(path), lines[0][0], lines[0][1], lines[1:]) from None
    robot = origin.get("robot") or {}
    warnings = tuple(f"robot file {robot['file']}: {robot['ignored_because']}; it ignores "
                     f"{', '.join(robot['ignored'])}" for _ in [0] if robot.get("ignored"))
    return config.model_copy(update={"origin": origin, "warnings": warnings}) if origin else config


def load_config(path: str | Path) -> ExperimentConfig:
    """Read and validate a YAML config (safe loader only): ``load_composed`` with no ``--robot`` and
    no ``--set``. The file's stem is the default ``name``; a missing file, malformed YAML or any
    invalid key or value is a ``ConfigError`` naming the file and the key path."""
    return load_composed(path)  # `robot: {from: FILE}`: composition works on the raw data
