"""The impact map (``Biped.impact``) and the single-support terms for many states at once, with numpy.

The generated ``*_vec`` functions broadcast over a batch of states; each mode pair of the impact's
rule (``model.impact_rule``: the pairs in their order of preference, the consistency test, the
fallback) is solved for the whole batch as one stacked linear system. Equal to ``Biped.impact``
state by state to round-off (stacked solves sum in another order), for every friction and landing
mode set ``Biped.impact`` takes. What a caller needs many of per design (the MFPT surrogate's
landings on every height of its chain) costs one call instead of one per state.
"""

from __future__ import annotations

import numpy as np

from . import impact_rule as rule

def rows(values, shape) -> np.ndarray:
    """A generated ``*_vec`` function's tuple of outputs as an array (..., *shape) (constant entries
    broadcast over the batch)."""
    out = np.stack(np.broadcast_arrays(*values), axis=-1)
    return out.reshape(out.shape[:-1] + shape)


def friction_ratios(impulse) -> np.ndarray:
    """``model.biped._ratio`` for (N, 2) impulses [Ix, Iy]: |Ix|/Iy, 0 for a zero impulse, inf
    when Iy is not positive."""
    ix, iy = impulse[:, 0], impulse[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(iy > 0, np.abs(ix) / np.where(iy > 0, iy, 1.0), np.inf)
    return np.where((ix == 0.0) & (iy == 0.0), 0.0, out)


def mass_matrices(biped, q) -> np.ndarray:
    """D(q) for a batch q (N, 5): (N, 5, 5)."""
    return rows(biped.gen.mass_matrix_vec(np.asarray(q, float).T, biped.p), (5, 5))


def biases(biped, q, dq) -> np.ndarray:
    """H(q, q') for a batch (N, 5): (N, 5)."""
    return rows(biped.gen.bias_vec(np.asarray(q, float).T, np.asarray(dq, float).T, biped.p), (5,))


def com_jacobians(biped, q) -> np.ndarray:
    """The CoM Jacobian for a batch q (N, 5): (N, 2, 5) (complex for a complex q, as ``momentum_rows``)."""
    q = np.asarray(q)
    return rows(biped.gen.com_jacobian_vec(q.astype(complex if np.iscomplexobj(q) else float).T, biped.p), (2, 5))


def momentum_rows(biped, q) -> np.ndarray:
    """S(q) (``Biped.momentum_row``) for a batch q (N, 5): (N, 5); a complex q gives a complex S
    (the generated expression is analytic: complex-step derivatives)."""
    q = np.asarray(q)
    return rows(biped.gen.momentum_row_vec(q.astype(complex if np.iscomplexobj(q) else float).T, biped.p), (5,))


def ground_reactions(biped, q, dq, ddq) -> np.ndarray:
    """``Biped.ground_reaction`` for a batch (N, 5) each: (N, 2) [N]."""
    bias = rows(biped.gen.com_accel_bias_vec(np.asarray(q, float).T, np.asarray(dq, float).T, biped.p), (2,))
    acc = np.einsum("nij,nj->ni", com_jacobians(biped, q), ddq) + bias
    acc[:, 1] += biped.robot.gravity
    return biped.total_mass * acc


def _solve(kkt: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Stacked solve of kkt (N, n, n) x = rhs (N, n); rows whose system is singular are NaN and
    False in the second array (``_solve_modes`` returns None for them)."""
    try:
        return np.linalg.solve(kkt, rhs[..., None])[..., 0], np.ones(len(kkt), dtype=bool)
    except np.linalg.LinAlgError:  # one singular system fails the stack: solve them one by one
        out, ok = np.full(rhs.shape, np.nan), np.zeros(len(kkt), dtype=bool)
        for k in range(len(kkt)):
            try:
                out[k] = np.linalg.solve(kkt[k], rhs[k])
                ok[k] = True
            except np.linalg.LinAlgError:
                pass
        return out, ok


def _solve_pair(De, momentum, J1, J2, feet, mus):
    """``model.biped._solve_modes`` for a batch: post-impact velocities (N, 7), impulses (N, 2, 2)
    by leg (0 trailing, 1 landing) and whether each system was solved (N,). ``feet`` is ((mode,
    direction) of the trailing foot, of the landing foot), ``mus`` (trailing, landing)."""
    n = De.shape[0]
    columns, kept, unpack = [], [], []
    for J, (mode, direction), mu in zip((J1, J2), feet, mus):
        if mode == rule.MODE_STICK:
            columns += [J[:, 0], J[:, 1]]
            kept += [J[:, 0], J[:, 1]]
            unpack.append((mode, len(columns) - 2, 0.0))
        elif mode == rule.MODE_SLIDE:
            columns.append(J[:, 1] - direction * mu * J[:, 0])
            kept.append(J[:, 1])
            unpack.append((mode, len(columns) - 1, direction * mu))
        else:
            unpack.append((mode, -1, 0.0))
    m = len(columns)
    kkt = np.zeros((n, 7 + m, 7 + m))
    kkt[:, :7, :7] = De
    if m:
        kkt[:, :7, 7:] = -np.stack(columns, axis=2)
        kkt[:, 7:, :7] = np.stack(kept, axis=1)
    sol, ok = _solve(kkt, np.concatenate([momentum, np.zeros((n, m))], axis=1))
    impulses = np.zeros((n, 2, 2))
    for leg, (mode, at, slope) in enumerate(unpack):
        if mode == rule.MODE_STICK:
            impulses[:, leg] = sol[:, 7 + at:9 + at]
        elif mode == rule.MODE_SLIDE:
            iy = sol[:, 7 + at]
            impulses[:, leg, 0], impulses[:, leg, 1] = -slope * iy, iy
    return sol[:, :7], impulses, ok


def impacts(biped, q, dq, friction: float = float("inf"), landing: tuple = rule.CONTACT_MODES) -> dict:
    """``Biped.impact`` for a batch of pre-impact states q, dq (N, 5).

    Returns a dict of arrays: ``q``, ``dq`` (N, 5) after the leg swap, ``impulses`` (N, 2, 2) by
    leg (0 the old stance foot), ``admissible`` (N,) bool, ``friction_landing`` (N,) |Ix|/Iy of
    the landing foot (``ImpactResult.friction_landing``) and ``landing_mode`` (N,) the landing
    foot's mode used (``impact_rule.MODE_*``).
    """
    from .biped import LEG_SWAP, friction_pair

    q, dq = np.atleast_2d(np.asarray(q, float)), np.atleast_2d(np.asarray(dq, float))
    n = q.shape[0]
    qT, p = q.T, biped.p
    hip = rows(biped.gen.hip_vec(qT, p), (2,))
    dhip = np.einsum("nij,nj->ni", rows(biped.gen.hip_jacobian_vec(qT, p), (2, 5)), dq)
    qe, dqe = np.concatenate([q, hip], axis=1), np.concatenate([dq, dhip], axis=1)
    De = rows(biped.gen.mass_matrix_ext_vec(qe.T, p), (7, 7))
    J = rows(biped.gen.contact_jacobians_ext_vec(qe.T, p), (4, 7))
    J1, J2 = J[:, :2], J[:, 2:]
    momentum = np.einsum("nij,nj->ni", De, dqe)
    mu_landing, mu_trailing = friction_pair(friction)
    mask = rule.landing_mask(landing)
    mu_landing = rule.landing_friction(mu_landing, mask)
    mus = (mu_trailing, mu_landing)
    tol_v, tol_i = rule.mode_tolerances(np.max(np.abs(dqe), axis=1), np.max(np.abs(momentum), axis=1))
    found = np.zeros(n, dtype=bool)
    dqe_plus, impulses = np.full((n, 7), np.nan), np.full((n, 2, 2), np.nan)
    mode_used = np.full(n, rule.MODE_STICK)
    for mode2, dir2, mode1, dir1 in rule.mode_attempts(mu_landing, mu_trailing, mask):
        mode1, mode2 = int(mode1), int(mode2)
        v_plus, imp, ok = _solve_pair(De, momentum, J1, J2, ((mode1, dir1), (mode2, dir2)), mus)
        v1, v2 = np.einsum("nij,nj->ni", J1, v_plus), np.einsum("nij,nj->ni", J2, v_plus)
        with np.errstate(invalid="ignore"):
            good = ok & ~found & rule.mode_consistent(mode1, dir1, imp[:, 0, 0], imp[:, 0, 1], v1[:, 0], v1[:, 1],
                                                      mu_trailing, tol_v, tol_i) \
                & rule.mode_consistent(mode2, dir2, imp[:, 1, 0], imp[:, 1, 1], v2[:, 0], v2[:, 1],
                                       mu_landing, tol_v, tol_i)
        dqe_plus[good], impulses[good], mode_used[good] = v_plus[good], imp[good], mode2
        found |= good
    if not found.all():  # the rule's fallback: held, the trailing foot released when held pulls it down
        stick = (rule.MODE_STICK, 0.0)
        rest = ~found  # (each state's system is solved on its own: the others' rows change nothing)
        pieces = De[rest], momentum[rest], J1[rest], J2[rest]
        held_v, held_imp, _ = _solve_pair(*pieces, (stick, stick), mus)
        lift_v, lift_imp, _ = _solve_pair(*pieces, ((rule.MODE_LIFT, 0.0), stick), mus)
        lifts = rule.fallback_trailing_mode(held_imp[:, 0, 1]) != rule.MODE_STICK
        dqe_plus[rest] = np.where(lifts[:, None], lift_v, held_v)
        impulses[rest] = np.where(lifts[:, None, None], lift_imp, held_imp)
    admissible = found & (mode_used == rule.MODE_STICK)  # rule.failure: none only for a held landing found
    return {"q": q @ LEG_SWAP.T, "dq": dqe_plus[:, :5] @ LEG_SWAP.T, "impulses": impulses,
            "admissible": admissible, "friction_landing": friction_ratios(impulses[:, 1]), "landing_mode": mode_used}
