"""Between the tool's single-support coordinates and the exported models' joint coordinates.

The exported model has seven coordinates ``qpos = [x_H, y_H, alpha, th_a, l_a, th_b, l_b]`` (MJCF;
``arcstudy.export`` gives URDF's offsets); the tool has five, ``q = [l1, l2, th1, th2, th3]`` with
leg 1 the stance leg, and the hip set by the rolling stance foot on flat ground at the step's
origin (``x_H = -R th3 - (l1 - R) sin th3``, ``y_H = R + (l1 - R) cos th3``).
"""

from __future__ import annotations

import math

import numpy as np

#: qpos index of (hip angle, leg length) of leg a and leg b.
LEG_INDEX = {"a": (3, 4), "b": (5, 6)}


def _legs(stance: str) -> tuple[str, str]:
    if stance not in LEG_INDEX:
        raise ValueError(f"stance leg must be 'a' or 'b', not {stance!r}")
    return (stance, "b" if stance == "a" else "a")


def qpos_from_tool(q, radius: float, stance: str = "a", origin=(0.0, 0.0)) -> np.ndarray:
    """MJCF qpos of a single-support configuration, the stance foot rolling on flat ground.

    Parameters
    ----------
    q : array_like (5,)
        ``[l1, l2, th1, th2, th3]`` [m, m, rad, rad, rad].
    radius : float
        Foot radius R [m].
    stance : {"a", "b"}
        Which exported leg is the stance leg (leg 1).
    origin : (float, float)
        World position of the step's origin [m] (the contact point is ``origin + (-R th3, 0)``).
    """
    l1, l2, th1, th2, th3 = (float(v) for v in q)
    R = float(radius)
    qpos = np.empty(7)
    qpos[0] = origin[0] - R * th3 - (l1 - R) * math.sin(th3)
    qpos[1] = origin[1] + R + (l1 - R) * math.cos(th3)
    qpos[2] = th3 - th1 + math.pi
    s, w = _legs(stance)
    qpos[list(LEG_INDEX[s])] = th1, l1
    qpos[list(LEG_INDEX[w])] = th2, l2
    return qpos


def rolling_jacobian(q, radius: float, stance: str = "a") -> np.ndarray:
    """J = d qpos / d q (7 x 5) of ``qpos_from_tool``: qvel = J q' while the stance foot rolls."""
    l1, _, _, _, th3 = (float(v) for v in q)
    R = float(radius)
    J = np.zeros((7, 5))
    J[0, 0], J[0, 4] = -math.sin(th3), -R - (l1 - R) * math.cos(th3)
    J[1, 0], J[1, 4] = math.cos(th3), -(l1 - R) * math.sin(th3)
    J[2, 2], J[2, 4] = -1.0, 1.0
    s, w = _legs(stance)
    J[LEG_INDEX[s][0], 2], J[LEG_INDEX[s][1], 0] = 1.0, 1.0
    J[LEG_INDEX[w][0], 3], J[LEG_INDEX[w][1], 1] = 1.0, 1.0
    return J


def extended_map(stance: str = "a") -> np.ndarray:
    """T (7 x 7) with qpos = T qe + (0, 0, pi, 0, ...) for the tool's free-hip coordinates
    ``qe = [l1, l2, th1, th2, th3, x_H, y_H]`` (constant: qvel = T qe')."""
    T = np.zeros((7, 7))
    T[0, 5] = T[1, 6] = 1.0
    T[2, 4], T[2, 2] = 1.0, -1.0
    s, w = _legs(stance)
    T[LEG_INDEX[s][0], 2], T[LEG_INDEX[s][1], 0] = 1.0, 1.0
    T[LEG_INDEX[w][0], 3], T[LEG_INDEX[w][1], 1] = 1.0, 1.0
    return T


def tool_from_qpos(qpos, qvel, stance: str = "a") -> tuple[np.ndarray, np.ndarray]:
    """The tool's ``(q, q')`` read from a joint state: leg lengths and hip angles as they are,
    ``th3 = alpha + th_stance - pi`` (the stance leg's absolute angle); the hip's position is not
    used (the tool's model puts it where the rolling foot would)."""
    s, w = _legs(stance)
    (hs, ls), (hw, lw) = LEG_INDEX[s], LEG_INDEX[w]
    q = np.array([qpos[ls], qpos[lw], qpos[hs], qpos[hw], qpos[2] + qpos[hs] - math.pi])
    dq = np.array([qvel[ls], qvel[lw], qvel[hs], qvel[hw], qvel[2] + qvel[hs]])
    return q, dq
