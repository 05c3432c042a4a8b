"""Symbolic derivation of the biped model (``docs/model.md`` §1, §3), done once and compiled by ``codegen``.

Conventions (see ``docs/decisions.md``):

* ``q = [l1, l2, th1, th2, th3]``; leg 1 is the stance leg. ``th_i`` is the angle between the torso
  and leg i, ``th3`` the absolute angle of the stance leg from the vertical, counter-clockwise
  positive. The absolute angle of leg i is ``phi_i = alpha + th_i - pi`` with the torso angle
  ``alpha = th3 - th1 + pi``; so ``phi_1 = th3`` and ``phi_2 = th3 + th2 - th1``.
* A leg points from the hip to its tip along ``(sin phi, -cos phi)``; the torso points up along
  ``(-sin alpha, cos alpha)``. The robot walks towards +x while th3 decreases.
* Rolling stance foot (flat ground, no slip): contact point ``N = (-R th3, 0)``, hip
  ``H = (-R th3 - (l1 - R) sin th3, R + (l1 - R) cos th3)``. The rolling constraint is holonomic and
  substituted, so single support has five coordinates.
* The 7-coordinate model ``qe = [q, x_H, y_H]`` frees the hip, for the impact.

Everything physical (R and every mass, inertia, CoM distance and g) stays a symbol, so one compiled
function serves every point of a sweep.
"""

from __future__ import annotations

import sympy as sp

from .params import MODEL_PARAMETERS

#: Bump when the derivation changes meaning without its source text changing (it is hashed too).
DERIVATION_VERSION = 1


def _symbols():
    q = sp.symbols("l1 l2 th1 th2 th3", real=True)
    dq = sp.symbols("dl1 dl2 dth1 dth2 dth3", real=True)
    hip = sp.symbols("x_H y_H", real=True)
    dhip = sp.symbols("dx_H dy_H", real=True)
    p = sp.symbols(" ".join(MODEL_PARAMETERS), real=True)
    return q, dq, hip, dhip, dict(zip(MODEL_PARAMETERS, p)), p


def _bodies(q, hip, P):
    """Each link as (mass, inertia, CoM position, absolute angle), given the hip position."""
    l1, l2, th1, th2, th3 = q
    x_h, y_h = hip
    alpha = th3 - th1 + sp.pi
    phi = (th3, th3 + th2 - th1)
    lengths = (l1, l2)
    torso = (P["torso_mass"], P["torso_inertia"],
             sp.Matrix([x_h - P["torso_com"] * sp.sin(alpha), y_h + P["torso_com"] * sp.cos(alpha)]),
             alpha)
    bodies = [torso]
    for leg in range(2):
        u = sp.Matrix([sp.sin(phi[leg]), -sp.cos(phi[leg])])
        bodies.append((P["thigh_mass"], P["thigh_inertia"],
                       sp.Matrix([x_h, y_h]) + P["thigh_com"] * u, phi[leg]))
        bodies.append((P["shank_mass"], P["shank_inertia"],
                       sp.Matrix([x_h, y_h]) + (lengths[leg] - P["shank_com"]) * u, phi[leg]))
    return bodies, phi


def _mass_matrix_and_bias(bodies, coords, dcoords, gravity):
    """``D`` and ``H = C(q, q') q' + G`` by Lagrange, written as sum of m J^T J and m J^T (J' q').

    For planar bodies whose angles are linear in the coordinates the rotational Jacobian is
    constant, so the velocity-product terms come from the translational part only.
    """
    n = len(coords)
    D = sp.zeros(n, n)
    H = sp.zeros(n, 1)
    dvec = sp.Matrix(dcoords)
    for mass, inertia, r, angle in bodies:
        Jv = r.jacobian(coords)
        Jw = sp.Matrix([[sp.diff(angle, c) for c in coords]])
        D += mass * (Jv.T * Jv) + inertia * (Jw.T * Jw)
        v = Jv * dvec
        accel_bias = v.jacobian(coords) * dvec
        H += mass * (Jv.T * accel_bias)
        H += mass * gravity * sp.Matrix([sp.diff(r[1], c) for c in coords])
    return D, H


def derive():
    """Derive every model function.

    Returns
    -------
    dict
        name -> (argument names, list of sympy expressions, output shape). Argument groups are
        ``q`` (5), ``dq`` (5), ``qe`` (7) and ``p`` (the physical parameters, ``MODEL_PARAMETERS``).
    """
    q, dq, hip, dhip, P, p = _symbols()
    l1, l2, th1, th2, th3 = q
    R = P["radius"]
    g = P["gravity"]

    # --- single support: hip from the rolling stance foot --------------------------------
    hip_ss = (-R * th3 - (l1 - R) * sp.sin(th3), R + (l1 - R) * sp.cos(th3))
    bodies, phi = _bodies(q, hip_ss, P)
    D, H = _mass_matrix_and_bias(bodies, q, dq, g)

    M = sum(b[0] for b in bodies)
    com = sum((b[0] * b[2] for b in bodies), sp.zeros(2, 1)) / M
    com_jac = com.jacobian(q)
    com_accel_bias = (com_jac * sp.Matrix(dq)).jacobian(q) * sp.Matrix(dq)

    # angular momentum about the (moving) contact point N = (-R th3, 0), linear in q'
    N = sp.Matrix([-R * th3, 0])
    sigma = 0
    for mass, inertia, r, angle in bodies:
        rel = r - N
        vel = r.jacobian(q) * sp.Matrix(dq)
        sigma += mass * (rel[0] * vel[1] - rel[1] * vel[0])
        sigma += inertia * sum(sp.diff(angle, c) * d for c, d in zip(q, dq))
    momentum_row = sp.Matrix([[sp.diff(sigma, d) for d in dq]])

    # swing foot: lowest point of its arc (x, height) and the height's Jacobian
    centre2 = sp.Matrix(hip_ss) + (l2 - R) * sp.Matrix([sp.sin(phi[1]), -sp.cos(phi[1])])
    swing_foot = sp.Matrix([centre2[0], centre2[1] - R])
    swing_jac = swing_foot.jacobian(q)

    hip_pos = sp.Matrix(hip_ss)
    hip_jac = hip_pos.jacobian(q)

    kinetic = (sp.Matrix(dq).T * D * sp.Matrix(dq))[0] / 2
    potential = sum(b[0] * g * b[2][1] for b in bodies)

    # --- 7 coordinates: free hip, both legs' rolling-contact constraints (eq. 4) ------------
    qe = tuple(q) + tuple(hip)
    dqe = tuple(dq) + tuple(dhip)
    bodies_e, phi_e = _bodies(q, hip, P)
    De, _ = _mass_matrix_and_bias(bodies_e, qe, dqe, g)
    contact = []
    for leg, length in enumerate((l1, l2)):
        contact.append(sp.Matrix([hip[0] + R * phi_e[leg] + (length - R) * sp.sin(phi_e[leg]),
                                  hip[1] - R - (length - R) * sp.cos(phi_e[leg])]))
    contact_jac = [c.jacobian(qe) for c in contact]

    def flat(mat):
        return list(mat) if hasattr(mat, "shape") else [mat]

    return {
        "mass_matrix": (("q", "p"), flat(D), (5, 5)),
        "bias": (("q", "dq", "p"), flat(H), (5,)),
        "com": (("q", "p"), flat(com), (2,)),
        "com_jacobian": (("q", "p"), flat(com_jac), (2, 5)),
        "com_accel_bias": (("q", "dq", "p"), flat(com_accel_bias), (2,)),
        "momentum_row": (("q", "p"), flat(momentum_row), (5,)),
        "swing_foot": (("q", "p"), flat(swing_foot), (2,)),
        "swing_foot_jacobian": (("q", "p"), flat(swing_jac), (2, 5)),
        "hip": (("q", "p"), flat(hip_pos), (2,)),
        "hip_jacobian": (("q", "p"), flat(hip_jac), (2, 5)),
        "energy": (("q", "dq", "p"), [kinetic, potential], (2,)),
        "mass_matrix_ext": (("qe", "p"), flat(De), (7, 7)),
        "contact_jacobians_ext": (("qe", "p"), flat(contact_jac[0]) + flat(contact_jac[1]), (4, 7)),
        # the unactuated row of D q'' + H = B Gamma (D[4, :], H[4]) under one cse: all that the
        # computed-torque closed loop needs to find q'' (the compiled integrator's hot path)
        "zero_dynamics_row": (("q", "dq", "p"), [D[4, j] for j in range(5)] + [H[4]], (6,)),
    }


#: Also generate ``<name>_at(state, p, out, offset)`` for the compiled kernels: q, q' (and qe, whose
#: first five coordinates are q) read from the state x = [q, q'] at these offsets (``codegen``).
EMIT_AT = {"q": 0, "dq": 5, "qe": 0}

#: Functions (or ``MERGED`` ones) also emitted as ``<name>_trig_at(state, p, out, offset, trig,
#: toff)``: the ``_at`` flavour with the sine and cosine of the k-th angle of ``TRIG_ANGLES`` read
#: from ``trig[toff + 2 k]`` and ``trig[toff + 2 k + 1]`` instead of computed (``codegen``): the
#: closed loop's right-hand side and the per-instant terms of a step's statistics, whose callers
#: take them from a cache of the last angles (``kernels.biped.cached_sincos``).
EMIT_TRIG = ("zero_dynamics_row", "com", "event_terms", "plant_terms")
#: The angles every sine and cosine of the ``EMIT_TRIG`` functions is of, as printed: th3, the
#: torso's th1 - th3 and the swing leg's th2 - th1 + th3.
TRIG_ANGLES = ("th3", "th1 - th3", "-th1 + th2 + th3")

#: Functions the kernels always evaluate together, emitted also as one function each
#: (``codegen._emit_merged``: every output bitwise its own function's, the shared sines and
#: cosines computed once): the ground reaction's terms (the contact inequalities, at every
#: accepted step and along it), those and the swing foot's (the events of the touchdown phase),
#: and the plant's D and H (the torques, a torque-free or disturbed closed loop).
MERGED = {
    "com_terms": ("com_jacobian", "com_accel_bias"),
    "event_terms": ("com_jacobian", "com_accel_bias", "swing_foot", "swing_foot_jacobian"),
    "plant_terms": ("mass_matrix", "bias"),
}


ARG_NAMES = {
    "q": ("l1", "l2", "th1", "th2", "th3"),
    "dq": ("dl1", "dl2", "dth1", "dth2", "dth3"),
    "qe": ("l1", "l2", "th1", "th2", "th3", "x_H", "y_H"),
    "p": MODEL_PARAMETERS,
}
