"""The biped as URDF, for ROS tools.

URDF has no planar floating base and no joint offset, so the base is a chain of two prismatic
joints (x, z) and a revolute one (pitch) through massless links from ``world``, and every joint's
zero is the robot standing on straight legs of length ``leg_length`` (``arcstudy.export`` gives
the offsets to the tool's coordinates). Hinges turn about -y (counter-clockwise in the x-z plane).
The arc feet are cylinders of radius R about the lateral axis (collision and visual); the masses,
centres of mass and inertias are the robot file's, out-of-plane inertias equal to the in-plane one.
"""

from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

from .mjcf import LEG_OFFSET
from .model import FOOT_WIDTH, VISUAL_RADIUS, foot_radius, num, robot_links

#: Joint limits written into the URDF (URDF requires them on revolute and prismatic joints).
EFFORT_LIMIT = 1000.0
VELOCITY_LIMIT = 100.0


def _attrs(**items) -> str:
    return " ".join(f"{key}={quoteattr(str(value))}" for key, value in items.items())


def _vec(*values) -> str:
    return " ".join(num(v) for v in values)


def _inertial(link, indent: str) -> list[str]:
    i = num(link.inertia)
    return [f"{indent}<inertial>",
            f"{indent}  <origin {_attrs(xyz=_vec(0, 0, link.com_z), rpy='0 0 0')}/>",
            f"{indent}  <mass {_attrs(value=num(link.mass))}/>",
            f"{indent}  <inertia {_attrs(ixx=i, ixy='0', ixz='0', iyy=i, iyz='0', izz=i)}/>",
            f"{indent}</inertial>"]


def _joint(name, kind, parent, child, xyz, axis, lower, upper) -> list[str]:
    return [f"  <joint {_attrs(name=name, type=kind)}>",
            f"    <parent {_attrs(link=parent)}/>",
            f"    <child {_attrs(link=child)}/>",
            f"    <origin {_attrs(xyz=xyz, rpy='0 0 0')}/>",
            f"    <axis {_attrs(xyz=axis)}/>",
            f"    <limit {_attrs(lower=num(lower), upper=num(upper), effort=num(EFFORT_LIMIT), velocity=num(VELOCITY_LIMIT))}/>",
            "  </joint>"]


def _capsule(z0, z1, radius, indent) -> list[str]:
    length = abs(z1 - z0)
    return [f"{indent}<visual>",
            f"{indent}  <origin {_attrs(xyz=_vec(0, 0, 0.5 * (z0 + z1)), rpy='0 0 0')}/>",
            f"{indent}  <geometry><cylinder {_attrs(radius=num(radius), length=num(length))}/></geometry>",
            f"{indent}</visual>"]


def urdf(robot, name: str = "arcstudy_biped") -> str:
    """URDF text of the robot."""
    links = robot_links(robot)
    leg = float(robot.leg_length)
    radius = foot_radius(robot)
    lines = ['<?xml version="1.0"?>',
             f"<robot {_attrs(name=name)}>",
             "  <!-- arcstudy export: the planar five-link biped with prismatic knees and arc feet.",
             "       Joint zero = standing on straight legs of length leg_length. Against the tool:",
             "       base_x = x_H, base_z = y_H - leg_length, base_pitch = alpha (torso angle),",
             "       hip_i = th_i - pi, knee_i = l_i - leg_length (hinges about -y: counter-clockwise). -->",
             '  <link name="world"/>', '  <link name="base_x_link"/>', '  <link name="base_z_link"/>',
             '  <link name="torso">', *_inertial(links["torso"], "    "),
             *_capsule(0.0, max(2 * links["torso"].com_z, 0.1), 2 * VISUAL_RADIUS, "    "),
             "  </link>"]
    lines += _joint("base_x", "prismatic", "world", "base_x_link", "0 0 0", "1 0 0", -1000.0, 1000.0)
    lines += _joint("base_z", "prismatic", "base_x_link", "base_z_link", _vec(0, 0, leg), "0 0 1", -leg, 10.0)
    lines += _joint("base_pitch", "revolute", "base_z_link", "torso", "0 0 0", "0 -1 0", -math.pi, math.pi)
    for side, offset in (("a", LEG_OFFSET), ("b", -LEG_OFFSET)):
        thigh, shank = links[f"thigh_{side}"], links[f"shank_{side}"]
        lines += [f"  <link {_attrs(name=thigh.name)}>", *_inertial(thigh, "    "),
                  *_capsule(0.0, -0.5 * leg, 1.5 * VISUAL_RADIUS, "    "), "  </link>",
                  f"  <link {_attrs(name=shank.name)}>", *_inertial(shank, "    "),
                  *_capsule(min(radius, 0.5 * leg), 0.6 * leg, VISUAL_RADIUS, "    ")]
        for tag in ("visual", "collision"):
            lines += [f"    <{tag}>",
                      f"      <origin {_attrs(xyz=_vec(0, 0, radius), rpy=_vec(math.pi / 2, 0, 0))}/>",
                      f"      <geometry><cylinder {_attrs(radius=num(radius), length=num(FOOT_WIDTH))}/></geometry>",
                      f"    </{tag}>"]
        lines.append("  </link>")
        lines += _joint(f"hip_{side}", "revolute", "torso", thigh.name, _vec(0, offset, 0), "0 -1 0",
                        -math.pi, math.pi)
        lines += _joint(f"knee_{side}", "prismatic", thigh.name, shank.name, _vec(0, 0, -leg), "0 0 -1",
                        -leg, leg)
    lines += ["</robot>", ""]
    return "\n".join(lines)
