"""Pure geometry for stick diagrams of the biped (paper Fig. 3): no plotting, no compiled model.

Conventions are those of :mod:`arcstudy.model.derivation` (``docs/decisions.md`` D1):
``q = [l1, l2, th1, th2, th3]``, leg 1 the stance leg; the absolute leg angles are
``phi_1 = th3`` and ``phi_2 = th3 + th2 - th1``, the torso angle is ``alpha = th3 - th1 + pi``.
A leg points from the hip to its tip along ``(sin phi, -cos phi)``, the torso up along
``(-sin alpha, cos alpha)``. Each foot is an arc of a circle of radius R whose centre lies at
``(l - R)`` from the hip along the leg; the stance foot touches the ground at ``N = (-R th3, 0)``
in the step frame. Every coordinate returned here is a world coordinate: step frame + ``x_origin``.
"""

from __future__ import annotations

import numpy as np

from .params import RobotParams

#: Length of the torso as drawn, hip to top [m] (the model's torso is a point mass and an inertia).
TORSO_DRAWN_LENGTH = 0.6
#: Largest half-angle of the drawn foot arc [rad], and the largest half-length of the foot [m].
MAX_FOOT_HALF_ANGLE = 0.35
MAX_FOOT_HALF_LENGTH = 0.25


def foot_half_angle(radius: float) -> float:
    """Half-angle of the drawn foot arc [rad]: ``min(0.35, 0.25 / R)``, so a foot is <= 0.5 m long."""
    return float(min(MAX_FOOT_HALF_ANGLE, MAX_FOOT_HALF_LENGTH / max(float(radius), 1e-9)))


def hip_position(radius: float, l1: float, th3: float) -> np.ndarray:
    """Hip in the step frame, ``(-R th3 - (l1 - R) sin th3, R + (l1 - R) cos th3)`` [m]."""
    return np.array([-radius * th3 - (l1 - radius) * np.sin(th3), radius + (l1 - radius) * np.cos(th3)])


def stick_segments(robot: RobotParams, q, x_origin: float = 0.0, *,
                   torso_length: float = TORSO_DRAWN_LENGTH, arc_points: int = 25) -> dict:
    """The points and segments that draw the biped in configuration ``q``.

    Parameters
    ----------
    robot : RobotParams
        Uses ``radius`` (foot radius R [m]) and ``thigh_com`` (f [m]: the thigh is drawn from the
        hip to ``2 f`` down the leg, the shank from there to the leg tip).
    q : array of 5 float
        ``[l1, l2, th1, th2, th3]`` [m, m, rad, rad, rad], leg 1 in stance.
    x_origin : float
        World abscissa of the step frame's origin [m].
    torso_length : float
        Drawn length of the torso, hip to top [m].
    arc_points : int
        Number of points along each foot arc.

    Returns
    -------
    dict
        ``hip``, ``torso_top``, ``contact`` (the stance contact point N): arrays (2,) [m];
        ``torso``: (2, 2) segment hip -> top; ``legs``: a list of two dicts, stance leg first, each
        with ``phi`` (absolute leg angle [rad]), ``length`` [m], ``tip`` (hip + l (sin phi, -cos phi)),
        ``arc_centre``, ``knee`` (thigh end) and ``lowest`` (lowest point of the foot circle, which
        touches the ground at a double-support configuration): arrays (2,); ``thigh``, ``shank`` and
        ``centre_line`` (hip -> arc centre): (2, 2) segments; ``foot_arc``: (arc_points, 2) points of
        the foot arc, spanning +-:func:`foot_half_angle` around the leg's downward direction.

    Notes
    -----
    For R > l the arc centre lies above the hip (the paper imagines the feet in different planes);
    the centre line then points up the leg, and the arc still passes through the tip.
    """
    l1, l2, th1, th2, th3 = (float(v) for v in np.asarray(q, dtype=float))
    radius = float(robot.radius)
    shift = np.array([float(x_origin), 0.0])
    hip = hip_position(radius, l1, th3) + shift
    alpha = th3 - th1 + np.pi
    torso_top = hip + torso_length * np.array([-np.sin(alpha), np.cos(alpha)])
    half = foot_half_angle(radius)
    sweep = np.linspace(-half, half, max(int(arc_points), 2))
    thigh_length = 2.0 * float(robot.thigh_com)
    legs = []
    for phi, length in ((th3, l1), (th3 + th2 - th1, l2)):
        down = np.array([np.sin(phi), -np.cos(phi)])
        tip = hip + length * down
        centre = hip + (length - radius) * down
        knee = hip + min(thigh_length, length) * down
        arc = centre + radius * np.column_stack([np.sin(phi + sweep), -np.cos(phi + sweep)])
        legs.append({
            "phi": phi, "length": length, "tip": tip, "arc_centre": centre, "knee": knee,
            "lowest": centre - np.array([0.0, radius]),
            "thigh": np.array([hip, knee]), "shank": np.array([knee, tip]),
            "centre_line": np.array([hip, centre]), "foot_arc": arc,
        })
    return {
        "hip": hip, "torso_top": torso_top, "torso": np.array([hip, torso_top]),
        "contact": np.array([-radius * th3, 0.0]) + shift, "legs": legs,
    }
