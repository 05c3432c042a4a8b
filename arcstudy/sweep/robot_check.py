"""What a designer checks first in a robot file (``arcstudy robot FILE``): masses, CoM, inertias.

Pure arithmetic on the validated parameters (no physics model is loaded), so it answers at once.
Implausible values are warnings, not errors: a robot may be unusual on purpose.

Example
-------
>>> summary = check_robot("robots/heavy-torso.yaml")     # doctest: +SKIP
>>> round(summary.total_mass, 2), summary.warnings        # doctest: +SKIP
(28.4, [])
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from pydantic import BaseModel

from .compose import read_robot_file
from .config import RobotConfig

#: A link heavier than the torso by this factor is flagged (the model's legs are light) [-].
HEAVY_LINK_RATIO = 10.0


@dataclass
class RobotSummary:
    """The figures ``arcstudy robot`` prints; lengths in m, masses in kg, inertias in kg m^2."""

    file: str
    robot: RobotConfig
    calibrate_speed: float | None
    total_mass: float
    com_height: float
    leg_inertia_hip: float
    pendulum_frequency: float
    defaults: list[tuple[str, float, str]] = field(default_factory=list)  # (key path, default, unit)
    warnings: list[str] = field(default_factory=list)

    def lines(self) -> list[str]:
        """The report, one line each (warnings not included: they go to stderr)."""
        r = self.robot
        rows = [
            ("robot", f"{Path(self.file).stem} ({self.file})"),
            ("total mass M", f"{self.total_mass:.4g} kg (torso {r.torso.mass:g} + 2 x (thigh {r.thigh.mass:g} "
                             f"+ shank {r.shank.mass:g}))"),
            ("standing CoM height", f"{self.com_height:.4g} m above the ground (legs vertical, l = "
                                    f"{r.leg_length:g} m, torso upright)"),
            ("leg inertia about hip", f"{self.leg_inertia_hip:.4g} kg m^2 per leg "
                                      "(I_f + m_f f^2 + I_s + m_s (l - s)^2)"),
            ("pendulum frequency", f"{self.pendulum_frequency:.4g} rad/s = sqrt(g / CoM height) "
                                   f"({self.pendulum_frequency / (2 * math.pi):.3g} Hz)"),
            ("calibrate_speed", f"{self.calibrate_speed:g} m/s" if self.calibrate_speed is not None else
             "not set: calibrated studies walk at the paper robot's speed on its calibrated cycle "
             "(R = 0.5 m, xi_c = 16.27)"),
            ("defaults taken", ", ".join(f"{k} = {v:g} {unit}".rstrip() for k, v, unit in self.defaults)
             or "none (every key set)"),
        ]
        return [f"{key + ':':<23}{value}" for key, value in rows]


def _unset(given: dict, model: type, prefix: str = "") -> list[tuple[str, float, str]]:
    """Key paths, default values and units of the model's scalars that ``given`` does not set."""
    missing = []
    for name, info in model.model_fields.items():
        annotation = info.annotation
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            missing += _unset(given.get(name) or {}, annotation, f"{prefix}{name}.")
        elif name not in given:
            units = re.findall(r"\[([^\]]+)\]", info.description or "")  # "... [m]; 0 is a point foot"
            missing.append((f"{prefix}{name}", info.default, units[-1] if units else ""))
    return missing


def check_robot(path: str | Path) -> RobotSummary:
    """Validate a robot file and compute what a designer checks first.

    Raises
    ------
    ConfigError
        On an invalid file (naming the file and the key path).
    """
    given, speed = read_robot_file(path)
    robot = RobotConfig.model_validate(given)
    t, f, s, leg = robot.torso, robot.thigh, robot.shank, robot.leg_length
    total = t.mass + 2.0 * (f.mass + s.mass)
    # Standing straight on the leg tips: hip at height l, thigh CoM at l - f, shank CoM at s.
    com = (t.mass * (leg + t.com) + 2.0 * (f.mass * (leg - f.com) + s.mass * s.com)) / total
    leg_inertia = f.inertia + f.mass * f.com ** 2 + s.inertia + s.mass * (leg - s.com) ** 2
    summary = RobotSummary(file=str(path), robot=robot, calibrate_speed=speed, total_mass=total,
                           com_height=com, leg_inertia_hip=leg_inertia,
                           pendulum_frequency=math.sqrt(robot.gravity / com) if com > 0 else math.nan,
                           defaults=_unset(given, RobotConfig))
    warn = summary.warnings.append
    if com <= 0:
        warn(f"the standing CoM is {com:.3g} m, at or below the ground: no pendulum frequency")
    if f.com > leg:
        warn(f"thigh.com = {f.com:g} m: the thigh's CoM is below the leg tip (leg length {leg:g} m)")
    if s.com > leg:
        warn(f"shank.com = {s.com:g} m: the shank's CoM is above the hip (leg length {leg:g} m)")
    if t.com > leg:
        warn(f"torso.com = {t.com:g} m: the torso's CoM is more than a leg length ({leg:g} m) above the hip")
    for name, link in (("thigh", f), ("shank", s)):
        if link.mass > HEAVY_LINK_RATIO * t.mass:
            warn(f"{name}.mass = {link.mass:g} kg is more than {HEAVY_LINK_RATIO:g}x the torso's {t.mass:g} kg")
    if robot.radius > 2.0 * leg:
        warn(f"radius = {robot.radius:g} m is more than twice the leg length ({leg:g} m)")
    return summary
