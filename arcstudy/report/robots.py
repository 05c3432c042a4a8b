"""Which robot a report is about: the paper's, or one from a robot file (``make report ROBOT=...``).

Read from the manifests: the resolved config's ``robot`` section (what was simulated) and the
``composed_from`` record of the sweep (the robot file's name and the speed its calibrated studies
walk at, with where that speed came from). The report's title, its provenance, the Table 2 figure
and the claims table use it: the claims that compare with the paper's own numbers only mean
something for the paper's robot.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from ..model.paper import PAPER_SPEED
from ..model.params import ROBOT, RobotParams
from .manifest import reproduces_of, robot_of, typed_config

#: The robot parameters compared with Table 1's: every declared one (``model.params.ROBOT``) but the
#: foot radius, which the studies sweep; a new parameter is compared without an edit here.
COMPARED = tuple(param.attr for param in ROBOT if param.attr != "radius")
#: Where the paper robot's reference speed is taken (``calibrate_speed: paper``, ``analysis.speed.paper_speed``).
PAPER_SPEED_SOURCE = "the paper robot's speed on its calibrated cycle (R = 0.5 m, ξ_c = 16.27)"


def robot_values(manifest: Mapping) -> dict[str, float]:
    """The manifest's robot as flat ``RobotParams`` names (``torso_mass``), the compared ones."""
    robot = robot_of(manifest)
    return {name: float(getattr(robot, name)) for name in COMPARED}


def is_paper_robot(manifest: Mapping) -> bool:
    """Whether the result directory's robot is Table 1's (any foot radius)."""
    default = RobotParams()
    return all(abs(value - getattr(default, name)) <= 1e-12 * max(1.0, abs(value))
               for name, value in robot_values(manifest).items())


@dataclass(frozen=True)
class ReportRobot:
    """The robot of a whole report.

    Attributes
    ----------
    name : str
        The robot file's stem (``heavy-torso``), ``"paper"`` for Table 1's robot, else ``"custom"``.
    file : str or None
        The robot file, when the sweeps were composed from one.
    is_paper : bool
        Every result directory has Table 1's robot.
    speed : float or None
        The speed [m/s] the calibrated studies walk at, when they calibrated to a speed.
    speed_source : str
        Where that speed came from (the robot file, or the paper robot's cycle).
    """

    name: str
    file: str | None
    is_paper: bool
    speed: float | None
    speed_source: str

    def title(self, default: str) -> str:
        """The report title: the default for the paper's robot, else naming the robot."""
        return default if self.is_paper and self.file is None else f"{default}: robot {self.name}"

    def note(self) -> str:
        """One sentence for the page header; empty for the paper's robot run without a robot file."""
        if self.is_paper and self.file is None:
            return ""
        text = f"Robot {self.name}" + (f" (from {self.file})" if self.file else "")
        text += "." if not self.is_paper else ": Table 1's values."
        if self.speed is not None:
            text += (f" Calibrated studies choose the torso angle at impact so that the cycle walks at "
                     f"{self.speed:.4g} m/s, stated by the robot file, instead of ξ_c = 16.27.")
        elif self.speed_source == "paper robot":  # `calibrate_speed: paper`, resolved by each study
            text += (f" Calibrated studies choose the torso angle at impact so that the cycle walks at "
                     f"{PAPER_SPEED_SOURCE}, since the robot file states none, instead of ξ_c = 16.27.")
        if not self.is_paper:
            text += " Claims that compare with the paper's own numbers are marked “paper's robot only”."
        return text


def calibrated_speed(manifest: Mapping) -> float | None:
    """The ``calibrate_speed`` [m/s] of the study's options, if it calibrates to a number."""
    value = typed_config(manifest).option("calibrate_speed")
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None


def calibrated_to_paper_speed(manifest: Mapping) -> bool:
    """Whether the study's options say ``calibrate_speed: paper`` (the paper robot's speed)."""
    return typed_config(manifest).option("calibrate_speed") == PAPER_SPEED


def composed_robot(manifest: Mapping) -> Mapping:
    """The ``composed_from.robot`` record of a manifest ({} when the sweep had no robot file)."""
    origin = manifest.get("composed_from") or {}
    robot = origin.get("robot") if isinstance(origin, Mapping) else None
    return robot if isinstance(robot, Mapping) else {}


def deciding_manifests(manifests: Iterable[Mapping]) -> list[Mapping]:
    """The directories whose robot is the report's: those of the paper's figures and tables.

    A report may hold extra studies of another robot beside the paper's (the radius-choice
    comparison of the heavy-torso robot): they do not make the whole report another robot's. With
    no paper figure among them, every directory decides.
    """
    manifests = list(manifests)
    paper = [m for m in manifests if reproduces_of(m)]
    return paper or manifests


def report_robot(manifests: Iterable[Mapping]) -> ReportRobot:
    """The robot of the report's paper-figure directories (the first robot file named wins)."""
    manifests = deciding_manifests(manifests)
    records = [composed_robot(m) for m in manifests]
    named = next((r for r in records if r.get("name")), {})
    is_paper = all(is_paper_robot(m) for m in manifests)
    speeds = [r for r in records if r.get("calibrate_speed") is not None or r.get("speed_source") == "paper robot"]
    speed = speeds[0] if speeds else {}
    name = str(named.get("name") or ("paper" if is_paper else "custom"))
    return ReportRobot(name=name, file=named.get("file"), is_paper=is_paper,
                       speed=speed.get("calibrate_speed"), speed_source=str(speed.get("speed_source", "")))


def robot_provenance(manifest: Mapping) -> str | None:
    """The provenance line: robot file, its speed and the --set overrides; None when neither."""
    origin = manifest.get("composed_from") or {}
    robot = composed_robot(manifest)
    parts = []
    if robot:
        parts.append(f"{robot.get('name')} ({robot.get('file')})")
        if robot.get("calibrate_speed") is not None:
            parts.append(f"calibrated to {robot['calibrate_speed']:.4g} m/s ({robot.get('speed_source')})")
        elif robot.get("speed_source") == "paper robot":
            parts.append(f"calibrated to {PAPER_SPEED_SOURCE}")
    overrides = origin.get("overrides") if isinstance(origin, Mapping) else None
    if overrides:
        parts.append("--set " + " --set ".join(map(str, overrides)))
    if not parts and not is_paper_robot(manifest):
        parts.append("custom robot: see Table 1 / the config below")
    return "; ".join(parts) or None
