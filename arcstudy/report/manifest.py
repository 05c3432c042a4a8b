"""A result folder's manifest, typed: its resolved config validated by the sweep's own schema.

The report never reads ``manifest["config"]`` key by key with defaults of its own (a fallback leg
length, weights of 1): it asks this module for the robot, the gait, the study's options or the
sweep, which the sweep's models (``arcstudy.sweep.config.parse_config``) give with their declared
defaults. A config that no longer validates (written by an older version of the tool) is a
:class:`ManifestConfigError`, which the report turns into exit 2 naming the manifest. A folder of a
study this process does not know (a plugin not loaded) gets its robot and gait validated by their
sections' models and no options: the report shows its tables, no figure.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from ..model.params import GaitParams, RobotParams
from ..sweep.config import ConfigError, ExperimentConfig, GaitConfig, RobotConfig, parse_config, study_reads
from ..sweep.registry import available_studies


class ManifestConfigError(ValueError):
    """The manifest's resolved config does not validate (or names no study)."""


@dataclass(frozen=True)
class TypedConfig:
    """What a result folder was computed with.

    Attributes
    ----------
    config : ExperimentConfig or None
        The validated config (sweep resolved: canonical keys to their values); None for a study
        this process does not know.
    robot, gait : RobotParams, GaitParams
        The config's robot and gait (a swept key at the config's own value; the tables hold each
        point's).
    options : pydantic model or None
        The study's own section (``StabilityOptions`` ...), defaults filled in; None for a study
        without options.
    """

    config: ExperimentConfig | None
    robot: RobotParams
    gait: GaitParams
    options: Any
    swept: tuple[tuple[str, tuple[float, ...]], ...] = ()
    unknown_reproduces: tuple[str, ...] = ()

    @property
    def reproduces(self) -> tuple[str, ...]:
        """The paper's figures and tables the config says it reproduces (``("fig05", "fig06")``),
        validated against its study's; ``()``: none."""
        return tuple(self.config.reproduces) if self.config is not None else self.unknown_reproduces

    @property
    def sweep(self) -> dict[str, tuple[float, ...]]:
        """Swept keys (canonical: ``radius``, ``torso.mass``), outermost first, and their values."""
        return dict(self.config.sweep) if self.config is not None else dict(self.swept)

    def option(self, name: str, default: Any = None) -> Any:
        """The study's option ``name`` (its model's default if the config leaves it out); ``default``
        only when the study has no such option."""
        return getattr(self.options, name, default) if self.options is not None else default


def _config_data(manifest: Mapping) -> dict:
    config = manifest.get("config")
    data = dict(config) if isinstance(config, Mapping) else {}
    if "study" not in data and manifest.get("study"):
        data["study"] = manifest["study"]
    if "name" not in data and manifest.get("name"):
        data["name"] = manifest["name"]
    return data


@lru_cache(maxsize=64)
def _typed(text: str, known: bool) -> TypedConfig:
    data = json.loads(text)
    if not known:
        return _sections_only(data)
    reads = study_reads(available_studies()[data["study"]])
    try:
        if reads is None:
            config = parse_config(data)
            return TypedConfig(config=config, robot=config.robot.to_params(), gait=config.gait.to_params(),
                               options=config.options)
        # A resolved config holds every robot and gait key; a study that reads only some (the passive
        # walker: radius, gravity) refuses the others in a config file, not in its own record.
        pruned = {**data, **{section: _only(data.get(section), section, reads) for section in ("robot", "gait")}}
        config = parse_config(pruned)
    except ConfigError as error:
        raise ManifestConfigError(str(error).replace("\n", "; ")) from None
    sections = _sections_only(data)
    return TypedConfig(config=config, robot=sections.robot, gait=sections.gait, options=config.options)


def _only(section, prefix: str, keys) -> dict:
    """The entries of a (nested) config section whose dotted key (``robot.radius``) is in ``keys``."""
    out: dict = {}
    for name, value in (section or {}).items():
        if isinstance(value, Mapping):
            inner = _only(value, f"{prefix}.{name}", keys)
            if inner:
                out[name] = inner
        elif f"{prefix}.{name}" in keys:
            out[name] = value
    return out


def _sections_only(data: Mapping) -> TypedConfig:
    """The robot and gait of a config whose study is unknown here, validated by their models."""
    from pydantic import ValidationError

    try:
        robot = RobotConfig.model_validate(data.get("robot") or {}).to_params()
        gait = GaitConfig.model_validate(data.get("gait") or {}).to_params()
    except ValidationError as error:
        raise ManifestConfigError(str(error).replace("\n", "; ")) from None
    sweep = data.get("sweep") if isinstance(data.get("sweep"), Mapping) else {}
    swept = tuple((str(k), tuple(v)) for k, v in sweep.items() if isinstance(v, (list, tuple)))
    reproduces = data.get("reproduces")
    reproduces = tuple(str(key) for key in reproduces) if isinstance(reproduces, (list, tuple)) else ()
    return TypedConfig(config=None, robot=robot, gait=gait, options=None, swept=swept,
                       unknown_reproduces=reproduces)


def typed_config(manifest: Mapping) -> TypedConfig:
    """The manifest's resolved config, validated (cached per config).

    Raises
    ------
    ManifestConfigError
        It does not validate, or names no study.
    """
    data = _config_data(manifest)
    if "study" not in data:
        raise ManifestConfigError("the manifest names no study")
    return _typed(json.dumps(data, default=str), str(data["study"]) in available_studies())


def robot_of(manifest: Mapping, radius: float | None = None) -> RobotParams:
    """The folder's robot; ``radius`` [m] replaces the config's foot radius (a swept point's)."""
    robot = typed_config(manifest).robot
    return robot if radius is None else robot.replace(radius=float(radius))


def gait_of(manifest: Mapping) -> GaitParams:
    """The folder's gait (the config's values; a swept key's per-point value is in the tables)."""
    return typed_config(manifest).gait


def options_of(manifest: Mapping) -> Any:
    """The study's options model, defaults filled in (None for a study without options)."""
    return typed_config(manifest).options


def reproduces_of(manifest: Mapping) -> tuple[str, ...]:
    """The paper's figures and tables the folder's config reproduces, in its order (``()``: none):
    which paper figures the report draws for it, and where its section goes."""
    return typed_config(manifest).reproduces


def sweep_of(manifest: Mapping) -> dict[str, tuple[float, ...]]:
    """The swept keys and their values, outermost first ({} for one point)."""
    return typed_config(manifest).sweep
