"""Geometric tracking: computed torque with feed-forward and PD on h - h_d(th3) (paper §4).

The closed loop imposes (eq. 17)

    h'' = d2h_d/dth3^2 th3'^2 + dh_d/dth3 th3'' - Kp e - Kd e',
    e = h - h_d(th3),  e' = h' - dh_d/dth3 th3'.

With ``q'' = c th3'' + Q_H v`` (``c = dq/dth3`` along the path, ``v`` the th3''-free part of h'')
the unactuated fifth row of ``D q'' + H = B Gamma`` gives th3'' (eq. 21) and the first four rows the
torques (eq. 22).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.biped import Biped
from .reference import H_0, H_Q, Q_H, Q_TH3, ReferencePath


@dataclass(frozen=True)
class Gains:
    """PD gains on the four outputs [s^-2] and [s^-1]; critically damped by default.

    With Kp = w^2 and Kd = 2 w, w = 50 rad/s, a tracking error decays as (1 + w t) e^{-w t}: by a
    factor ~1e-6 within 0.35 s, shorter than a step (~0.5 s).
    """

    kp: tuple = (2500.0, 2500.0, 2500.0, 2500.0)
    kd: tuple = (100.0, 100.0, 100.0, 100.0)

    @classmethod
    def critically_damped(cls, omega: float) -> "Gains":
        return cls(kp=(omega ** 2,) * 4, kd=(2.0 * omega,) * 4)


class TrackingController:
    """Torques Gamma(q, q') that make h follow h_d(th3)."""

    def __init__(self, biped: Biped, path: ReferencePath, gains: Gains = Gains()):
        self.biped = biped
        self.path = path
        self.kp = np.asarray(gains.kp, float)
        self.kd = np.asarray(gains.kd, float)

    def errors(self, q, dq):
        """(e, e') of the outputs [rad or m, rad/s or m/s]."""
        th3, w = q[4], dq[4]
        e = H_Q @ q + H_0 - self.path.h(th3)
        de = H_Q @ dq - self.path.h(th3, 1) * w
        return e, de

    def torques(self, q, dq, D=None, H=None):
        """Gamma = D_{1..4} q''_desired + H_{1..4} (eq. 22) [N, N, N m, N m].

        Returns
        -------
        torques : ndarray (4,)
        ddq : ndarray (5,)
            The closed-loop accelerations the torques produce.
        """
        q = np.asarray(q, float)
        dq = np.asarray(dq, float)
        D = self.biped.mass_matrix(q) if D is None else D
        H = self.biped.bias(q, dq) if H is None else H
        th3, w = q[4], dq[4]
        e, de = self.errors(q, dq)
        v = self.path.h(th3, 2) * w * w - self.kp * e - self.kd * de
        c = Q_H @ self.path.h(th3, 1) + Q_TH3
        qv = Q_H @ v
        ddth3 = -(D[4] @ qv + H[4]) / (D[4] @ c)
        ddq = c * ddth3 + qv
        return D[:4] @ ddq + H[:4], ddq
