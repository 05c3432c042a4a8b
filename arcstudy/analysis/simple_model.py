"""The paper's "simple model" (Fig. 5 right, §6.6): rigid legs, arc feet, all the mass at the hip.

A rigid leg of length l rolls on an arc foot of radius R; its hip (= the CoM) follows

    x_H = -R th3 - (l - R) sin th3,     y_H = R + (l - R) cos th3      [m]

over a step, th3 going from +a/2 to -a/2 (a = the step angle, the angle between the legs at
impact). The hip velocity is the path's tangent times th3', and th3' < 0 (walking towards +x), so
its direction is ``-(dx_H/dth3, dy_H/dth3)`` normalised, whatever the speed:

* just before impact (th3 = -a/2): vertical component ``(l - R) sin(a/2) th3'``;
* just after impact (the new stance leg at th3 = +a/2): ``-(l - R) sin(a/2) th3'``.

So for R < l the hip comes down into the impact and leaves it going up; R = l gives a level path;
for R > l the hip is moving *up* just before the impact, which the paper reads as a contradiction
(the landing impulse would have to pull) or a flight phase. The real biped (Fig. 5 left) avoids it
because the prismatic knees shape its CoM path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SimpleModelStep:
    """Hip path and impact velocity directions of the simple model over one step.

    Attributes
    ----------
    radius, leg_length, step_angle : float
        R [m], l [m], a [rad].
    th3 : ndarray
        Stance-leg angle along the step, from +a/2 down to -a/2 [rad].
    x, y : ndarray
        Hip (= CoM) position in the step frame [m].
    pre_impact, post_impact : ndarray, shape (2,)
        Unit vectors of the hip velocity just before impact (th3 = -a/2, right end of the path)
        and just after it (th3 = +a/2 of the next step, left end of the path) [-].
    """

    radius: float
    leg_length: float
    step_angle: float
    th3: np.ndarray
    x: np.ndarray
    y: np.ndarray
    pre_impact: np.ndarray
    post_impact: np.ndarray

    @property
    def pre_vertical(self) -> float:
        """Vertical component of the pre-impact unit velocity [-] (< 0: moving down)."""
        return float(self.pre_impact[1])

    @property
    def post_vertical(self) -> float:
        """Vertical component of the post-impact unit velocity [-] (> 0: moving up)."""
        return float(self.post_impact[1])


def hip_path(radius: float, leg_length: float, th3) -> tuple[np.ndarray, np.ndarray]:
    """Hip position ``(x_H, y_H)`` [m] of the rigid-leg arc-foot model at stance angles ``th3`` [rad]."""
    th3 = np.asarray(th3, dtype=float)
    arm = leg_length - radius
    return -radius * th3 - arm * np.sin(th3), radius + arm * np.cos(th3)


def hip_velocity_direction(radius: float, leg_length: float, th3: float, dth3_sign: float = -1.0) -> np.ndarray:
    """Unit vector of the hip velocity at stance angle ``th3`` [rad] when th3' has sign ``dth3_sign``.

    The tangent of the path, ``(-R - (l - R) cos th3, -(l - R) sin th3)`` [m/rad], times th3'.
    """
    arm = leg_length - radius
    tangent = np.array([-radius - arm * np.cos(th3), -arm * np.sin(th3)]) * np.sign(dth3_sign)
    norm = float(np.hypot(*tangent))
    if norm == 0.0:
        raise ValueError("hip path tangent vanishes (R = 0 and l = 0)")
    return tangent / norm


def simple_model_step(radius: float, leg_length: float, step_angle: float, samples: int = 61) -> SimpleModelStep:
    """The simple model's hip path over one step and its velocity directions at the impact.

    Parameters
    ----------
    radius : float
        Foot radius R [m] (R > l allowed: the arc centre is then above the hip).
    leg_length : float
        Rigid leg length l, hip to tip [m].
    step_angle : float
        Angle between the legs at impact a [rad]; the step runs from th3 = +a/2 to -a/2.
    samples : int
        Points along the path.

    Returns
    -------
    SimpleModelStep
    """
    half = 0.5 * float(step_angle)
    th3 = np.linspace(half, -half, int(samples))
    x, y = hip_path(radius, leg_length, th3)
    return SimpleModelStep(
        radius=float(radius), leg_length=float(leg_length), step_angle=float(step_angle),
        th3=th3, x=x, y=y,
        pre_impact=hip_velocity_direction(radius, leg_length, -half),
        post_impact=hip_velocity_direction(radius, leg_length, +half),
    )
