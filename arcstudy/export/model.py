"""The links of the exported robot, from ``RobotParams`` (``docs/model.md`` §1)."""

from __future__ import annotations

from dataclasses import dataclass

#: Smallest foot radius the exported cylinders take [m]: an R = 0 point foot becomes a cylinder of
#: this radius whose lowest point is still the leg tip (docs/decisions/D150).
MIN_FOOT_RADIUS = 1e-3
#: Width of the foot cylinders along the lateral axis [m] (a visual and contact size only).
FOOT_WIDTH = 0.05
#: Radius of the visual capsules of the links [m] (no mass, no contact).
VISUAL_RADIUS = 0.02


@dataclass(frozen=True)
class Link:
    """One rigid link: mass [kg], CoM along its frame's z axis [m], inertia about the lateral axis
    through the CoM [kg m^2]."""

    name: str
    mass: float
    com_z: float
    inertia: float


def robot_links(robot) -> dict[str, Link]:
    """The torso, the thighs and the shanks (each with its foot), in their joint frames.

    Frames (z up the torso, down the leg as seen from the frame's parent at the standing pose):

    * torso: origin at the hip; CoM ``S`` up the torso (+z).
    * thigh: origin at the hip; CoM ``f`` down the leg (-z).
    * shank: origin at the leg tip (the lowest point of the arc foot); CoM ``s`` up the leg (+z);
      the arc's centre ``R`` up the leg.
    """
    links = {"torso": Link("torso", robot.torso_mass, robot.torso_com, robot.torso_inertia)}
    for side in ("a", "b"):
        links[f"thigh_{side}"] = Link(f"thigh_{side}", robot.thigh_mass, -robot.thigh_com, robot.thigh_inertia)
        links[f"shank_{side}"] = Link(f"shank_{side}", robot.shank_mass, robot.shank_com, robot.shank_inertia)
    return links


def foot_radius(robot) -> float:
    """Radius of the exported foot cylinder [m]: R, at least ``MIN_FOOT_RADIUS``."""
    return max(float(robot.radius), MIN_FOOT_RADIUS)


def num(x: float) -> str:
    """A float as text that reads back to the same float."""
    return repr(float(x))
