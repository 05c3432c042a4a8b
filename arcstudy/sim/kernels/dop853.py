"""The DOP853 integrator (scipy's coefficients and step-size control) and the dense output of its
accepted steps, as compiled kernels."""

import math

import numpy as np

from .biped import accelerations
from .jit import kernel


# scipy's step-size control (scipy.integrate._ivp.rk)
SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
ERROR_EXPONENT = -1.0 / 8.0   # DOP853: error estimator of order 7
N_STAGES = 12
#: Rejected tries in a row after which a step is given up as OUTCOME_INTEGRATION_FAILED. Each try
#: shrinks the step by at least SAFETY (0.9), so 100 tries take it down by 4e-5 at least: past what
#: any tolerance asks of a smooth closed loop, short of what the min_step floor would let run on.
MAX_REJECTED = 100


@kernel
def rk_step(t, y, f, h, A, B, C, K, y_new, ytmp, p, coeffs, kp, kd, torque_free, work):
    """One DOP853 step of size h (scipy's ``rk_step``): y_new, and K[12] = f(y_new)."""
    n = 10
    for i in range(n):
        K[0, i] = f[i]
    # Each component's sum over the stages runs in the stages' order (so every value is the
    # plain loop's, bitwise), but with the components innermost: ten independent sums that the
    # compiler vectorises, instead of one chain of dependent additions per component.
    for s in range(1, N_STAGES):
        for i in range(n):
            ytmp[i] = 0.0
        for j in range(s):
            a = A[s, j]
            for i in range(n):
                ytmp[i] += K[j, i] * a
        for i in range(n):
            ytmp[i] = y[i] + ytmp[i] * h
        accelerations(ytmp, p, coeffs, kp, kd, torque_free, work, K[s])
    for i in range(n):
        y_new[i] = 0.0
    for j in range(N_STAGES):
        b = B[j]
        for i in range(n):
            y_new[i] += K[j, i] * b
    for i in range(n):
        y_new[i] = y[i] + h * y_new[i]
    accelerations(y_new, p, coeffs, kp, kd, torque_free, work, K[N_STAGES])


@kernel
def error_norm(K, h, y, y_new, rtol, atol, E3, E5):
    """scipy's DOP853 ``_estimate_error_norm``."""
    n = 10
    e5 = 0.0
    e3 = 0.0
    for i in range(n):
        scale = atol + max(abs(y[i]), abs(y_new[i])) * rtol
        a5 = 0.0
        a3 = 0.0
        for j in range(N_STAGES + 1):
            a5 += K[j, i] * E5[j]
            a3 += K[j, i] * E3[j]
        a5 /= scale
        a3 /= scale
        e5 += a5 * a5
        e3 += a3 * a3
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    denom = e5 + 0.01 * e3
    return abs(h) * e5 / math.sqrt(denom * n)


@kernel
def initial_step(t0, y0, f0, t_bound, rtol, atol, p, coeffs, kp, kd, torque_free, work, ytmp, ftmp):
    """scipy's ``select_initial_step`` for an error estimator of order 7."""
    n = 10
    interval = abs(t_bound - t0)
    if interval == 0.0:
        return 0.0
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        scale = atol + abs(y0[i]) * rtol
        d0 += (y0[i] / scale) ** 2
        d1 += (f0[i] / scale) ** 2
    d0 = math.sqrt(d0 / n)
    d1 = math.sqrt(d1 / n)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, interval)
    for i in range(n):
        ytmp[i] = y0[i] + h0 * f0[i]
    accelerations(ytmp, p, coeffs, kp, kd, torque_free, work, ftmp)
    d2 = 0.0
    for i in range(n):
        scale = atol + abs(y0[i]) * rtol
        d2 += ((ftmp[i] - f0[i]) / scale) ** 2
    d2 = math.sqrt(d2 / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100.0 * h0, h1, interval)


@kernel
def hermite(t0, x0, f0, t1, x1, f1, t, out):
    """Quintic Hermite interpolation of q (from q, q', q'' at both ends) and its derivative for q'.

    Exact at the nodes; error O(h^6) in q and O(h^5) in q' between them. Only the first guess of an
    event's time comes from it (``refine_event`` does the rest).
    """
    h = t1 - t0
    s = (t - t0) / h if h != 0.0 else 0.0
    s2 = s * s
    s3 = s2 * s
    s4 = s3 * s
    s5 = s4 * s
    b0 = 1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5
    b1 = s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5
    b2 = 0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5
    b3 = 10.0 * s3 - 15.0 * s4 + 6.0 * s5
    b4 = -4.0 * s3 + 7.0 * s4 - 3.0 * s5
    b5 = 0.5 * s3 - s4 + 0.5 * s5
    d0 = -30.0 * s2 + 60.0 * s3 - 30.0 * s4
    d1 = 1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4
    d2 = s - 4.5 * s2 + 6.0 * s3 - 2.5 * s4
    d3 = -d0
    d4 = -12.0 * s2 + 28.0 * s3 - 15.0 * s4
    d5 = 1.5 * s2 - 4.0 * s3 + 2.5 * s4
    hh = h * h
    for i in range(5):
        out[i] = (b0 * x0[i] + h * b1 * x0[5 + i] + hh * b2 * f0[5 + i]
                  + b3 * x1[i] + h * b4 * x1[5 + i] + hh * b5 * f1[5 + i])
        if h != 0.0:
            out[5 + i] = (d0 * x0[i] + h * d1 * x0[5 + i] + hh * d2 * f0[5 + i]
                          + d3 * x1[i] + h * d4 * x1[5 + i] + hh * d5 * f1[5 + i]) / h
        else:
            out[5 + i] = x0[5 + i]


@kernel
def hermite_accelerations(t0, x0, f0, t1, x1, f1, t, out, fout):
    """``hermite``'s state at t into ``out`` and its time derivative [q', q''] into ``fout``, q''
    from the quintic's second derivative (error O(h^4) between the nodes): the contact forces
    along a step without evaluating the closed loop."""
    hermite(t0, x0, f0, t1, x1, f1, t, out)
    h = t1 - t0
    if h == 0.0:
        for i in range(10):
            fout[i] = f0[i]
        return
    s = (t - t0) / h
    s2 = s * s
    s3 = s2 * s
    a0 = -60.0 * s + 180.0 * s2 - 120.0 * s3
    a1 = -36.0 * s + 96.0 * s2 - 60.0 * s3
    a2 = 1.0 - 9.0 * s + 18.0 * s2 - 10.0 * s3
    a3 = -a0
    a4 = -24.0 * s + 84.0 * s2 - 60.0 * s3
    a5 = 3.0 * s - 12.0 * s2 + 10.0 * s3
    hh = h * h
    for i in range(5):
        fout[i] = out[5 + i]
        fout[5 + i] = (a0 * x0[i] + h * a1 * x0[5 + i] + hh * a2 * f0[5 + i]
                       + a3 * x1[i] + h * a4 * x1[5 + i] + hh * a5 * f1[5 + i]) / hh


#: Nodes per dense interpolant: Hermite on 6 neighbouring nodes (values and derivatives), degree 11.
#: Measured against a 1e-13 solution: ~2e-12 in the tracking transient (DOP853's own dense output
#: ~1e-11; a 4-node Hermite ~4e-10, a one-interval quintic ~1e-7), and energy kept to ~4e-9 J where a
#: torque-free robot collapses (4 nodes: 5e-7 J).
DENSE_NODES = 6


@kernel
def dense_coefficients(node_t, node_x, node_f, n, seg, z, coef, width=10):
    """Newton coefficients of the Hermite interpolant of x (values x, derivatives f) on the nodes
    around segment ``seg`` (up to DENSE_NODES of them); returns the number of terms. ``width``:
    only the first components of x (each is computed on its own: the same values)."""
    m = min(DENSE_NODES, n)
    first = min(max(seg - (m - 2) // 2, 0), n - m)
    terms = 2 * m
    for a in range(m):
        z[2 * a] = node_t[first + a]
        z[2 * a + 1] = node_t[first + a]
    for a in range(m):
        for i in range(width):
            coef[2 * a, i] = node_x[first + a, i]
            coef[2 * a + 1, i] = node_x[first + a, i]
    for j in range(1, terms):
        for r in range(terms - 1, j - 1, -1):
            if j == 1 and r % 2 == 1:
                for i in range(width):
                    coef[r, i] = node_f[first + r // 2, i]
            else:
                inv = 1.0 / (z[r] - z[r - j])
                for i in range(width):
                    coef[r, i] = (coef[r, i] - coef[r - 1, i]) * inv
    return terms


@kernel
def dense_value(z, coef, terms, t, out, width=10):
    """The Hermite interpolant (Newton form) at t (its first ``width`` components), by Horner's
    rule with the components innermost (vectorised; each the same operations as on its own)."""
    for i in range(width):
        out[i] = coef[terms - 1, i]
    for r in range(terms - 2, -1, -1):
        d = t - z[r]
        for i in range(width):
            out[i] = out[i] * d + coef[r, i]


@kernel
def store_node(n, node_t, node_x, node_f, t, x, f):
    """Append a node, doubling the buffers when full; returns the (possibly new) buffers."""
    if n == node_t.shape[0]:
        cap = 2 * n
        nt = np.empty(cap)
        nx = np.empty((cap, 10))
        nf = np.empty((cap, 10))
        nt[:n] = node_t[:n]
        nx[:n] = node_x[:n]
        nf[:n] = node_f[:n]
        node_t, node_x, node_f = nt, nx, nf
    node_t[n] = t
    for i in range(10):
        node_x[n, i] = x[i]
        node_f[n, i] = f[i]
    return node_t, node_x, node_f
