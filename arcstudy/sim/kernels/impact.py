"""The impact map with Coulomb friction at both feet, every mode pair (``model.biped.Biped.impact``),
as compiled kernels."""

import numpy as np

from ...model import impact_rule
from .jit import kernel
from .layout import ALL_MODES, IMPACT_WORK, MODE_SLIDE, MODE_STICK
from .model import contact_jacobians_ext_at, hip_at, hip_jacobian_at, mass_matrix_ext_at

# --- the impact map: Coulomb friction at both feet, every mode pair ---------------------------------
# Which mode pairs are tried, in what order, when a pair is consistent and what the verdict is: the
# rule of ``model.impact_rule``, compiled below from its own functions (D310). What is written here
# is the linear algebra of one mode pair, by Gaussian elimination.


@kernel
def gauss_solve(a, b, n):
    """Solve a[:n, :n] x = b[:n] in place (x in b) by Gaussian elimination with partial pivoting,
    the algorithm of LAPACK's gesv (``np.linalg.solve``) for these small systems, so the answers
    agree to round-off; written out because numba's ``np.linalg.solve`` adds seconds to the cold
    compilation. Returns False when a pivot is exactly zero (where gesv reports a singular matrix)."""
    for c in range(n):
        piv = c
        for r in range(c + 1, n):
            if abs(a[r, c]) > abs(a[piv, c]):
                piv = r
        if a[piv, c] == 0.0:
            return False
        if piv != c:
            for k in range(n):
                tmp = a[c, k]
                a[c, k] = a[piv, k]
                a[piv, k] = tmp
            tmp = b[c]
            b[c] = b[piv]
            b[piv] = tmp
        inv = 1.0 / a[c, c]
        for r in range(c + 1, n):
            m = a[r, c] * inv
            if m != 0.0:
                for k in range(c, n):
                    a[r, k] -= m * a[c, k]
                b[r] -= m * b[c]
    for r in range(n - 1, -1, -1):
        s = b[r]
        for k in range(r + 1, n):
            s -= a[r, k] * b[k]
        b[r] = s / a[r, r]
    return True


@kernel
def impact_modes_solve(De, momentum, J, mode1, dir1, mode2, dir2, mu1, mu2, cols, rws, kkt, sol, imp):
    """Post-impact velocity (``sol[:7]``) and impulses ``imp`` [[Ix1, Iy1], [Ix2, Iy2]] for one mode
    per foot, as ``model.biped._solve_modes``: the KKT system [[De, -C^T], [R, 0]] [qe'+, I] =
    [De qe'-, 0] with a stuck foot's two contact rows, a sliding foot's vertical row (its impulse
    along e_y - direction mu e_x) and nothing for a lifting foot. Leg 0 is the old stance
    (trailing) foot, J's rows 0-1; leg 1 the landing foot, rows 2-3. False when singular."""
    m = 0
    for leg in range(2):
        mode = mode1 if leg == 0 else mode2
        slope = (dir1 * mu1) if leg == 0 else (dir2 * mu2)
        jx = 2 * leg
        jy = jx + 1
        if mode == MODE_STICK:
            for b in range(7):
                cols[m, b] = J[jx, b]
                rws[m, b] = J[jx, b]
                cols[m + 1, b] = J[jy, b]
                rws[m + 1, b] = J[jy, b]
            m += 2
        elif mode == MODE_SLIDE:
            for b in range(7):
                cols[m, b] = J[jy, b] - slope * J[jx, b]
                rws[m, b] = J[jy, b]
            m += 1
    size = 7 + m
    for a in range(size):
        sol[a] = momentum[a] if a < 7 else 0.0
        for b in range(size):
            if a < 7 and b < 7:
                kkt[a, b] = De[a, b]
            elif a < 7:
                kkt[a, b] = -cols[b - 7, a]
            elif b < 7:
                kkt[a, b] = rws[a - 7, b]
            else:
                kkt[a, b] = 0.0
    if not gauss_solve(kkt, sol, size):
        return False
    c = 7
    for leg in range(2):
        mode = mode1 if leg == 0 else mode2
        slope = (dir1 * mu1) if leg == 0 else (dir2 * mu2)
        if mode == MODE_STICK:
            imp[leg, 0] = sol[c]
            imp[leg, 1] = sol[c + 1]
            c += 2
        elif mode == MODE_SLIDE:
            iy = sol[c]
            imp[leg, 0] = -slope * iy
            imp[leg, 1] = iy
            c += 1
        else:
            imp[leg, 0] = 0.0
            imp[leg, 1] = 0.0
    return True


@kernel
def _contact_velocities(J, dqe, v):
    for r in range(4):
        s = 0.0
        for b in range(7):
            s += J[r, b] * dqe[b]
        v[r // 2, r % 2] = s


#: The impact's rule (``model.impact_rule``, D310), compiled as it is: the same function objects
#: ``Biped.impact`` and the stability batch call, not a copy of them.
mode_attempts = kernel(impact_rule.mode_attempts)
mode_tolerances = kernel(impact_rule.mode_tolerances)
mode_consistent = kernel(impact_rule.mode_consistent)
fallback_trailing_mode = kernel(impact_rule.fallback_trailing_mode)
impact_failure = kernel(impact_rule.failure)


@kernel
def impact_coulomb(x, p, mu_landing, mu_trailing, q_plus, dq_plus, dqe_plus, imp, v, held, consistent):
    """``impact_modes`` with every consistent mode pair listed (``first_only`` False)."""
    return impact_modes(x, p, mu_landing, mu_trailing, q_plus, dq_plus, dqe_plus, imp, v, held, consistent,
                        False)


@kernel
def impact_modes(x, p, mu_landing, mu_trailing, q_plus, dq_plus, dqe_plus, imp, v, held, consistent,
                 first_only):
    """``Biped.impact`` at the pre-impact state x (10), every landing mode allowed: each mode pair
    of the rule's ``mode_attempts`` (its order of preference) solved and checked by its
    ``mode_consistent``, the first consistent one used; with none, the held impact with the rule's
    ``fallback_trailing_mode`` (released when held pulls the old stance foot down).

    Fills the swapped post-impact state ``q_plus``, ``dq_plus`` (5 each, the leg swap of
    ``model.biped.LEG_SWAP``), ``dqe_plus`` (7), ``imp`` and ``v`` (2, 2: impulses [N s] and contact
    velocities [m/s] by leg, 0 = trailing), ``held`` (2, 2: the held impulses, when no pair is
    consistent) and ``consistent`` (MAX_MODE_PAIRS, 2: the consistent (landing, trailing) pairs).
    ``first_only``: stop at the first consistent pair (the one used, so the impact is the same;
    ``n_consistent`` is then 1 and ``consistent`` holds that pair alone).

    Returns
    -------
    (n_consistent, landing_mode, trailing_mode, found, kinetic_before, kinetic_after)
    """
    work = np.empty(IMPACT_WORK)
    qe = np.empty(7)
    dqe = np.empty(7)
    hip_at(x, p, work, 0)
    hip_jacobian_at(x, p, work, 2)
    for i in range(5):
        qe[i] = x[i]
        dqe[i] = x[5 + i]
    for r in range(2):
        qe[5 + r] = work[r]
        s = 0.0
        for k in range(5):
            s += work[2 + 5 * r + k] * x[5 + k]
        dqe[5 + r] = s
    mass_matrix_ext_at(qe, p, work, 12)
    contact_jacobians_ext_at(qe, p, work, 61)
    De = np.empty((7, 7))
    J = np.empty((4, 7))
    for a in range(7):
        for b in range(7):
            De[a, b] = work[12 + 7 * a + b]
    for a in range(4):
        for b in range(7):
            J[a, b] = work[61 + 7 * a + b]
    momentum = np.empty(7)
    kinetic_before = 0.0
    scale_v = 0.0
    scale_i = 0.0
    for a in range(7):
        s = 0.0
        for b in range(7):
            s += De[a, b] * dqe[b]
        momentum[a] = s
        kinetic_before += dqe[a] * s
        scale_v = max(scale_v, abs(dqe[a]))
        scale_i = max(scale_i, abs(s))
    kinetic_before *= 0.5
    tol_v, tol_i = mode_tolerances(scale_v, scale_i)
    cols = np.empty((4, 7))
    rws = np.empty((4, 7))
    kkt = np.empty((11, 11))
    sol = np.empty(11)
    imp_try = np.empty((2, 2))
    v_try = np.empty((2, 2))
    n_found = 0
    first2 = -1
    first1 = -1
    attempts = mode_attempts(mu_landing, mu_trailing, ALL_MODES)
    for a in range(attempts.shape[0]):
        if first_only and n_found > 0:
            break
        mode2 = int(attempts[a, 0])
        dir2 = attempts[a, 1]
        mode1 = int(attempts[a, 2])
        dir1 = attempts[a, 3]
        if not impact_modes_solve(De, momentum, J, mode1, dir1, mode2, dir2, mu_trailing,
                                  mu_landing, cols, rws, kkt, sol, imp_try):
            continue
        _contact_velocities(J, sol, v_try)
        if (mode_consistent(mode1, dir1, imp_try[0, 0], imp_try[0, 1], v_try[0, 0], v_try[0, 1], mu_trailing,
                            tol_v, tol_i)
                and mode_consistent(mode2, dir2, imp_try[1, 0], imp_try[1, 1], v_try[1, 0], v_try[1, 1],
                                    mu_landing, tol_v, tol_i)):
            consistent[n_found, 0] = mode2
            consistent[n_found, 1] = mode1
            if n_found == 0:
                first2, first1 = mode2, mode1
                for b in range(7):
                    dqe_plus[b] = sol[b]
                for leg in range(2):
                    for c in range(2):
                        imp[leg, c] = imp_try[leg, c]
            n_found += 1
    found = n_found > 0
    if not found:
        # the held impact, with the rule's fallback for the trailing foot (Biped.impact)
        impact_modes_solve(De, momentum, J, MODE_STICK, 0.0, MODE_STICK, 0.0, mu_trailing,
                           mu_landing, cols, rws, kkt, sol, imp)
        for leg in range(2):
            for c in range(2):
                held[leg, c] = imp[leg, c]
        first2 = MODE_STICK
        first1 = fallback_trailing_mode(imp[0, 1])
        if first1 != MODE_STICK:
            impact_modes_solve(De, momentum, J, first1, 0.0, MODE_STICK, 0.0, mu_trailing,
                               mu_landing, cols, rws, kkt, sol, imp)
        for b in range(7):
            dqe_plus[b] = sol[b]
    _contact_velocities(J, dqe_plus, v)
    kinetic_after = 0.0
    for a in range(7):
        s = 0.0
        for b in range(7):
            s += De[a, b] * dqe_plus[b]
        kinetic_after += dqe_plus[a] * s
    # the leg swap (model.biped.LEG_SWAP): the swing leg becomes the stance leg
    for src, dst in ((0, 1), (1, 0), (2, 3), (3, 2)):
        q_plus[dst] = x[src]
        dq_plus[dst] = dqe_plus[src]
    q_plus[4] = x[4] - x[2] + x[3]
    dq_plus[4] = dqe_plus[4] - dqe_plus[2] + dqe_plus[3]
    return n_found, first2, first1, found, kinetic_before, 0.5 * kinetic_after
