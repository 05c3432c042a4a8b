"""A config's gait taken from an optimum: ``gait: {path: {from: OUT/NAME/optimize.parquet, point: K}}``.

The optimize study's row K becomes the ``gait:`` section (``studies.optimize.tables.gait_overrides``),
before validation, so the composed config is validated, hashed and recorded like one whose gait was
written out by hand (the values are in the config; where they came from is in the manifest's
``composed_from.gait``). Keys written beside ``path`` win, as keys beside a robot file's ``from``
do. Also:

- ``robot.radius`` and ``robot.leg_length`` are the optimum's when the config states neither (the
  gait was optimised for that foot; a config that sweeps the radius sweeps the optimum's gait);
- a calibrated study keeps the optimum's torso angle (``calibrate_xi: null``) unless its section
  states ``calibrate_xi`` or ``calibrate_speed`` itself: the optimum's cycle is part of the design.

A relative path resolves against the config file's folder, as a robot file's does.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .config import ConfigError, canonical_sweep_key

#: The key of a config's gait section that names an optimum.
PATH_KEY = "path"
#: The table an optimize study's result folder holds its optima in.
OPTIMIZE_TABLE = "optimize.parquet"
#: The columns an optimize table has and a gait needs (besides the design variables).
_NEEDED = ("point", "status", "radius", "leg_length", "friction", "step_angle", "torso_angle", "final_slope_h1")


def optimize_table(path: Path) -> Path:
    """``path``, or the optimize table inside it when it is an optimize study's result folder."""
    return path / OPTIMIZE_TABLE if path.is_dir() and (path / OPTIMIZE_TABLE).is_file() else path


def optimum_row(path: Path, point: Any, shown: str, from_key: str = "gait.path.from",
                point_key: str = "gait.path.point") -> dict:
    """Row ``point`` of an optimize table, which must be ok.

    Parameters
    ----------
    path : Path
        The ``optimize.parquet``.
    point : int
        Its ``point`` column's value.
    shown : str
        The file named in errors (the config, or the table itself).
    from_key, point_key : str
        The keys named in errors about the table and about the point (``arcstudy gait`` names its
        argument and option).

    Raises
    ------
    ConfigError
        ``shown: from_key: ...`` for a missing or unreadable file or a table that is not an optimize
        table; ``shown: point_key: ...`` for a missing point or one without an optimum.
    """
    if isinstance(point, bool) or not isinstance(point, int) or point < 0:
        raise ConfigError(shown, point_key, f"expected the sweep point of the optimum (an integer >= 0), "
                                            f"got {point!r}")
    path = optimize_table(path)
    if not path.is_file():
        raise ConfigError(shown, from_key, f"no such file: {path} (an optimize study's optimize.parquet, or its "
                                           f"result folder)")
    import pandas as pd

    try:
        frame = pd.read_parquet(path)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is a config error
        raise ConfigError(shown, from_key, f"{path} is not a readable parquet table ({exc})") from None
    missing = [c for c in _NEEDED if c not in frame.columns]
    if missing:
        raise ConfigError(shown, from_key, f"{path} is not an optimize table (no column "
                                           f"{', '.join(missing)}): expected OUT/NAME/optimize.parquet")
    rows = frame[frame["point"] == point]
    if rows.empty:
        raise ConfigError(shown, point_key, f"{path} has no point {point}; it has points "
                                            f"{', '.join(str(int(p)) for p in frame['point'])}")
    row = rows.iloc[0].to_dict()
    if row["status"] != "ok":
        reason = str(row.get("reason") or "")
        raise ConfigError(shown, point_key, f"point {point} of {path} has no optimum (status "
                                            f"{row['status']!r}{': ' + reason[:200] if reason else ''})")
    return row


def optimum_robot(path: Path, row: Mapping) -> dict:
    """The robot an optimum was found for, as a ``robot:`` section: its radius and leg length, and
    every other value of the optimize config's robot (with that point's swept values) that is not
    the default. Read from the table's provenance; radius and leg length alone for a table without."""
    from .config import SWEEP_KEYS, RobotConfig, dotted_keys
    from .store import read_provenance

    try:
        config = read_provenance(path).get("config") or {}
    except (KeyError, ValueError, OSError):
        config = {}
    robot = dict(config.get("robot") or {})
    for key in config.get("sweep") or {}:
        canonical = canonical_sweep_key(key)
        if canonical in SWEEP_KEYS and SWEEP_KEYS[canonical][0] == "robot" and canonical in row:
            *heads, last = SWEEP_KEYS[canonical][1]
            target = robot
            for head in heads:
                target = target.setdefault(head, {})
            target[last] = float(row[canonical])
    defaults = RobotConfig().model_dump()

    def value(section: Mapping, dotted: str):
        for part in dotted.split(".")[1:]:
            section = section.get(part, {}) if isinstance(section, Mapping) else {}
        return section

    section: dict[str, Any] = {"radius": float(row["radius"]), "leg_length": float(row["leg_length"])}
    for dotted in dotted_keys(robot, "robot"):
        mine = value(robot, dotted)
        if dotted in ("robot.radius", "robot.leg_length") or mine == value(defaults, dotted):
            continue
        *heads, last = dotted.split(".")[1:]
        target = section
        for head in heads:
            target = target.setdefault(head, {})
        target[last] = mine
    return section


def pasted_optimum(path: Path, point: Any, study: str | None = None, shown: str | None = None,
                   from_key: str = "TABLE", point_key: str = "--point") -> dict:
    """The config sections that reproduce an optimum when pasted into a config (``arcstudy gait``).

    Parameters
    ----------
    path : Path
        The ``optimize.parquet``.
    point : int
        The optimum's sweep point.
    study : str, optional
        The study the sections are for: one that calibrates its torso angle gets
        ``<section>: {calibrate_xi: null}``, so that it keeps the optimum's (as ``gait.path`` does).
    shown, from_key, point_key : str
        Named in errors (default: the table, its argument and ``--point``).

    Returns
    -------
    dict
        ``{"robot": ..., "gait": ...}`` and, for a calibrated study, its section: a config with these
        sections composes what ``gait: {path: {from: path, point: point}}`` does (for a robot that
        differs from the default, it also carries the optimize config's robot).
    """
    from ..studies.optimize.tables import gait_overrides
    from .config import study_reads
    from .registry import available_studies

    row = optimum_row(path, point, str(path) if shown is None else shown, from_key, point_key)
    sections = {"robot": optimum_robot(path, row), "gait": gait_overrides(row)}
    if study is not None:
        spec = available_studies().get(study)
        if spec is None:
            raise ConfigError(shown or str(path), "--study", f"unknown study {study!r}; expected one of: "
                                                            f"{', '.join(sorted(available_studies()))}")
        reads = study_reads(spec)
        if reads is not None and not any(key.startswith("gait.") for key in reads):
            raise ConfigError(shown or str(path), "--study", f"the {study} study uses no gait (it reads only "
                                                            f"{', '.join(reads)} of the robot and gait)")
        if spec.options_model is not None and "calibrate_xi" in spec.options_model.model_fields:
            sections[spec.options_section] = {"calibrate_xi": None}
    return sections


def compose_gait_path(data: dict, file: str | Path | None, raw_section: Mapping | None,
                      options_section: str | None, calibrated: bool) -> dict | None:
    """Replace ``gait.path`` in ``data`` (in place) by the optimum's gait; returns its origin.

    Parameters
    ----------
    data : dict
        The config's raw data, robot files already composed.
    file : path, optional
        The config file (relative paths resolve against its folder; named in errors).
    raw_section : mapping or None
        The study's options section as the config wrote it (before any composition).
    options_section : str or None
        The study's options section name.
    calibrated : bool
        The study takes ``calibrate_xi`` / ``calibrate_speed``.

    Returns
    -------
    dict or None
        None when the gait names no optimum; else the provenance: file, point, the optimum's radius,
        objective and check.
    """
    gait = data.get("gait")
    if not (isinstance(gait, Mapping) and PATH_KEY in gait):
        return None
    from ..studies.optimize.tables import gait_overrides

    shown = str(file) if file is not None else "config"
    spec = gait[PATH_KEY]
    if not isinstance(spec, Mapping) or set(spec) != {"from", "point"}:
        raise ConfigError(shown, f"gait.{PATH_KEY}", "expected {from: OUT/NAME/optimize.parquet, point: K}, "
                                                    f"got {spec!r}")
    named = spec["from"]
    if not isinstance(named, str) or not named:
        raise ConfigError(shown, f"gait.{PATH_KEY}.from", f"expected the path of an optimize.parquet, got {named!r}")
    table = Path(named)
    if not table.is_absolute() and file is not None:
        table = Path(file).parent / table
    row = optimum_row(table, spec["point"], shown, f"gait.{PATH_KEY}.from", f"gait.{PATH_KEY}.point")
    beside = {k: v for k, v in gait.items() if k != PATH_KEY}
    data["gait"] = {**gait_overrides(row), **beside}
    robot = dict(data.get("robot") or {})
    sweep = data.get("sweep") if isinstance(data.get("sweep"), Mapping) else {}
    swept = {canonical_sweep_key(k) for k in sweep if isinstance(k, str)}
    adopted = {}
    for name in ("radius", "leg_length"):
        if name not in robot and canonical_sweep_key(name) not in swept:
            robot[name] = adopted[name] = float(row[name])
    data["robot"] = robot
    if calibrated and options_section:
        written = dict(raw_section) if isinstance(raw_section, Mapping) else {}
        if "calibrate_xi" not in written and "calibrate_speed" not in written:
            section = dict(data.get(options_section) or {})
            section.pop("calibrate_speed", None)  # a robot file's speed: the optimum has its own cycle
            section["calibrate_xi"] = None
            data[options_section] = section
    mu = float(row["friction"])
    return {"file": str(table), "point": int(row["point"]), "radius": float(row["radius"]),
            "objective": str(row.get("objective", "")), "xi_c": float(row.get("xi_c", math.nan)),
            "friction": mu if math.isfinite(mu) else None, "sim_checked": bool(row.get("sim_checked", False)),
            "robot_adopted": adopted}


def _resolved_table(named: Any, file: str | Path | None, shown: str, key: str) -> Path:
    if not isinstance(named, str) or not named:
        raise ConfigError(shown, key, f"expected the path of an optimize.parquet (or its folder), got {named!r}")
    table = Path(named)
    if not table.is_absolute() and file is not None:
        table = Path(file).parent / table
    return table


def compose_library_paths(data: dict, file: str | Path | None) -> list[dict]:
    """Replace each ``control.library`` entry's ``path`` in ``data`` (in place) by the optimum's gait
    keys (keys written beside ``path`` win); returns one provenance entry per replaced entry.

    The entry keeps the optimum's torso angle (it states ``torso_angle``, so the terrain study does
    not calibrate it: the optimum's cycle is part of its design), and its gait is walked on the
    point's robot (the library switches gaits of one robot, so the optimum's radius is not adopted)."""
    from ..studies.optimize.tables import gait_overrides

    shown = str(file) if file is not None else "config"
    control = data.get("control")
    sections = [(("control",), control)] if isinstance(control, Mapping) else \
        [(("control", k), c) for k, c in enumerate(control)] if isinstance(control, list) else []
    origins = []
    for prefix, section in sections:
        if not isinstance(section, Mapping) or not isinstance(section.get("library"), list):
            continue
        where = "".join(f"[{p}]" if isinstance(p, int) else (("." if i else "") + p) for i, p in enumerate(prefix))
        library = list(section["library"])
        for k, entry in enumerate(library):
            if not (isinstance(entry, Mapping) and PATH_KEY in entry):
                continue
            key = f"{where}.library[{k}].{PATH_KEY}"
            spec = entry[PATH_KEY]
            if not isinstance(spec, Mapping) or set(spec) != {"from", "point"}:
                raise ConfigError(shown, key, "expected {from: OUT/NAME/optimize.parquet, point: K}, "
                                              f"got {spec!r}")
            table = optimize_table(_resolved_table(spec["from"], file, shown, f"{key}.from"))
            row = optimum_row(table, spec["point"], shown, f"{key}.from", f"{key}.point")
            name = f"optimum {int(row['point'])} of {table.parent.name or table.name}"
            library[k] = {"name": name, **gait_overrides(row), **{n: v for n, v in entry.items() if n != PATH_KEY}}
            origins.append({"entry": f"{where}.library[{k}]", "file": str(table), "point": int(row["point"]),
                            "radius": float(row["radius"]), "objective": str(row.get("objective", ""))})
        target = data["control"] if len(prefix) == 1 else data["control"][prefix[1]]
        data_section = dict(target)
        data_section["library"] = library
        if len(prefix) == 1:
            data["control"] = data_section
        else:
            data["control"][prefix[1]] = data_section
    return origins
