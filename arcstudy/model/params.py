"""Physical parameters of the biped and of the gait.

Every number here is a default (``MODEL.md`` §1, Table 1 of the paper and its reading); a config can
change each of them. SI units throughout.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

#: Slopes dh_d/dth3 of the four outputs just before impact, read off the paper's eq. 59 at th3 = -0.12
#: (interlink angle, torso angle, stance leg length, swing leg length) [rad/rad, rad/rad, m/rad, m/rad].
PAPER_FINAL_SLOPES = (-1.959028, -1.024e-5, 0.2013856, -0.476356)


@dataclass(frozen=True)
class RobotParams:
    """The machine: five links, two identical legs ending in circular-arc feet.

    Parameters
    ----------
    radius : float
        Foot radius R [m]; 0 is a point foot.
    leg_length : float
        Leg length (hip to leg tip) at impact [m]; a gait parameter of the reference path, kept here
        because the paper ties the stability edge to it.
    torso_mass, torso_inertia, torso_com : float
        m_T [kg], I_T about its own CoM [kg m^2], S = distance hip -> torso CoM, up the torso [m].
    thigh_mass, thigh_inertia, thigh_com : float
        m_f [kg], I_f [kg m^2], f = distance hip -> thigh CoM, down the leg [m].
    shank_mass, shank_inertia, shank_com : float
        m_s (shank + foot) [kg], I_s [kg m^2], s = distance leg tip -> shank CoM, up the leg [m].
    gravity : float
        g [m s^-2].
    """

    radius: float = 0.5
    leg_length: float = 0.8
    torso_mass: float = 15.0
    torso_inertia: float = 0.3
    torso_com: float = 0.1
    thigh_mass: float = 1.0
    thigh_inertia: float = 0.01
    thigh_com: float = 0.2
    shank_mass: float = 1.0
    shank_inertia: float = 0.05
    shank_com: float = 0.4
    gravity: float = 9.81

    @property
    def total_mass(self) -> float:
        """M [kg]."""
        return self.torso_mass + 2.0 * (self.thigh_mass + self.shank_mass)

    def vector(self) -> np.ndarray:
        """The parameter vector the compiled model functions take (order of ``MODEL_PARAMETERS``)."""
        return np.array([getattr(self, name) for name in MODEL_PARAMETERS], dtype=float)

    def replace(self, **changes) -> "RobotParams":
        return RobotParams(**{**asdict(self), **changes})


#: Order of the physical parameters in the compiled functions (leg_length is not a dynamic parameter).
MODEL_PARAMETERS = (
    "radius",
    "torso_mass", "torso_inertia", "torso_com",
    "thigh_mass", "thigh_inertia", "thigh_com",
    "shank_mass", "shank_inertia", "shank_com",
    "gravity",
)


@dataclass(frozen=True)
class GaitParams:
    """The reference path's design data (``MODEL.md`` §3) and the contact model.

    Parameters
    ----------
    step_angle : float
        Interlink angle h1 at impact [rad]; the step runs from th3 = +step_angle/2 to -step_angle/2.
    torso_angle : float
        Absolute torso angle at impact [rad] (negative leans forward).
    final_slopes : tuple of 4 float
        dh_d/dth3 just before impact for (h1, h2, l1, l2) [rad/rad, rad/rad, m/rad, m/rad].
    stance_extension : float
        Stance leg length at th3 = 0 minus leg length at impact [m].
    swing_retraction : float
        Leg length at impact minus swing leg length at th3 = 0 [m].
    torso_mid_ratio : float
        Torso angle at th3 = 0 over torso angle at impact [-].
    friction : float
        Coulomb friction coefficient used to check the ground reactions and impulses [-]; the
        default, infinity, is the paper's no-slip assumption (the friction each gait needs is
        reported instead).
    """

    step_angle: float = 0.24
    torso_angle: float = -0.018
    final_slopes: tuple = PAPER_FINAL_SLOPES
    stance_extension: float = 0.01
    swing_retraction: float = 0.02
    torso_mid_ratio: float = 1.1
    friction: float = float("inf")

    def replace(self, **changes) -> "GaitParams":
        return GaitParams(**{**asdict(self), **changes})
