"""The DOP853 integrator (scipy's coefficients and step-size control), its dense output and its
event location, as compiled kernels written against a right-hand side passed in.

``integrator(rhs, event, event_uses_derivative)`` compiles the parts that call the problem:

* ``rhs(t, y, args, f)`` writes dy/dt at (t, y) into ``f``; ``args`` is the problem's own tuple
  (parameters, scratch), handed through untouched;
* ``event(k, phase, t, y, f, args, g)`` returns the value of event function k at (t, y, f) (``g``:
  scratch of one value per event it may use); ``phase`` is the caller's, e.g. to switch events on
  and off;
* ``event_uses_derivative(k)``: whether event k reads ``f`` (else a state on the interpolant is
  given no derivative, which saves a right-hand side per root-finding iteration).

For states of ``dim`` components it returns the kernels of that problem: ``rk_step``, ``initial_step``, ``advance`` (one accepted
step under scipy's step-size control), ``first_crossing`` (scipy's ``find_active_events`` and the
earliest root on the interpolant), ``interpolated_event``, ``bracket_root``, ``refine_event`` (the
event time to full accuracy, by redoing the step) and ``integrate`` (a whole integration to the
first event, for problems without more to do between steps). numba compiles a function passed as
an argument into the caller only as a pointer that defeats its cache ("uses dynamic globals"); a
closure over it compiles it in and caches (the closure's variables are part of numba's key).
Unpack them into module-level names, as ``kernels.step`` does for the biped: a closure's cache
entry is keyed by a hash of its closure cells, which differs per process, so an entry point that
Python calls must be a module-level kernel calling them (its own entry is found again).

States are [q, q'] of a second-order system for the quintic Hermite (``hermite``: q, q', q'' at
both ends of a step) that locates events; the dense output of many steps (``dense_coefficients``,
``dense_value``) interpolates any state. These and the error norm are made by ``integrator`` too,
so that the state's size is a constant of their machine code.
"""

import math
from types import SimpleNamespace

import numpy as np

from .jit import kernel, leaf

# scipy's step-size control (scipy.integrate._ivp.rk)
SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
ERROR_EXPONENT = -1.0 / 8.0   # DOP853: error estimator of order 7
N_STAGES = 12
#: Rejected tries in a row after which a step is given up (``STEP_FAILED``). Each try shrinks the
#: step by at least SAFETY (0.9), so 100 tries take it down by 4e-5 at least: past what any
#: tolerance asks of a smooth closed loop, short of what the min_step floor would let run on.
MAX_REJECTED = 100

#: How ``advance`` and ``integrate`` end: a step accepted, the step failed (the step size fell
#: below the spacing of numbers, the error estimate was not a number, or MAX_REJECTED tries were
#: rejected), t_bound reached, an event (``integrate``).
STEP_ACCEPTED = 0
STEP_FAILED = 1
STEP_BOUND = 2
STEP_EVENT = 3

#: How close to zero ``refine_event`` takes an event function, relative to its bracket's scale:
#: EVENT_TOLERANCE, or EVENT_PER_RTOL x rtol at an integration tolerance looser than
#: EVENT_TIGHT_RTOL (the Monte Carlo's, docs/decisions/D231). At rtol <= 1e-8 (every paper config)
#: it is 1e-12 exactly, as it always was.
EVENT_TOLERANCE = 1e-12
EVENT_PER_RTOL = 1e-2
EVENT_TIGHT_RTOL = 1e-8

#: Nodes per dense interpolant: Hermite on 6 neighbouring nodes (values and derivatives), degree 11.
#: Measured against a 1e-13 solution: ~2e-12 in the tracking transient (DOP853's own dense output
#: ~1e-11; a 4-node Hermite ~4e-10, a one-interval quintic ~1e-7), and energy kept to ~4e-9 J where a
#: torque-free robot collapses (4 nodes: 5e-7 J).
DENSE_NODES = 6


@leaf
def event_tolerance(rtol):
    """``refine_event``'s stopping tolerance on |g| relative to its bracket's scale, at rtol."""
    if rtol <= EVENT_TIGHT_RTOL:
        return EVENT_TOLERANCE
    return max(EVENT_TOLERANCE, EVENT_PER_RTOL * rtol)


@leaf
def hermite_bounds(q0, q1, v0, v1, a0, a1, h):
    """Upper bounds over a step of length h of one component of ``hermite``'s quintic through
    (q0, v0, a0) and (q1, v1, a1) (value, first and second time derivatives at the step's ends):
    (max |q - q0|, max |dq/dt|, max |d2q/dt2|, max |d3q/dt3|).

    In s = tau / h the quintic is the sum of c_k s^k, c_0 = q0, c_1 = h v0, c_2 = h^2 a0 / 2 and
    c_3..c_5 from ``hermite``'s basis; on 0 <= s <= 1 each derivative is at most the sum of its
    terms' magnitudes. Not a number where h is zero or a datum is not a number."""
    d = q1 - q0
    w0 = h * v0
    w1 = h * v1
    b0 = h * h * a0
    b1 = h * h * a1
    c1 = abs(w0)
    c2 = abs(0.5 * b0)
    c3 = abs(10.0 * d - 6.0 * w0 - 4.0 * w1 - 1.5 * b0 + 0.5 * b1)
    c4 = abs(-15.0 * d + 8.0 * w0 + 7.0 * w1 + 1.5 * b0 - b1)
    c5 = abs(6.0 * d - 3.0 * w0 - 3.0 * w1 - 0.5 * b0 + 0.5 * b1)
    inv = 1.0 / h
    return (c1 + c2 + c3 + c4 + c5,
            (c1 + 2.0 * c2 + 3.0 * c3 + 4.0 * c4 + 5.0 * c5) * inv,
            (2.0 * c2 + 6.0 * c3 + 12.0 * c4 + 20.0 * c5) * inv * inv,
            (6.0 * c3 + 24.0 * c4 + 60.0 * c5) * inv * inv * inv)


def integrator(rhs, event, event_uses_derivative, dim):
    """The kernels of DOP853 for one problem (the module's docstring) with states of ``dim``
    components, as a namespace: ``error_norm``, ``hermite``, ``hermite_accelerations``,
    ``dense_coefficients``, ``dense_rolling``, ``dense_value``, ``store_node`` (which need no
    right-hand side) and
    ``rk_step``, ``initial_step``, ``advance``, ``interpolated_event``, ``bracket_root``,
    ``first_crossing``, ``refine_event``, ``integrate``. ``dim`` is a constant of the compiled code:
    loops over the components have a constant trip count, which the compiler unrolls and vectorises
    (with a run-time ``y.shape[0]`` the biped's walk ran ~40 % slower)."""
    half = dim // 2

    @leaf
    def error_norm(K, h, y, y_new, rtol, atol, E3, E5):
        """scipy's DOP853 ``_estimate_error_norm``."""
        n = dim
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


    @leaf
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
        m = half
        for i in range(m):
            out[i] = (b0 * x0[i] + h * b1 * x0[m + i] + hh * b2 * f0[m + i]
                      + b3 * x1[i] + h * b4 * x1[m + i] + hh * b5 * f1[m + i])
            if h != 0.0:
                out[m + i] = (d0 * x0[i] + h * d1 * x0[m + i] + hh * d2 * f0[m + i]
                              + d3 * x1[i] + h * d4 * x1[m + i] + hh * d5 * f1[m + i]) / h
            else:
                out[m + i] = x0[m + i]


    @leaf
    def hermite_accelerations(t0, x0, f0, t1, x1, f1, t, out, fout):
        """``hermite``'s state at t into ``out`` and its time derivative [q', q''] into ``fout``, q''
        from the quintic's second derivative (error O(h^4) between the nodes): the contact forces
        along a step without evaluating the closed loop.

        One pass over the components with the basis' products by h hoisted: each value is
        ``hermite``'s expression term for term (``h * b1 * x`` is ``(h * b1) * x``), so bitwise
        the same, at ~2/3 of the cost of ``hermite`` and a second loop (D370)."""
        h = t1 - t0
        if h == 0.0:
            hermite(t0, x0, f0, t1, x1, f1, t, out)
            for i in range(dim):
                fout[i] = f0[i]
            return
        s = (t - t0) / h
        s2 = s * s
        s3 = s2 * s
        s4 = s3 * s
        s5 = s4 * s
        hh = h * h
        b0 = 1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5
        b1 = h * (s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5)
        b2 = hh * (0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5)
        b3 = 10.0 * s3 - 15.0 * s4 + 6.0 * s5
        b4 = h * (-4.0 * s3 + 7.0 * s4 - 3.0 * s5)
        b5 = hh * (0.5 * s3 - s4 + 0.5 * s5)
        d0 = -30.0 * s2 + 60.0 * s3 - 30.0 * s4
        d1 = h * (1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4)
        d2 = hh * (s - 4.5 * s2 + 6.0 * s3 - 2.5 * s4)
        d3 = -d0
        d4 = h * (-12.0 * s2 + 28.0 * s3 - 15.0 * s4)
        d5 = hh * (1.5 * s2 - 4.0 * s3 + 2.5 * s4)
        a0 = -60.0 * s + 180.0 * s2 - 120.0 * s3
        a1 = h * (-36.0 * s + 96.0 * s2 - 60.0 * s3)
        a2 = hh * (1.0 - 9.0 * s + 18.0 * s2 - 10.0 * s3)
        a3 = -a0
        a4 = h * (-24.0 * s + 84.0 * s2 - 60.0 * s3)
        a5 = hh * (3.0 * s - 12.0 * s2 + 10.0 * s3)
        m = half
        for i in range(m):
            q0, v0, c0 = x0[i], x0[m + i], f0[m + i]
            q1, v1, c1 = x1[i], x1[m + i], f1[m + i]
            out[i] = b0 * q0 + b1 * v0 + b2 * c0 + b3 * q1 + b4 * v1 + b5 * c1
            v = (d0 * q0 + d1 * v0 + d2 * c0 + d3 * q1 + d4 * v1 + d5 * c1) / h
            out[m + i] = v
            fout[i] = v
            fout[m + i] = (a0 * q0 + a1 * v0 + a2 * c0 + a3 * q1 + a4 * v1 + a5 * c1) / hh


    #: Nodes per dense interpolant: Hermite on 6 neighbouring nodes (values and derivatives), degree 11.
    #: Measured against a 1e-13 solution: ~2e-12 in the tracking transient (DOP853's own dense output
    #: ~1e-11; a 4-node Hermite ~4e-10, a one-interval quintic ~1e-7), and energy kept to ~4e-9 J where a
    #: torque-free robot collapses (4 nodes: 5e-7 J).
    DENSE_NODES = 6


    @leaf
    def dense_coefficients(node_t, node_x, node_f, n, seg, z, coef, width=dim):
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


    @leaf
    def dense_rolling(node_t, node_x, node_f, n, seg, z, coef, table, first_prev, width=dim):
        """``dense_coefficients`` of segment ``seg`` for a caller that walks the segments forward,
        from a table of divided differences kept between its calls: (terms, first), ``first`` the
        window's first node, to pass back as ``first_prev`` next time (-1 the first time).

        A divided difference over the doubled node times z_a..z_b is computed from the same two
        entries and the same 1 / (z_b - z_a) whichever window it is a part of, so a window moved
        by k nodes needs only the 2k new rows of the table (``table``: (2 DENSE_NODES,
        2 DENSE_NODES, width), row b of z_b at b mod 2 DENSE_NODES, entry j the difference over
        z_(b-j)..z_b), not the whole triangle: every coefficient is ``dense_coefficients``', bitwise,
        at a third of the cost per segment (D371). ``z`` and ``coef`` are the window's when
        ``first`` is ``first_prev`` (the window did not move: nothing is done)."""
        m = min(DENSE_NODES, n)
        first = min(max(seg - (m - 2) // 2, 0), n - m)
        terms = 2 * m
        if first == first_prev:
            return terms, first
        ring = 2 * DENSE_NODES
        start = 2 * first
        lo = start if (first_prev < 0 or first < first_prev or first - first_prev >= m) else 2 * (first_prev + m)
        for b in range(lo, start + terms):
            row = b % ring
            prev = (b - 1) % ring
            a = b // 2
            for i in range(width):
                table[row, 0, i] = node_x[a, i]
            for j in range(1, b - start + 1):
                if j == 1 and b % 2 == 1:
                    for i in range(width):
                        table[row, 1, i] = node_f[a, i]
                else:
                    inv = 1.0 / (node_t[a] - node_t[(b - j) // 2])
                    for i in range(width):
                        table[row, j, i] = (table[row, j - 1, i] - table[prev, j - 1, i]) * inv
        for a in range(m):
            z[2 * a] = node_t[first + a]
            z[2 * a + 1] = node_t[first + a]
        for r in range(terms):
            row = (start + r) % ring
            for i in range(width):
                coef[r, i] = table[row, r, i]
        return terms, first


    @leaf
    def dense_value(z, coef, terms, t, out, width=dim):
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
            nx = np.empty((cap, dim))
            nf = np.empty((cap, dim))
            nt[:n] = node_t[:n]
            nx[:n] = node_x[:n]
            nf[:n] = node_f[:n]
            node_t, node_x, node_f = nt, nx, nf
        node_t[n] = t
        for i in range(dim):
            node_x[n, i] = x[i]
            node_f[n, i] = f[i]
        return node_t, node_x, node_f


    @leaf
    def rk_step(t, y, f, h, A, B, C, K, y_new, ytmp, args):
        """One DOP853 step of size h (scipy's ``rk_step``): y_new, and K[12] = f(y_new)."""
        n = dim
        for i in range(n):
            K[0, i] = f[i]
        # Each component's sum over the stages runs in the stages' order (so every value is the
        # plain loop's, bitwise), but with the components innermost: independent sums that the
        # compiler vectorises, instead of one chain of dependent additions per component.
        # A zero coefficient's term is skipped (16 of A's 66, 4 of B's 12): adding its product, +-0,
        # leaves a sum that starts at +0.0 unchanged bitwise (such a sum is never -0.0), so only a
        # stage that is not finite could tell (D370).
        for s in range(1, N_STAGES):
            for i in range(n):
                ytmp[i] = 0.0
            for j in range(s):
                a = A[s, j]
                if a != 0.0:
                    for i in range(n):
                        ytmp[i] += K[j, i] * a
            for i in range(n):
                ytmp[i] = y[i] + ytmp[i] * h
            rhs(t + C[s] * h, ytmp, args, K[s])
        for i in range(n):
            y_new[i] = 0.0
        for j in range(N_STAGES):
            b = B[j]
            if b != 0.0:
                for i in range(n):
                    y_new[i] += K[j, i] * b
        for i in range(n):
            y_new[i] = y[i] + h * y_new[i]
        rhs(t + h, y_new, args, K[N_STAGES])

    @leaf
    def initial_step(t0, y0, f0, t_bound, rtol, atol, args, ytmp, ftmp):
        """scipy's ``select_initial_step`` for an error estimator of order 7."""
        n = dim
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
        rhs(t0 + h0, ytmp, args, ftmp)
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

    @leaf
    def advance(t, y, f, t_bound, h_abs, rtol, atol, A, B, C, E3, E5, K, y_new, ytmp, args):
        """One accepted step from (t, y) under scipy's step-size control, starting with the size
        h_abs: y_new at t_new, its derivative in K[N_STAGES].

        Every test that lets the integration go on is written so that NaN fails it: a step size or
        error estimate that is not a number fails the step instead of trying again forever (a NaN
        step never falls below min_step).

        Returns (status, t_new, h, h_abs, evaluations): ``STEP_ACCEPTED`` (h the step taken, h_abs
        the size to try next), ``STEP_FAILED`` or ``STEP_BOUND`` (t is t_bound already).
        """
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
        rejected = 0
        h = 0.0
        t_new = t
        nfev = 0
        while True:
            if not (h_abs >= min_step and rejected < MAX_REJECTED):
                return STEP_FAILED, t_new, h, h_abs, nfev
            if not (t < t_bound):  # the time budget, inside the retries too
                return STEP_BOUND, t_new, h, h_abs, nfev
            t_new = t + h_abs
            if t_new > t_bound:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            rk_step(t, y, f, h, A, B, C, K, y_new, ytmp, args)
            nfev += N_STAGES
            err = error_norm(K, h, y, y_new, rtol, atol, E3, E5)
            if not (err >= 0.0 and err < math.inf):
                # an estimate that is not a number: the right-hand side broke down within the try
                return STEP_FAILED, t_new, h, h_abs, nfev
            if err < 1.0:
                if err == 0.0:
                    factor = MAX_FACTOR
                else:
                    factor = min(MAX_FACTOR, SAFETY * err ** ERROR_EXPONENT)
                if rejected > 0:
                    factor = min(1.0, factor)
                h_abs *= factor
                return STEP_ACCEPTED, t_new, h, h_abs, nfev
            shrink = SAFETY * err ** ERROR_EXPONENT
            h_abs *= shrink if shrink > MIN_FACTOR else MIN_FACTOR
            rejected += 1

    @leaf
    def interpolated_event(k, phase, t, y, f, t_new, y_new, f_new, tau, args, xs, fs, g):
        """Event k at t + tau on the quintic Hermite of the step [t, t_new] (and the right-hand
        side there when the event reads it)."""
        hermite(t, y, f, t_new, y_new, f_new, t + tau, xs)
        if event_uses_derivative(k):
            rhs(t + tau, xs, args, fs)
        else:
            for i in range(dim):
                fs[i] = 0.0
        return event(k, phase, t + tau, xs, fs, args, g)

    @leaf
    def bracket_root(k, phase, t, y, f, t_new, y_new, f_new, a, b, g_lo, g_hi, args, xs, fs, g):
        """Root in [a, b] (offsets from t, g_lo and g_hi the event's values there, of opposite signs)
        of event k along the Hermite interpolant of the step [t, t_new] (Illinois false position).

        Returns (tau, slope): the root's offset from t and dg/dt there (a secant of the last bracket).
        """
        h = b - a
        fa, fb = g_lo, g_hi
        side = 0
        tau = 0.5 * h
        for _ in range(60):
            if fb == fa:
                tau = 0.5 * (a + b)
            else:
                tau = (a * fb - b * fa) / (fb - fa)
            if not (a < tau < b):
                tau = 0.5 * (a + b)
            ft = interpolated_event(k, phase, t, y, f, t_new, y_new, f_new, tau, args, xs, fs, g)
            if ft == 0.0:
                a = b = tau
                break
            if (ft > 0.0) == (fb > 0.0):
                b, fb = tau, ft
                if side == -1:
                    fa *= 0.5
                side = -1
            else:
                a, fa = tau, ft
                if side == 1:
                    fb *= 0.5
                side = 1
            if b - a <= 1e-10 * h:
                break
        slope = (fb - fa) / (b - a) if b > a else (g_hi - g_lo) / h
        return tau, slope

    @leaf
    def first_crossing(phase, t, y, f, t_new, y_new, f_new, g_old, g_new, directions, args, xs, fs, g):
        """scipy's ``find_active_events`` over the step [t, t_new] (event k's values ``g_old[k]``
        and ``g_new[k]`` at its ends, crossing in its direction: +1 upward only, -1 downward only),
        then the earliest root along the interpolant (``bracket_root``).

        Returns (k, tau, slope): the event (-1: none), its root's offset from t and dg/dt there.
        """
        first = -1
        first_tau = math.inf
        first_slope = 0.0
        for k in range(len(directions)):
            up = g_old[k] <= 0.0 and g_new[k] >= 0.0
            down = g_old[k] >= 0.0 and g_new[k] <= 0.0
            direction = directions[k]
            if (up and direction > 0.0) or (down and direction < 0.0):
                tau, slope = bracket_root(k, phase, t, y, f, t_new, y_new, f_new, 0.0, t_new - t, g_old[k],
                                          g_new[k], args, xs, fs, g)
                if tau < first_tau:
                    first, first_tau, first_slope = k, tau, slope
        return first, first_tau, first_slope

    @leaf
    def refine_event(k, phase, t, y, f, h, g_lo, g_hi, tau0, slope, rtol, A, B, C, K, y_e, ytmp, f_e,
                     args, g):
        """The event time to full accuracy: redo the step from (t, y) with size tau, secant on tau.

        ``g(tau) = g_k(RK(y, tau))`` is a smooth function of the step size, with g(0) = g_lo and
        g(h) = g_hi of opposite signs; iterate until |g| <= ``event_tolerance(rtol)`` of the
        bracket's scale (1e-12 at rtol <= 1e-8). So the state at the event is a genuine step of the
        integrator, not a value of the interpolant. Leaves it in y_e and its derivative in f_e.
        Returns (tau, evaluations).
        """
        gtol = event_tolerance(rtol) * max(abs(g_lo), abs(g_hi))
        lo, hi = 0.0, h
        g_lo_b, g_hi_b = g_lo, g_hi
        tau = tau0
        if not (lo < tau < hi):
            tau = 0.5 * (lo + hi)
        prev_tau = math.nan
        prev_g = math.nan
        nfev = 0
        for it in range(16):
            rk_step(t, y, f, tau, A, B, C, K, y_e, ytmp, args)
            nfev += N_STAGES
            for i in range(dim):
                f_e[i] = K[N_STAGES, i]
            gt = event(k, phase, t + tau, y_e, f_e, args, g)
            if abs(gt) <= gtol:
                break
            if (gt > 0.0) == (g_hi_b > 0.0):
                hi, g_hi_b = tau, gt
            else:
                lo, g_lo_b = tau, gt
            if it == 0 or prev_g == gt:
                new = tau - gt / slope if slope != 0.0 else 0.5 * (lo + hi)
            else:
                new = tau - gt * (tau - prev_tau) / (gt - prev_g)
            if not (lo < new < hi):
                new = (lo * g_hi_b - hi * g_lo_b) / (g_hi_b - g_lo_b)
                if not (lo < new < hi):
                    new = 0.5 * (lo + hi)
            if abs(new - tau) <= 4e-16 * (abs(t) + abs(tau)):
                break
            prev_tau, prev_g = tau, gt
            tau = new
        return tau, nfev

    @kernel
    def integrate(y0, t0, t_bound, phase, directions, rtol, atol, A, B, C, E3, E5, args):
        """Integrate from y0 at t0 to the first event (``directions``: one per event function) or
        t_bound; every accepted step is a node (t, y, f) for the dense output, the event's state,
        refined to full accuracy, the last.

        Returns (status, event, n, node_t, node_y, node_f, nfev): ``STEP_EVENT`` (``event``: which),
        ``STEP_BOUND`` or ``STEP_FAILED``; the first n nodes are valid.
        """
        n_events = len(directions)
        K = np.empty((N_STAGES + 1, dim))
        y = y0.copy()
        f = np.empty(dim)
        y_new = np.empty(dim)
        f_new = np.empty(dim)
        ytmp = np.empty(dim)
        ftmp = np.empty(dim)
        y_e = np.empty(dim)
        f_e = np.empty(dim)
        g_old = np.empty(n_events)
        g_new = np.empty(n_events)
        g = np.empty(n_events)
        node_t = np.empty(64)
        node_y = np.empty((64, dim))
        node_f = np.empty((64, dim))
        t = t0
        rhs(t, y, args, f)
        nfev = 1
        node_t, node_y, node_f = store_node(0, node_t, node_y, node_f, t, y, f)
        n = 1
        h_abs = initial_step(t, y, f, t_bound, rtol, atol, args, ytmp, ftmp)
        nfev += 1
        for k in range(n_events):
            g_old[k] = event(k, phase, t, y, f, args, g)
        while True:
            status, t_new, h, h_abs, evals = advance(t, y, f, t_bound, h_abs, rtol, atol, A, B, C, E3, E5, K,
                                                     y_new, ytmp, args)
            nfev += evals
            if status != STEP_ACCEPTED:
                return status, -1, n, node_t, node_y, node_f, nfev
            for i in range(dim):
                f_new[i] = K[N_STAGES, i]
            for k in range(n_events):
                g_new[k] = event(k, phase, t_new, y_new, f_new, args, g)
            first, tau, slope = first_crossing(phase, t, y, f, t_new, y_new, f_new, g_old, g_new, directions, args,
                                               ytmp, ftmp, g)
            if first >= 0:
                tau, evals = refine_event(first, phase, t, y, f, h, g_old[first], g_new[first], tau, slope, rtol,
                                          A, B, C, K, y_e, ytmp, f_e, args, g)
                nfev += evals
                if t + tau == node_t[n - 1]:
                    n -= 1  # an event at the step's start instant replaces that node
                node_t, node_y, node_f = store_node(n, node_t, node_y, node_f, t + tau, y_e, f_e)
                return STEP_EVENT, first, n + 1, node_t, node_y, node_f, nfev
            node_t, node_y, node_f = store_node(n, node_t, node_y, node_f, t_new, y_new, f_new)
            n += 1
            t = t_new
            for i in range(dim):
                y[i] = y_new[i]
                f[i] = f_new[i]
            for k in range(n_events):
                g_old[k] = g_new[k]
            if t == t_bound:
                return STEP_BOUND, -1, n, node_t, node_y, node_f, nfev

    return SimpleNamespace(
        error_norm=error_norm, hermite=hermite, hermite_accelerations=hermite_accelerations,
        dense_coefficients=dense_coefficients, dense_rolling=dense_rolling, dense_value=dense_value,
        store_node=store_node,
        rk_step=rk_step, initial_step=initial_step, advance=advance, interpolated_event=interpolated_event,
        bracket_root=bracket_root, first_crossing=first_crossing, refine_event=refine_event, integrate=integrate)
