"""The passive compass-gait walker with circular-arc feet on a slope: parameters and derivation.

A second model beside the biped, derived the same way (Lagrange in sympy, ``sympy.cse``, code
generated and cached by ``codegen.load_generated(derivation="passive")``), but with its own
assumptions: two rigid legs, no actuation, gravity tilted by the slope.

Conventions (``docs/decisions.md`` D60):

* Slope-aligned frame: x down the slope, y along the slope's normal; gravity is
  ``g (sin gamma, -cos gamma)`` in it. The walker walks towards +x.
* ``q = [th1, th2]``: absolute angles of the stance and swing legs from the slope normal,
  counter-clockwise positive; a leg points hip -> foot along ``(sin th, -cos th)`` (as the biped's
  D1: the stance angle decreases as the walker advances).
* Each foot is an arc of radius R centred on its leg, ``l - R`` from the hip. The stance foot rolls
  without slipping: its arc centre stays R above the slope and moves by ``-R dth1``, so with the
  contact point at x = 0 when ``th1 = 0``: hip ``H = (-R th1 - (l - R) sin th1, R + (l - R) cos th1)``.
  The rolling constraint is holonomic and substituted (two coordinates in single support).
* Masses: ``hip_mass`` at the hip; on each leg ``leg_mass`` at ``leg_com`` below the hip, with
  ``leg_inertia`` about it.
* ``qe = [x_H, y_H, th1, th2]`` frees the hip, for the heel-strike impulse; each foot's rolling
  contact there is ``(C_x + R th, C_y - R) = const`` with C its arc centre, whose Jacobian is the
  velocity of the foot's material contact point.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..declare import Param
from .params import ROBOT

#: The walker's own parameters, declared once: the defaults of ``PassiveParams`` and the fields of
#: the ``passive:`` config section (``sweep.options.PassiveOptions``). Its foot radius and gravity
#: are the robot's (``robot.radius``, ``robot.gravity``). Goswami et al. (1998)'s compass gait.
PASSIVE: tuple[Param, ...] = (
    Param("slope", "slope", "rad", 0.01, "slope angle gamma, downhill positive", gt=0, lt=0.5),
    Param("hip_mass", "hip_mass", "kg", 10.0, "point mass at the hip", gt=0),
    Param("leg_mass", "leg_mass", "kg", 5.0, "mass of each leg", gt=0),
    Param("leg_com", "leg_com", "m", 0.5, "distance hip -> leg CoM, down the leg", ge=0),
    Param("leg_inertia", "leg_inertia", "kg m^2", 0.0, "each leg's inertia about its CoM", ge=0),
    Param("leg_length", "leg_length", "m", 1.0, "hip to the bottom of the foot, l", gt=0),
)
_DEFAULT = {param.attr: param.default for param in PASSIVE}
_GRAVITY = next(param.default for param in ROBOT if param.attr == "gravity")

#: Bump when the derivation changes meaning without its source text changing (it is hashed too).
DERIVATION_VERSION = 1
#: Also generate ``<name>_into(args..., out)`` for the numba kernels (``sim/passive_kernels.py``).
EMIT_INTO = True

#: Order of the parameters in the compiled functions.
PASSIVE_PARAMETERS = (
    "radius", "leg_length", "hip_mass", "leg_mass", "leg_com", "leg_inertia", "gravity", "slope",
)


@dataclass(frozen=True)
class PassiveParams:
    """The passive walker; the defaults are Goswami et al. (1998)'s compass gait.

    Parameters
    ----------
    radius : float
        Foot radius R [m], 0 <= R < leg_length; 0 is a point foot.
    leg_length : float
        Hip to the bottom of the foot, l [m].
    hip_mass : float
        Point mass at the hip [kg].
    leg_mass : float
        Mass of each leg [kg].
    leg_com : float
        Distance hip -> leg CoM, down the leg [m].
    leg_inertia : float
        Each leg's inertia about its CoM [kg m^2].
    gravity : float
        g [m s^-2].
    slope : float
        Slope angle gamma, downhill positive [rad].
    """

    radius: float = 0.0  # the compass gait's point foot (a config's is robot.radius)
    leg_length: float = _DEFAULT["leg_length"]
    hip_mass: float = _DEFAULT["hip_mass"]
    leg_mass: float = _DEFAULT["leg_mass"]
    leg_com: float = _DEFAULT["leg_com"]
    leg_inertia: float = _DEFAULT["leg_inertia"]
    gravity: float = _GRAVITY
    slope: float = _DEFAULT["slope"]

    @property
    def total_mass(self) -> float:
        """M [kg]."""
        return self.hip_mass + 2.0 * self.leg_mass

    @property
    def time_scale(self) -> float:
        """sqrt(l / g) [s], the unit that makes rates dimensionless."""
        return math.sqrt(self.leg_length / self.gravity)

    def vector(self) -> np.ndarray:
        """The parameter vector of the compiled functions (order of ``PASSIVE_PARAMETERS``)."""
        return np.array([getattr(self, name) for name in PASSIVE_PARAMETERS], dtype=float)

    def replace(self, **changes) -> "PassiveParams":
        return PassiveParams(**{**asdict(self), **changes})


ARG_NAMES = {
    "q": ("th1", "th2"),
    "dq": ("dth1", "dth2"),
    "qe": ("x_H", "y_H", "th1", "th2"),
    "p": PASSIVE_PARAMETERS,
}


def _bodies(hip, th, P, sp):
    """(mass, inertia, position, angle or None) of the hip mass and the two legs."""
    bodies = [(P["hip_mass"], 0, hip, None)]
    for angle in th:
        u = sp.Matrix([sp.sin(angle), -sp.cos(angle)])
        bodies.append((P["leg_mass"], P["leg_inertia"], hip + P["leg_com"] * u, angle))
    return bodies


def _lagrange(bodies, coords, dcoords, gravity_vector, sp):
    """Mass matrix D and bias H = C(q, q') q' + dV/dq, by Lagrange, for point masses with inertia.

    The leg angles are coordinates (or linear in them), so the rotational Jacobians are constant
    and the velocity-product terms come from the translational part only.
    """
    n = len(coords)
    D = sp.zeros(n, n)
    H = sp.zeros(n, 1)
    dvec = sp.Matrix(dcoords)
    potential = 0
    for mass, inertia, r, angle in bodies:
        Jv = r.jacobian(coords)
        D += mass * (Jv.T * Jv)
        if angle is not None:
            Jw = sp.Matrix([[sp.diff(angle, c) for c in coords]])
            D += inertia * (Jw.T * Jw)
        H += mass * (Jv.T * ((Jv * dvec).jacobian(coords) * dvec))
        potential += -mass * (gravity_vector.T * r)[0]
    H += sp.Matrix([sp.diff(potential, c) for c in coords])
    return D, H, potential


def derive():
    """Derive the passive walker's functions.

    Returns
    -------
    dict
        name -> (argument groups, list of sympy expressions, output shape), as
        ``derivation.derive`` (argument groups ``q``, ``dq``, ``qe``, ``p``).
    """
    import sympy as sp

    th = sp.symbols("th1 th2", real=True)
    dth = sp.symbols("dth1 dth2", real=True)
    hip_e = sp.symbols("x_H y_H", real=True)
    P = dict(zip(PASSIVE_PARAMETERS, sp.symbols(" ".join(PASSIVE_PARAMETERS), real=True)))
    R, l, g, gamma = P["radius"], P["leg_length"], P["gravity"], P["slope"]
    gravity_vector = g * sp.Matrix([sp.sin(gamma), -sp.cos(gamma)])
    th1, th2 = th

    # single support: the stance foot rolls, the hip follows from th1
    hip = sp.Matrix([-R * th1 - (l - R) * sp.sin(th1), R + (l - R) * sp.cos(th1)])
    bodies = _bodies(hip, th, P, sp)
    D, H, potential = _lagrange(bodies, th, dth, gravity_vector, sp)
    kinetic = (sp.Matrix(dth).T * D * sp.Matrix(dth))[0] / 2

    M = sum(b[0] for b in bodies)
    com = sum((b[0] * b[2] for b in bodies), sp.zeros(2, 1)) / M
    com_jac = com.jacobian(th)
    com_accel_bias = (com_jac * sp.Matrix(dth)).jacobian(th) * sp.Matrix(dth)

    # the swing foot's lowest point: (x, height above the slope)
    centre2 = hip + (l - R) * sp.Matrix([sp.sin(th2), -sp.cos(th2)])
    swing_foot = sp.Matrix([centre2[0], centre2[1] - R])

    # free hip, both feet's rolling-contact constraints, for the impact
    hip_free = sp.Matrix(hip_e)
    qe = (*hip_e, *th)
    dqe = sp.symbols("dx_H dy_H dth1 dth2", real=True)
    De, _, _ = _lagrange(_bodies(hip_free, th, P, sp), qe, dqe, gravity_vector, sp)
    contact_rows = []
    for angle in th:
        centre = hip_free + (l - R) * sp.Matrix([sp.sin(angle), -sp.cos(angle)])
        contact = sp.Matrix([centre[0] + R * angle, centre[1] - R])
        contact_rows.extend(list(contact.jacobian(qe)))

    def flat(mat):
        return list(mat) if hasattr(mat, "shape") else [mat]

    return {
        "mass_matrix": (("q", "p"), flat(D), (2, 2)),
        "bias": (("q", "dq", "p"), flat(H), (2,)),
        "energy": (("q", "dq", "p"), [kinetic, potential], (2,)),
        "hip": (("q", "p"), flat(hip), (2,)),
        "hip_jacobian": (("q", "p"), flat(hip.jacobian(th)), (2, 2)),
        "com": (("q", "p"), flat(com), (2,)),
        "com_jacobian": (("q", "p"), flat(com_jac), (2, 2)),
        "com_accel_bias": (("q", "dq", "p"), flat(com_accel_bias), (2,)),
        "swing_foot": (("q", "p"), flat(swing_foot), (2,)),
        "mass_matrix_ext": (("qe", "p"), flat(De), (4, 4)),
        "contact_jacobians_ext": (("qe", "p"), contact_rows, (4, 4)),
    }


def load_model():
    """The generated (plain Python) functions of the passive walker, from the disk cache."""
    from .codegen import load_generated

    return load_generated(derivation="passive")[0]
