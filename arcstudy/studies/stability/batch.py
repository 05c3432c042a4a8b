"""The stability study's rows for many points at once (issue 13 item 3), vectorised over the batch.

``stability_batch(points)`` gives, for a list of (robot, gait), the rows ``studies.stability.point.run_point``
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

from ...analysis.poincare import DEFAULT_NODES, classify, spectral_operators
from ...control.reference import H_0, H_Q, Q_0, Q_H, Q_TH3, extra_path_terms
from ...model import impact_rule as rule
from ...model.biped import LEG_SWAP
from ...model.codegen import load_generated
from ...model.impact_batch import friction_ratios
from ...model.impact_batch import rows as _rows  # a local name here is ``rows``

__all__ = ["no_slip_impacts", "stability_batch"]

#: Equispaced samples of the crest search (``poincare_map``'s default ``dense``).
DENSE = 241


def _basis(th3, derivative=0, degree=4):
    """[1, t, ..., t^degree] (or a derivative) along a new last axis: th3 (...,) -> (..., degree + 1)."""
    t = np.asarray(th3, float)
    size = degree + 1
    powers = np.empty(t.shape + (size,))
    powers[..., 0] = 1.0
    for k in range(1, size):  # by products, not float powers (a third of the batch's time)
        powers[..., k] = powers[..., k - 1] * t
    coeff = np.ones(size)
    exps = np.arange(size)
    for k in range(derivative):
        coeff = coeff * np.clip(exps - k, 0, None)
    shifted = np.zeros_like(powers)
    shifted[..., derivative:] = powers[..., :size - derivative]
    return coeff * shifted


def _configuration(h, th3):
    """q (..., 5) from outputs h (..., 4) and th3 (...,) (eq. 10)."""
    return h @ Q_H.T + th3[..., None] * Q_TH3 + Q_0


#: The mode pairs ``Biped.impact`` tries at friction = inf (no foot slides without a finite
#: coefficient), in its order of preference: rows (landing mode, direction, trailing mode, direction).
_ATTEMPTS = rule.mode_attempts(math.inf, math.inf, rule.ALL_MODES)


def no_slip_impacts(gen, P, q, dq):
    """``Biped.impact`` at friction = inf for a batch: q, dq (N, 5) pre-impact; P (11, N) parameters.

    Every mode pair of the rule (``model.impact_rule``) is solved for the whole batch and checked
    by the rule's consistency test, the first consistent pair is used; with none, the rule's
    fallback (the held impact, released when held pulls the old stance foot down).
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
    tol_v, tol_i = rule.mode_tolerances(np.max(np.abs(dqe), axis=1), np.max(np.abs(momentum), axis=1))

    def solve(landing, trailing):
        """(dqe+, impulses (N, 2, 2) by leg: 0 trailing, 1 landing) of a pair of held or lifting
        feet: a held foot's two contact rows in the KKT system, nothing for a lifting one."""
        if rule.MODE_SLIDE in (landing, trailing):
            raise ValueError("the batch solves held and lifting feet only (friction = inf)")
        held = [leg for leg, mode in ((0, trailing), (1, landing)) if mode == rule.MODE_STICK]
        if not held:
            return dqe, np.zeros((n, 2, 2))
        Jc = J if len(held) == 2 else (J1, J2)[held[0]]
        m = Jc.shape[1]
        kkt = np.zeros((n, 7 + m, 7 + m))
        kkt[:, :7, :7] = De
        kkt[:, :7, 7:] = -np.transpose(Jc, (0, 2, 1))
        kkt[:, 7:, :7] = Jc
        rhs = np.concatenate([momentum, np.zeros((n, m))], axis=1)
        sol = np.linalg.solve(kkt, rhs[..., None])[..., 0]
        impulses = np.zeros((n, 2, 2))
        for k, leg in enumerate(held):
            impulses[:, leg] = sol[:, 7 + 2 * k:9 + 2 * k]
        return sol[:, :7], impulses

    pairs = [(int(landing), int(trailing)) for landing, _, trailing, _ in _ATTEMPTS]
    solutions = [solve(*pair) for pair in pairs]
    velocity = [np.stack([np.einsum("nj,nj->n", J1[:, k], v) for k in (0, 1)] +
                         [np.einsum("nj,nj->n", J2[:, k], v) for k in (0, 1)], axis=1).reshape(n, 2, 2)
                for v, _ in solutions]
    consistent = np.stack([
        rule.mode_consistent(trailing, d1, imp[:, 0, 0], imp[:, 0, 1], vel[:, 0, 0], vel[:, 0, 1], math.inf,
                             tol_v, tol_i)
        & rule.mode_consistent(landing, d2, imp[:, 1, 0], imp[:, 1, 1], vel[:, 1, 0], vel[:, 1, 1], math.inf,
                               tol_v, tol_i)
        for (landing, d2, trailing, d1), (_, imp), vel in zip(_ATTEMPTS, solutions, velocity)], axis=1)  # (N, pairs)
    found = consistent.any(axis=1)
    # the first consistent pair; with none, the rule's fallback from the held impact
    held_impulses = solutions[pairs.index((rule.MODE_STICK, rule.MODE_STICK))][1]
    fallback = rule.fallback_trailing_mode(held_impulses[:, 0, 1])
    fallback_index = np.array([pairs.index((rule.MODE_STICK, mode)) for mode in fallback.tolist()], dtype=np.int64)
    chosen = np.where(found, np.argmax(consistent, axis=1), fallback_index)
    rows = np.arange(n)
    dqe_plus = np.stack([s[0] for s in solutions])[chosen, rows]
    impulses = np.stack([s[1] for s in solutions])[chosen, rows]
    v = np.stack(velocity)[chosen, rows]
    names = [(rule.CONTACT_MODES[landing], rule.CONTACT_MODES[trailing]) for landing, trailing in pairs]
    verdicts = [rule.failure_reason(f, pairs[c][0], held_impulses[k], math.inf, math.inf)
                for k, (f, c) in enumerate(zip(found.tolist(), chosen.tolist()))]
    trailing, landing = friction_ratios(impulses[:, 0]), friction_ratios(impulses[:, 1])
    held_trailing = np.array([pairs[c][1] == rule.MODE_STICK for c in chosen.tolist()], dtype=bool)
    held_landing = np.array([pairs[c][0] == rule.MODE_STICK for c in chosen.tolist()], dtype=bool)
    return {
        "q": q @ LEG_SWAP.T, "dq": dqe_plus[:, :5] @ LEG_SWAP.T, "impulses": impulses,
        "admissible": np.array([not failure for failure, _ in verdicts], dtype=bool),
        "reason": np.array([reason for _, reason in verdicts], dtype=object),
        "case": np.array([rule.case_name(*pair) for pair in names], dtype=object)[chosen],
        "impact_modes": np.array(["/".join(pair) for pair in names], dtype=object)[chosen],
        "impact_solutions": consistent.sum(axis=1).astype(np.int64),
        "friction_landing": landing, "friction_trailing": trailing,
        # ImpactResult.friction_required: the largest ratio of the held feet, 0 with none held
        "friction_required": np.where(held_trailing & held_landing, np.maximum(trailing, landing),
                                      np.where(held_landing, landing, np.where(held_trailing, trailing, 0.0))),
        "lift_speed": v[:, 0, 1],
    }


#: The map's columns, null where the impact is inadmissible (``run_point`` stops before the map).
MAP_COLUMNS = ("delta_ss", "delta_sigma", "delta2", "V", "xi_c", "case", "xi_min", "xi_min_start",
               "cycle_completes", "th3_crest", "I_sigma_i", "I_sigma_f")


def stability_batch(points, nodes: int = DEFAULT_NODES) -> list:
    """Stability rows of many points at once, as ``studies.stability.point.run_point`` gives them.

    Parameters
    ----------
    points : sequence of (RobotParams, GaitParams)
    nodes : int
        Chebyshev nodes of the quadrature (the study's default).

    Returns
    -------
    list of dict
        One row per point, in order, with the keys of ``run_point`` without the (opt-in) limits
        along the stance: no map columns where the impact is inadmissible.

    Raises
    ------
    ValueError
        For a gait with a finite friction coefficient: the batch solves the no-slip impact, which
        is ``run_point``'s Coulomb impact only at ``friction = inf``.
    """
    columns, ok = stability_columns(points, nodes)
    keys = list(columns)
    values = [columns[key].tolist() for key in keys]
    rows = []
    for k in range(len(ok)):
        row = {key: value[k] for key, value in zip(keys, values)}
        if not ok[k]:
            for key in MAP_COLUMNS:
                del row[key]
        rows.append(row)
    return rows


def stability_columns(points, nodes: int = DEFAULT_NODES) -> tuple[dict, np.ndarray]:
    """``stability_batch`` as columns: ({column: array (N,)}, admissible impact (N,) bool).

    The map's columns hold the map of every point; where the impact is inadmissible (the second
    array False) ``run_point`` has none, and a table must store them as null.
    """
    if not points:
        return {}, np.zeros(0, bool)
    finite = [i for i, (_, g) in enumerate(points) if np.isfinite(g.friction)]
    if finite:
        raise ValueError(f"stability_batch covers the no-slip impact only (gait.friction = inf); "
                         f"points {finite[:5]} have a finite friction: use studies.stability.point.run_point")
    gen, _ = load_generated()
    robots = [r for r, _ in points]
    gaits = [g for _, g in points]
    vectors: dict[int, np.ndarray] = {}  # a sweep's points share their robot objects
    for r in robots:
        if id(r) not in vectors:
            vectors[id(r)] = r.vector()
    P = np.array([vectors[id(r)] for r in robots]).T                  # (11, N)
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
    imp = no_slip_impacts(gen, P, q_f, dq_f)
    q_i, dq_i = imp["q"], imp["dq"]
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
        degree = max(g.degree for g in gaits)
        if degree > 4:  # the higher-degree terms, point by point; a lower-degree path is zero-padded
            coeffs = np.concatenate([coeffs, np.zeros((len(gaits), 4, degree - 4))], axis=2)
            for k, g in enumerate(gaits):
                if g.extra_coefficients:
                    extra = extra_path_terms(g.extra_coefficients, th3_f[k], th3_i[k])
                    coeffs[k, :, :extra.shape[1]] += extra

        # --- the map (analysis.poincare.poincare_map) -------------------------------------------
        ops = spectral_operators(nodes, DENSE)
        half = 0.5 * (th3_i - th3_f)
        mid = 0.5 * (th3_i + th3_f)
        th3 = np.concatenate([mid[:, None] + half[:, None] * ops["x"], th3_i[:, None], th3_f[:, None]],
                             axis=1)                                   # (N, nodes + 2)
        h = np.einsum("nij,nmj->nmi", coeffs, _basis(th3, 0, degree))
        dh = np.einsum("nij,nmj->nmi", coeffs, _basis(th3, 1, degree))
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

    iy = imp["impulses"][..., 1]
    iy_sum = iy.sum(axis=1)
    with np.errstate(all="ignore"):
        share = np.where(iy_sum != 0, iy[:, 0] / np.where(iy_sum != 0, iy_sum, 1.0), np.nan)
        case = np.array([classify(d2, v, scale) for d2, v, scale in zip(delta2.tolist(), V.tolist(),
                                                                         v_scale.tolist())], dtype=object)
        cycle = (case == "stable") | (case == "unstable")
        xi_c = np.where(cycle, V / (1.0 - delta2), np.nan)
        xi_min = xi_min_start / delta_sigma ** 2
    columns = {
        "radius": radius, "leg_length": L, "step_angle": step, "torso_angle": torso,
        "th3_i": th3_i, "th3_f": th3_f, "delta_th3": delta_th3,
        "contact_distance": 2.0 * (L - radius) * np.sin(step / 2.0),
        "impact_case": imp["case"], "friction_required": imp["friction_required"], "stance_impulse_share": share,
        "impact_modes": imp["impact_modes"], "impact_solutions": imp["impact_solutions"],
        "friction_landing": imp["friction_landing"], "friction_trailing": imp["friction_trailing"],
        "delta_ss": delta_ss, "delta_sigma": delta_sigma, "delta2": delta2, "V": V, "xi_c": xi_c, "case": case,
        "xi_min": xi_min, "xi_min_start": xi_min_start,
        "cycle_completes": np.isfinite(xi_c) & (xi_c > xi_min), "th3_crest": th3_crest,
        "I_sigma_i": I_i, "I_sigma_f": I_f,
        "status": np.where(imp["admissible"], "ok", "impact_inadmissible").astype(object),
        "reason": imp["reason"],
    }
    return columns, imp["admissible"]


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
