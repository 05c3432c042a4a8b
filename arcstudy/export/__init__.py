"""Export the biped to other engines' robot formats: MJCF (MuJoCo) and URDF (ROS tools).

``robot_links(robot)`` is the one description both writers use: the five links with their masses,
centres of mass and inertias from the robot file, the joint frames and the arc feet. The planar
model lives in the x-z plane (x forward, z up); every hinge turns about -y, so that a positive
angle is counter-clockwise as seen with x to the right and z up, the tool's convention
(``docs/model.md`` §2).

Joint coordinates, against the tool's single-support ``q = [l1, l2, th1, th2, th3]`` with leg
``a`` the stance leg:

==========  ======================  =================================  ===========================
joint       MJCF qpos               URDF joint value                   tool
==========  ======================  =================================  ===========================
base_x      x_H                     x_H                                hip x (rolling: -R th3 - (l1 - R) sin th3)
base_z      y_H                     y_H - leg_length                   hip height (R + (l1 - R) cos th3)
base_pitch  alpha                   alpha                              torso angle th3 - th1 + pi
hip_a       th1                     th1 - pi                           angle torso -> leg a
knee_a      l1                      l1 - leg_length                    hip -> tip of leg a
hip_b       th2                     th2 - pi                           angle torso -> leg b
knee_b      l2                      l2 - leg_length                    hip -> tip of leg b
==========  ======================  =================================  ===========================

MJCF keeps the tool's coordinates through each joint's ``ref`` (the body-defined pose is the robot
standing on both feet with straight legs of length ``leg_length``); URDF has no ``ref``, so its
zero pose is that standing pose and the values are offset as above.
"""

from __future__ import annotations

from .model import FOOT_WIDTH, MIN_FOOT_RADIUS, Link, robot_links
from .mjcf import MujocoContact, mjcf
from .urdf import urdf

FORMATS = ("mjcf", "urdf")

__all__ = ["FOOT_WIDTH", "FORMATS", "Link", "MIN_FOOT_RADIUS", "MujocoContact", "export_robot", "mjcf",
           "robot_links", "urdf"]


def export_robot(robot, fmt: str, name: str = "arcstudy_biped") -> str:
    """The robot as MJCF or URDF text.

    Parameters
    ----------
    robot : RobotParams
    fmt : {"mjcf", "urdf"}
    name : str
        The model's name in the file.
    """
    if fmt == "mjcf":
        return mjcf(robot, name=name)
    if fmt == "urdf":
        return urdf(robot, name=name)
    raise ValueError(f"unknown format {fmt!r}; expected one of {', '.join(FORMATS)}")
