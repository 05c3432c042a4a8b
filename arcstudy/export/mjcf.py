"""The biped as MJCF, the model format of MuJoCo.

The model is the tool's (``arcstudy.export`` gives the joint coordinates): a planar floating base
at the hip (slide x, slide z, hinge), hips as hinges and prismatic knees as slides, each with a
motor; the arc feet are cylinders of radius R about the lateral axis whose lowest point is the leg
tip. Only the feet touch the ground (not each other: in the planar model they are in different
planes). The masses, centres of mass and inertias are set by ``<inertial>``, so the geoms carry
none. Out-of-plane inertias are set equal to the in-plane one (they do not enter a planar motion).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

from .model import FOOT_WIDTH, VISUAL_RADIUS, foot_radius, num, robot_links

#: Lateral offset of leg a (+) and leg b (-) from the torso's plane [m] (visual only: planar joints).
LEG_OFFSET = 0.06


@dataclass(frozen=True)
class MujocoContact:
    """MuJoCo's contact and integration settings; the defaults are ``simulation.mujoco``'s (a stiffer
    contact and a finer step than MuJoCo's own 0.02 s and 0.002 s, and Coulomb's elliptic cone).

    Attributes
    ----------
    timestep : float
        Physics time step [s].
    solref : (float, float)
        Contact time constant [s] and damping ratio [-] (MuJoCo clamps the time constant to at
        least 2 timesteps).
    solimp : (float, float, float, float, float)
        Impedance d0, d_width, width [m], midpoint, power [-].
    friction : float
        Coulomb coefficient of the feet on the ground [-].
    cone : {"elliptic", "pyramidal"}
        Friction cone (elliptic is Coulomb's).
    integrator : {"Euler", "implicitfast", "RK4"}
    """

    timestep: float = 1e-4
    solref: tuple = (0.002, 1.0)
    solimp: tuple = (0.9, 0.95, 0.001, 0.5, 2.0)
    friction: float = 1.0
    cone: str = "elliptic"
    integrator: str = "Euler"


def _attrs(**items) -> str:
    return " ".join(f"{key}={quoteattr(str(value))}" for key, value in items.items())


def _vec(*values) -> str:
    return " ".join(num(v) for v in values)


def mjcf(robot, name: str = "arcstudy_biped", contact: MujocoContact = MujocoContact(),
         boxes=None) -> str:
    """MJCF text of the robot on flat ground (a plane at z = 0) or on boxes.

    Parameters
    ----------
    robot : RobotParams
    name : str
    contact : MujocoContact
    boxes : sequence of (x_low, x_high, top), optional
        Ground made of boxes, each spanning [x_low, x_high] [m] with its top at ``top`` [m]; the
        plane is then left out.
    """
    links = robot_links(robot)
    leg = float(robot.leg_length)
    radius = foot_radius(robot)
    torso = links["torso"]
    lines = [
        f"<mujoco {_attrs(model=name)}>",
        "  <!-- arcstudy export: the planar five-link biped with prismatic knees and arc feet.",
        "       qpos = [x_H, y_H, alpha, th_a, l_a, th_b, l_b]: hip position [m], torso angle [rad],",
        "       torso -> leg angles [rad] and hip -> tip leg lengths [m] (the joints' ref keeps the",
        "       tool's coordinates; hinges turn about -y: counter-clockwise in the x-z plane). -->",
        f"  <compiler {_attrs(angle='radian', inertiafromgeom='auto', autolimits='true')}/>",
        f"  <option {_attrs(timestep=num(contact.timestep), gravity=_vec(0, 0, -robot.gravity), cone=contact.cone, integrator=contact.integrator)}/>",
        "  <default>",
        f"    <geom {_attrs(contype=0, conaffinity=0, group=1, rgba='0.6 0.6 0.7 1')}/>",
        "  </default>",
        "  <worldbody>",
        f"    <light {_attrs(pos='0 -3 3', dir='0 1 -1')}/>",
    ]
    ground = dict(contype=0, conaffinity=1, condim=3, friction=_vec(contact.friction, 0.005, 0.0001),
                  solref=_vec(*contact.solref), solimp=_vec(*contact.solimp), group=0, rgba="0.8 0.8 0.75 1")
    if not boxes:
        lines.append(f"    <geom {_attrs(name='floor', type='plane', size='50 1 0.1', **ground)}/>")
    else:
        for i, (x_lo, x_hi, top) in enumerate(boxes):
            depth = 0.5
            lines.append(f"    <geom {_attrs(name=f'ground_{i}', type='box', size=_vec((x_hi - x_lo) / 2, 1.0, depth / 2), pos=_vec((x_lo + x_hi) / 2, 0, top - depth / 2), **ground)}/>")
    lines += [
        f"    <body {_attrs(name='torso', pos=_vec(0, 0, leg))}>",
        f"      <joint {_attrs(name='base_x', type='slide', axis='1 0 0', ref=num(0.0))}/>",
        f"      <joint {_attrs(name='base_z', type='slide', axis='0 0 1', ref=num(leg))}/>",
        f"      <joint {_attrs(name='base_pitch', type='hinge', axis='0 -1 0', ref=num(0.0))}/>",
        f"      <inertial {_attrs(pos=_vec(0, 0, torso.com_z), mass=num(torso.mass), diaginertia=_vec(torso.inertia, torso.inertia, torso.inertia))}/>",
        f"      <geom {_attrs(name='torso_visual', type='capsule', fromto=_vec(0, 0, 0, 0, 0, max(2 * torso.com_z, 0.1)), size=num(VISUAL_RADIUS * 2))}/>",
    ]
    for side, offset in (("a", LEG_OFFSET), ("b", -LEG_OFFSET)):
        thigh, shank = links[f"thigh_{side}"], links[f"shank_{side}"]
        lines += [
            f"      <body {_attrs(name=f'thigh_{side}', pos=_vec(0, offset, 0))}>",
            f"        <joint {_attrs(name=f'hip_{side}', type='hinge', axis='0 -1 0', ref=num(math.pi))}/>",
            f"        <inertial {_attrs(pos=_vec(0, 0, thigh.com_z), mass=num(thigh.mass), diaginertia=_vec(thigh.inertia, thigh.inertia, thigh.inertia))}/>",
            f"        <geom {_attrs(name=f'thigh_{side}_visual', type='capsule', fromto=_vec(0, 0, 0, 0, 0, -0.5 * leg), size=num(VISUAL_RADIUS * 1.5))}/>",
            f"        <body {_attrs(name=f'shank_{side}', pos=_vec(0, 0, -leg))}>",
            f"          <joint {_attrs(name=f'knee_{side}', type='slide', axis='0 0 -1', ref=num(leg))}/>",
            f"          <inertial {_attrs(pos=_vec(0, 0, shank.com_z), mass=num(shank.mass), diaginertia=_vec(shank.inertia, shank.inertia, shank.inertia))}/>",
            f"          <geom {_attrs(name=f'shank_{side}_visual', type='capsule', fromto=_vec(0, 0, min(radius, 0.5 * leg), 0, 0, 0.6 * leg), size=num(VISUAL_RADIUS))}/>",
            f"          <geom {_attrs(name=f'foot_{side}', type='cylinder', pos=_vec(0, 0, radius), zaxis='0 1 0', size=_vec(radius, FOOT_WIDTH / 2), contype=1, conaffinity=0, condim=3, friction=_vec(contact.friction, 0.005, 0.0001), solref=_vec(*contact.solref), solimp=_vec(*contact.solimp), group=0, rgba='0.3 0.5 0.8 0.6')}/>",
            "        </body>",
            "      </body>",
        ]
    lines += [
        "    </body>",
        "  </worldbody>",
        "  <actuator>",
    ]
    for joint in ("knee_a", "knee_b", "hip_a", "hip_b"):
        lines.append(f"    <motor {_attrs(name=joint, joint=joint, gear='1')}/>")
    lines += ["  </actuator>", "</mujoco>", ""]
    return "\n".join(lines)
