"""The stability study's rows for many points at once (issue 13 item 3), vectorised over the batch.

``stability_batch(points)`` gives, for a list of (robot, gait), the rows ``studies.stability.run_point``
gives one by one: the same path design (the impact map through the designed pre-impact state, the
20 conditions), the same Chebyshev quadrature of the zero dynamics, the same crest refinement, each
step done for the whole batch with numpy (the generated ``*_vec`` functions broadcast over a
points x nodes grid; the small linear systems are solved stacked).

Equal to the per-point route to round-off, not bitwise: stacked solves and matrix products sum in
another order (tests/test_stability_batch.py: 1e-12 relative on the map's coefficients). So the
stability study keeps the per-point route (its Table 2 / Figs 8-9 stay bitwise what they were) and
this is an opt-in for large sweeps; the sweep runner can hand it a chunk of points.
"""

from __future__ import annotations

import math

import numpy as np

from ..analysis.poincare import DEFAULT_NODES, classify, spectral_operators
from ..control.reference import H_0, H_Q, Q_0, Q_H, Q_TH3
from ..model.biped import LEGACY_CASES, LEG_SWAP, ImpactResult
from ..model.codegen import load_generated
from .limits import impact_columns

__all__ = ["stability_batch"]

#: Equispaced samples of the crest search (``poincare_map``'s default ``dense``).
DENSE = 241


def _basis(th3, derivative=0):
    """[1, t, ..., t^4] (or a derivative) along a new last axis: th3 (...,) -> (..., 5)."""
    t = np.asarray(th3, float)
    powers = np.empty(t.shape + (5,))
    powers[..., 0] = 1.0
    for k in range(1, 5):  # by products, not float powers (a third of the batch's time)
        powers[..., k] = powers[..., k - 1] * t
    coeff = np.ones(5)
    exps = np.arange(5)
    for k in range(derivative):
        coeff = coeff * np.clip(exps - k, 0, None)
    shifted = np.zeros_like(powers)
    shifted[..., derivative:] = powers[..., :5 - derivative]
    return coeff * shifted


def _configuration(h, th3):
    """q (..., 5) from outputs h (..., 4) and th3 (...,) (eq. 10)."""
    return h @ Q_H.T + th3[..., None] * Q_TH3 + Q_0


def _rows(values, shape):
    """A generated ``*_vec`` function's tuple of outputs as an array (..., *shape)."""
    out = np.stack(np.broadcast_arrays(*values), axis=-1)
    return out.reshape(out.shape[:-1] + shape)


#: Mode pairs (landing, trailing) of ``Biped.impact`` at friction = inf, in its order of preference
#: (no foot slides without a finite coefficient).
_PAIRS = (("stick", "stick"), ("stick", "lift"), ("lift", "stick"), ("lift", "lift"))
_BOUNCE = "impact: the landing foot bounces off (no impulse, moving up)"
_NO_MODE = ("impact: neither case is consistent (held, the old stance foot would be pulled down; "
            "released, it would move into the ground)")


def _impacts(gen, P, q, dq):
    """``Biped.impact`` at friction = inf for a batch: q, dq (N, 5) pre-impact; P (11, N) parameters.

    Every mode pair is solved for the whole batch and checked as ``Biped.impact`` checks it (the
    same tolerances), and the first consistent pair in its order of preference is used; with none,
    the held impact is reported (released when held pulls the old stance foot down).
    """
    n = q.shape[0]
    qT = q.T
    hip = _rows(gen.hip_vec(qT, P), (2,))
    dhip = np.einsum("nij,nj->ni", _rows(gen.hip_jacobian_vec(qT, P), (2, 5)), dq)
    qe = np.concatenate([q, hip], axis=1)
    dqe = np.concatenate([dq, dhip], axis=1)
    De = _rows(gen.mass_matrix_ext_vec(qe.T, P), (7, 7))
    J = _rows(gen.contact_jacobians_ext_vec(qe.T, P), (4, 7))
    J1, J2 = J[:, :2], J[:, 2:]
    momentum = np.einsum("nij,nj->ni", De, dqe)
    tol_v = 1e-10 * np.maximum(np.max(np.abs(dqe), axis=1), 1e-12)
    tol_i = 1e-10 * np.maximum(np.max(np.abs(momentum), axis=1), 1e-12)

    def solve(Jc):
        m = Jc.shape[1]
        kkt = np.zeros((n, 7 + m, 7 + m))
        kkt[:, :7, :7] = De
        kkt[:, :7, 7:] = -np.transpose(Jc, (0, 2, 1))
        kkt[:, 7:, :7] = Jc
        rhs = np.concatenate([momentum, np.zeros((n, m))], axis=1)
        sol = np.linalg.solve(kkt, rhs[..., None])[..., 0]
        return sol[:, :7], sol[:, 7:]

    zero = np.zeros((n, 2))
    dqe_ss, imp_ss = solve(J)
    dqe_sl, imp_sl = solve(J2)   # landing held, trailing released
    dqe_ls, imp_ls = solve(J1)   # trailing held, landing released
    solutions = {                # (dqe+, impulses (N, 2, 2) by leg: 0 trailing, 1 landing)
        ("stick", "stick"): (dqe_ss, imp_ss.reshape(n, 2, 2)),
        ("stick", "lift"): (dqe_sl, np.stack([zero, imp_sl], axis=1)),
        ("lift", "stick"): (dqe_ls, np.stack([imp_ls, zero], axis=1)),
        ("lift", "lift"): (dqe, np.zeros((n, 2, 2))),
    }
    velocity = {pair: np.stack([np.einsum("nj,nj->n", J1[:, k], v) for k in (0, 1)] +
                               [np.einsum("nj,nj->n", J2[:, k], v) for k in (0, 1)], axis=1).reshape(n, 2, 2)
                for pair, (v, _) in solutions.items()}

    def fits(mode, leg, pair):  # Biped's _consistent at mu = inf
        if mode == "stick":
            return solutions[pair][1][:, leg, 1] >= -tol_i
        return velocity[pair][:, leg, 1] > tol_v

    consistent = {pair: fits(pair[1], 0, pair) & fits(pair[0], 1, pair) for pair in _PAIRS}
    kinetic_before = 0.5 * np.einsum("ni,ni->n", dqe, momentum)
    results = []
    for k in range(n):
        found = tuple(pair for pair in _PAIRS if consistent[pair][k])
        if found:
            modes = found[0]
            failure, reason = ("impact_inadmissible", _BOUNCE) if modes[0] == "lift" else ("", "")
        else:
            modes = ("stick", "lift") if imp_ss[k, 1] < 0.0 else ("stick", "stick")
            failure, reason = "impact_inadmissible", _NO_MODE
        dqe_plus, impulses = solutions[modes][0][k], solutions[modes][1][k]
        v = velocity[modes][k]
        dq_plus = dqe_plus[:5]
        results.append(ImpactResult(q=LEG_SWAP @ q[k], dq=LEG_SWAP @ dq_plus, dq_unswapped=dq_plus,
                                    dqe_plus=dqe_plus, case=LEGACY_CASES.get(modes, "/".join(modes)),
                                    impulses=impulses, admissible=not failure, reason=reason,
                                    kinetic_before=float(kinetic_before[k]),
                                    kinetic_after=float(0.5 * dqe_plus @ De[k] @ dqe_plus),
                                    old_stance_lift_speed=float(v[0, 1]), modes=modes, consistent=found,
                                    failure=failure, contact_velocities=v))
    return results


def stability_batch(points, nodes: int = DEFAULT_NODES) -> list:
    """Stability rows of many points at once, as ``studies.stability.run_point`` gives them.

    Parameters
    ----------
    points : sequence of (RobotParams, GaitParams)
    nodes : int
        Chebyshev nodes of the quadrature (the study's default).

    Returns
    -------
    list of dict
        One row per point, in order, with the wave-1 keys of ``run_point`` (``status`` "ok" or
        "impact_inadmissible"); the limits along the stance and the per-foot friction columns
        (issue 11) are ``run_point``'s only.

    Raises
    ------
    ValueError
        For a gait with a finite friction coefficient: the batch solves the no-slip impact (both
        feet held, or the trailing foot lifting), which is ``run_point``'s Coulomb impact only at
        ``friction = inf``.
    """
    if not points:
        return []
    finite = [i for i, (_, g) in enumerate(points) if np.isfinite(g.friction)]
    if finite:
        raise ValueError(f"stability_batch covers the no-slip impact only (gait.friction = inf); "
                         f"points {finite[:5]} have a finite friction: use studies.stability.run_point")
    gen, _ = load_generated()
    robots = [r for r, _ in points]
    gaits = [g for _, g in points]
    P = np.array([r.vector() for r in robots]).T                      # (11, N)
    radius = np.array([r.radius for r in robots])
    L = np.array([r.leg_length for r in robots])
    mass = np.array([r.total_mass for r in robots])
    gravity = np.array([r.gravity for r in robots])
    step = np.array([g.step_angle for g in gaits])
    torso = np.array([g.torso_angle for g in gaits])
    s_f = np.array([np.asarray(g.final_slopes, float) for g in gaits])  # (N, 4)

    # --- the path design (control.reference.design_reference) --------------------------------
    th3_f = -0.5 * step
    h_f = np.stack([step, torso, L, L], axis=1)
    q_f = _configuration(h_f, th3_f)
    dq_f = -(s_f @ Q_H.T + Q_TH3)
    impacts = _impacts(gen, P, q_f, dq_f)
    q_i = np.array([imp.q for imp in impacts])
    dq_i = np.array([imp.dq for imp in impacts])
    th3_i = q_i[:, 4]
    h_i = q_i @ H_Q.T + H_0
    delta_th3 = dq_i[:, 4] / dq_f[:, 4]
    s_i = (dq_i @ H_Q.T) / dq_i[:, 4:5]
    h_m = np.stack([np.zeros_like(step), np.array([g.torso_mid_ratio for g in gaits]) * torso,
                    L + np.array([g.stance_extension for g in gaits]),
                    L - np.array([g.swing_retraction for g in gaits])], axis=1)
    lhs = np.stack([_basis(th3_f), _basis(th3_f, 1), _basis(np.zeros_like(step)), _basis(th3_i),
                    _basis(th3_i, 1)], axis=1)                         # (N, 5, 5)
    rhs = np.stack([h_f, s_f, h_m, h_i, s_i], axis=1)                  # (N, 5, 4)
    with np.errstate(all="ignore"):
        coeffs = np.transpose(np.linalg.solve(lhs, rhs), (0, 2, 1))    # (N, 4, 5)

        # --- the map (analysis.poincare.poincare_map) -------------------------------------------
        ops = spectral_operators(nodes, DENSE)
        half = 0.5 * (th3_i - th3_f)
        mid = 0.5 * (th3_i + th3_f)
        th3 = np.concatenate([mid[:, None] + half[:, None] * ops["x"], th3_i[:, None], th3_f[:, None]],
                             axis=1)                                   # (N, nodes + 2)
        h = np.einsum("nij,nmj->nmi", coeffs, _basis(th3))
        dh = np.einsum("nij,nmj->nmi", coeffs, _basis(th3, 1))
        q = _configuration(h, th3)                                     # (N, M, 5)
        dq = dh @ Q_H.T + Q_TH3
        qT = np.moveaxis(q, -1, 0)
        Pb = P[:, :, None]
        x_g = np.broadcast_to(gen.com_vec(qT, Pb)[0], th3.shape)
        Jc = gen.com_jacobian_vec(qT, Pb)
        dy_g = sum(Jc[5 + k] * dq[..., k] for k in range(5))
        S = gen.momentum_row_vec(qT, Pb)
        I_sigma = sum(S[k] * dq[..., k] for k in range(5))
        M, g, R = mass[:, None], gravity[:, None], radius[:, None]
        K1 = (-M * g * (x_g + R * th3) * I_sigma)[:, :nodes]
        K2 = (M * R * dy_g / I_sigma)[:, :nodes]
        hh = half[:, None]
        G = hh * (K2 @ ops["int_nodes"].T)
        integrand = K1 * np.exp(-2.0 * G)
        G_f = half * (K2 @ ops["int_end"])
        W_f = half * (integrand @ ops["int_end"])
        W_dense = hh * (integrand @ ops["int_dense"].T)
        I_i, I_f = I_sigma[:, nodes], I_sigma[:, nodes + 1]
        delta_ss = np.exp(G_f)
        delta_sigma = I_i * delta_th3 / I_f
        delta2 = delta_ss ** 2 * delta_sigma ** 2
        V = np.exp(2.0 * G_f) * W_f
        v_scale = np.max(np.abs(W_dense), axis=1)
        crest_th3 = mid[:, None] + half[:, None] * ops["x_dense"]
        xi_min_start, th3_crest = _crests(-W_dense, crest_th3)

    impulses = np.array([imp.impulses for imp in impacts])          # (N, 2, 2)
    iy_all = impulses[..., 1]
    iy_sum = iy_all.sum(axis=1)
    share = np.where(iy_sum != 0, iy_all[:, 0] / np.where(iy_sum != 0, iy_sum, 1.0), np.nan).tolist()
    th3_i_l, th3_f_l, delta_th3_l = th3_i.tolist(), th3_f.tolist(), delta_th3.tolist()
    delta2_l, V_l, v_scale_l = delta2.tolist(), V.tolist(), v_scale.tolist()
    delta_ss_l, delta_sigma_l = delta_ss.tolist(), delta_sigma.tolist()
    xi_min_start_l, th3_crest_l = xi_min_start.tolist(), th3_crest.tolist()
    I_i_l, I_f_l = I_i.tolist(), I_f.tolist()
    rows = []
    for k, (robot, gait) in enumerate(points):
        imp = impacts[k]
        row = {
            "radius": robot.radius,
            "leg_length": robot.leg_length,
            "step_angle": gait.step_angle,
            "torso_angle": gait.torso_angle,
            "th3_i": th3_i_l[k],
            "th3_f": th3_f_l[k],
            "delta_th3": delta_th3_l[k],
            "contact_distance": 2.0 * (robot.leg_length - robot.radius) * math.sin(gait.step_angle / 2.0),
            "impact_case": imp.case,
            "friction_required": imp.friction_required,
            "stance_impulse_share": share[k],
            **impact_columns(imp),
        }
        if not imp.admissible:
            row["status"] = imp.failure
            row["reason"] = imp.reason
            rows.append(row)
            continue
        d2, v = delta2_l[k], V_l[k]
        case = classify(d2, v, v_scale_l[k])
        xi_c = v / (1.0 - d2) if case in ("stable", "unstable") else float("nan")
        xi_min = xi_min_start_l[k] / delta_sigma_l[k] ** 2
        row.update({
            "delta_ss": delta_ss_l[k],
            "delta_sigma": delta_sigma_l[k],
            "delta2": d2,
            "V": v,
            "xi_c": xi_c,
            "case": case,
            "xi_min": xi_min,
            "xi_min_start": xi_min_start_l[k],
            "cycle_completes": bool(xi_c > xi_min) if math.isfinite(xi_c) else False,
            "th3_crest": th3_crest_l[k],
            "I_sigma_i": I_i_l[k],
            "I_sigma_f": I_f_l[k],
            "status": "ok",
            "reason": "",
        })
        rows.append(row)
    return rows


def _crests(values, th3):
    """``analysis.poincare._crest`` row by row: the maximum of each row of samples, refined by a
    parabola through the three best samples; (peak, where), each (N,)."""
    n, m = values.shape
    k = np.argmax(values, axis=1)
    rows = np.arange(n)
    peak = values[rows, k]
    where = th3[rows, k]
    inner = (k > 0) & (k < m - 1)
    kk = np.clip(k, 1, m - 2)
    y0, y1, y2 = values[rows, kk - 1], values[rows, kk], values[rows, kk + 1]
    curvature = y0 - 2.0 * y1 + y2
    refine = inner & (curvature < 0)
    shift = np.where(refine, 0.5 * (y0 - y2) / np.where(refine, curvature, 1.0), 0.0)
    peak = np.where(refine, y1 - 0.25 * (y0 - y2) * shift, peak)
    where = np.where(refine, th3[rows, kk] + shift * (th3[:, 1] - th3[:, 0]), where)
    return np.maximum(0.0, peak), where
