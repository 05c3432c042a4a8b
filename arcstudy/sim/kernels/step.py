"""One single-support phase of the biped (``integrate_step``): DOP853 steps of the closed loop,
its events located on the dense output and refined to full accuracy, as compiled kernels."""

import math

import numpy as np

from .biped import accelerations, contact_margins, event_value, event_values
from .dop853 import (
    ERROR_EXPONENT,
    MAX_FACTOR,
    MAX_REJECTED,
    MIN_FACTOR,
    N_STAGES,
    SAFETY,
    error_norm,
    hermite,
    hermite_accelerations,
    initial_step,
    rk_step,
    store_node,
)
from .layout import (
    EVENT_DIRECTIONS,
    EVENT_OUTCOMES,
    EV_LIFT_OFF,
    EV_SLIP,
    EV_TOUCHDOWN,
    N_EVENTS,
    OUTCOME_INTEGRATION_FAILED,
    OUTCOME_NO_TOUCHDOWN,
    OUTCOME_TRIP,
    START_CHECKS,
    S_ATOL,
    S_FRICTION,
    S_LANDING,
    S_RTOL,
    S_TORQUE_FREE,
    S_TRIP_CHECK,
    W_FOOT,
    W_SIZE,
)
from .model import swing_foot_at
from .jit import kernel


#: Interior instants of each accepted step at which the contact inequalities are sampled on the
#: step's interpolant (``contact_dips``), besides its two ends.
N_DIP = 4


@kernel
def contact_dips(lift, slip, t, y, f, t_new, y_new, f_new, g_old, g_new, p, settings, work, xs, fs, vals,
                 dips):
    """For each contact inequality asked (``lift``: EV_LIFT_OFF, ``slip``: EV_SLIP), positive at
    both ends of the step [t, t_new] (``g_old``, ``g_new``: the events' values there), the earliest
    bracket in which it goes below zero on the step's interpolant: a dip between two accepted
    steps, which a sign change at the steps' ends misses.

    Each inequality is sampled at N_DIP interior instants (the state and q'' from the quintic
    Hermite, ``hermite_accelerations``); the first sample at or below zero closes its bracket.
    Otherwise its lowest interior sample, where it is a local minimum, is refined by the parabola
    through it and its neighbours, and the vertex closes the bracket if it is at or below zero.
    Both inequalities come from one ground reaction per instant (``contact_margins``), so asking
    for both costs one sampling, not two; each one's bracket is the one it has alone.
    ``vals`` is scratch (2, N_DIP + 2).

    Fills ``dips`` (4): [a, b] for lift-off, then for slip, offsets from t [s] of a bracket with
    the inequality positive at a and at or below zero at b on the interpolant; (-1, -1) where
    there is no dip or the inequality was not asked.
    """
    h = t_new - t
    step = h / (N_DIP + 1)
    for i in range(4):
        dips[i] = -1.0
    # per inequality c (0 lift-off, 1 slip): 0 not asked or done, 1 still sampling
    open0 = 1 if lift else 0
    open1 = 1 if slip else 0
    vals[0, 0] = g_old[EV_LIFT_OFF]
    vals[0, N_DIP + 1] = g_new[EV_LIFT_OFF]
    vals[1, 0] = g_old[EV_SLIP]
    vals[1, N_DIP + 1] = g_new[EV_SLIP]
    low0 = 0
    low1 = 0
    for j in range(1, N_DIP + 1):
        if open0 == 0 and open1 == 0:
            return
        hermite_accelerations(t, y, f, t_new, y_new, f_new, t + j * step, xs, fs)
        m_lift, m_slip = contact_margins(xs, fs, p, settings, work)
        if open0 == 1:
            if not (m_lift > 0.0):
                dips[0] = (j - 1) * step
                dips[1] = j * step
                open0 = 0
            else:
                vals[0, j] = m_lift
                if low0 == 0 or m_lift < vals[0, low0]:
                    low0 = j
        if open1 == 1:
            if not (m_slip > 0.0):
                dips[2] = (j - 1) * step
                dips[3] = j * step
                open1 = 0
            else:
                vals[1, j] = m_slip
                if low1 == 0 or m_slip < vals[1, low1]:
                    low1 = j
    for c in range(2):
        if (open0 if c == 0 else open1) == 0:
            continue
        j_low = low0 if c == 0 else low1
        before, low, after = vals[c, j_low - 1], vals[c, j_low], vals[c, j_low + 1]
        curvature = before - 2.0 * low + after
        if not (low <= before and low <= after and curvature > 0.0):
            continue
        shift = 0.5 * (before - after) / curvature  # the vertex, in samples from j_low (|shift| <= 1/2)
        at = (j_low + shift) * step
        hermite_accelerations(t, y, f, t_new, y_new, f_new, t + at, xs, fs)
        margins = contact_margins(xs, fs, p, settings, work)
        v = margins[0] if c == 0 else margins[1]
        if not (v > 0.0):
            dips[2 * c] = (j_low - 1) * step
            dips[2 * c + 1] = at


#: An event closer than this share of the previous accepted step after that step's end replaces
#: the end's node (``integrate_step``): two nodes 3e-6 steps apart made the degree-11 Hermite through
#: them swing by metres between its nodes (D227).
NEAR_NODE = 1e-3


@kernel
def _interp_event(k, phase, t, y, f, t_new, y_new, f_new, tau, p, coeffs, kp, kd, settings, work,
                  xs, fs, g):
    hermite(t, y, f, t_new, y_new, f_new, t + tau, xs)
    if k == EV_LIFT_OFF or k == EV_SLIP:
        accelerations(xs, p, coeffs, kp, kd, settings[S_TORQUE_FREE] != 0.0, work, fs)
    else:
        for i in range(10):
            fs[i] = 0.0
    return event_value(k, phase, xs, fs, p, settings, work, g)


@kernel
def interpolant_root(k, phase, t, y, f, t_new, y_new, f_new, g_lo, g_hi, p, coeffs, kp, kd,
                     settings, work, xs, fs, g):
    """Root in [0, h] of event k along the Hermite interpolant (Illinois false position).

    Returns (tau, slope): the root's offset from t and dg/dt there (a secant of the last bracket).
    """
    return bracket_root(k, phase, t, y, f, t_new, y_new, f_new, 0.0, t_new - t, g_lo, g_hi, p, coeffs,
                        kp, kd, settings, work, xs, fs, g)


@kernel
def bracket_root(k, phase, t, y, f, t_new, y_new, f_new, a, b, g_lo, g_hi, p, coeffs, kp, kd,
                 settings, work, xs, fs, g):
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
        ft = _interp_event(k, phase, t, y, f, t_new, y_new, f_new, tau, p, coeffs, kp, kd,
                           settings, work, xs, fs, g)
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


#: How close to zero ``refine_event`` takes an event function, relative to its bracket's scale:
#: EVENT_TOLERANCE, or EVENT_PER_RTOL x rtol at an integration tolerance looser than
#: EVENT_TIGHT_RTOL (the Monte Carlo's, docs/decisions/D231). At rtol <= 1e-8 (every paper config)
#: it is 1e-12 exactly, as it always was.
EVENT_TOLERANCE = 1e-12
EVENT_PER_RTOL = 1e-2
EVENT_TIGHT_RTOL = 1e-8


@kernel
def event_tolerance(rtol):
    """``refine_event``'s stopping tolerance on |g| relative to its bracket's scale, at rtol."""
    if rtol <= EVENT_TIGHT_RTOL:
        return EVENT_TOLERANCE
    return max(EVENT_TOLERANCE, EVENT_PER_RTOL * rtol)


@kernel
def refine_event(k, phase, t, y, f, h, g_lo, g_hi, tau0, slope, A, B, C, K, y_e, ytmp, f_e,
                 p, coeffs, kp, kd, settings, work, g):
    """The event time to full accuracy: redo the step from (t, y) with size tau, secant on tau.

    ``g(tau) = g_k(RK(y, tau))`` is a smooth function of the step size, with g(0) = g_lo and
    g(h) = g_hi of opposite signs; iterate until |g| <= ``event_tolerance(rtol)`` of the bracket's
    scale (1e-12 at rtol <= 1e-8). Leaves the state at the event in y_e and its derivative in f_e.
    Returns (tau, evaluations).
    """
    torque_free = settings[S_TORQUE_FREE] != 0.0
    gtol = event_tolerance(settings[S_RTOL]) * max(abs(g_lo), abs(g_hi))
    lo, hi = 0.0, h
    g_lo_b, g_hi_b = g_lo, g_hi
    tau = tau0
    if not (lo < tau < hi):
        tau = 0.5 * (lo + hi)
    prev_tau = math.nan
    prev_g = math.nan
    nfev = 0
    for it in range(16):
        rk_step(t, y, f, tau, A, B, C, K, y_e, ytmp, p, coeffs, kp, kd, torque_free, work)
        nfev += N_STAGES
        for i in range(10):
            f_e[i] = K[N_STAGES, i]
        gt = event_value(k, phase, y_e, f_e, p, settings, work, g)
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
def integrate_step(x0, t0, t_bound, p, coeffs, kp, kd, settings, A, B, C, E3, E5):
    """Integrate one single-support phase from x0 at t0 until an event or t_bound.

    Two phases, as ``Simulator.step``: until th3 passes the guard angle (no touchdown test), then
    until the swing foot comes down to the ground. Every accepted step is a node (t, x, f) for
    dense sampling; an event's time is found to full accuracy (``refine_event``) and its state is
    the last node.

    Returns
    -------
    outcome : int
        Its code in ``sim.outcomes.OUTCOMES`` (``OUTCOME_*``): the outcome of the event that ended
        the step, ``OUTCOME_TRIP`` (at the guard the swing foot was below the landing level),
        ``OUTCOME_NO_TOUCHDOWN`` (t_bound reached) or ``OUTCOME_INTEGRATION_FAILED``.
    n : int
        Number of nodes.
    node_t, node_x, node_f : arrays
        Nodes (only the first n rows are valid).
    guard_node : int
        Index of the node where the touchdown phase starts (-1 if it never did).
    nfev : int
        Closed-loop evaluations of the integration.
    """
    torque_free = settings[S_TORQUE_FREE] != 0.0
    rtol = settings[S_RTOL]
    atol = settings[S_ATOL]
    work = np.empty(W_SIZE)
    K = np.empty((N_STAGES + 1, 10))
    y = np.empty(10)
    f = np.empty(10)
    y_new = np.empty(10)
    f_new = np.empty(10)
    ytmp = np.empty(10)
    ftmp = np.empty(10)
    y_e = np.empty(10)
    f_e = np.empty(10)
    g_old = np.empty(N_EVENTS)
    g_new = np.empty(N_EVENTS)
    g = np.empty(N_EVENTS)
    dip_vals = np.empty((2, N_DIP + 2))
    dips = np.empty(4)
    cap = 256
    node_t = np.empty(cap)
    node_x = np.empty((cap, 10))
    node_f = np.empty((cap, 10))

    for i in range(10):
        y[i] = x0[i]
    t = t0
    n = 0
    node_t, node_x, node_f = store_node(n, node_t, node_x, node_f, t, y, y)
    n += 1
    guard_node = -1
    # Every test below that lets the integration go on is written so that NaN fails it: a state,
    # step size or error estimate that is not a number ends the step as OUTCOME_INTEGRATION_FAILED
    # instead of trying again forever (a NaN step never falls below min_step).
    finite = math.isfinite(t0) and math.isfinite(t_bound)
    for i in range(10):
        finite = finite and math.isfinite(x0[i])
    if not finite:
        return OUTCOME_INTEGRATION_FAILED, n, node_t, node_x, node_f, guard_node, 0
    accelerations(y, p, coeffs, kp, kd, torque_free, work, f)
    nfev = 1
    for i in range(10):
        node_f[0, i] = f[i]
        finite = finite and math.isfinite(f[i])
    if not finite:
        return OUTCOME_INTEGRATION_FAILED, n, node_t, node_x, node_f, guard_node, nfev
    h_abs = initial_step(t, y, f, t_bound, rtol, atol, p, coeffs, kp, kd, torque_free, work, ytmp, ftmp)
    nfev += 1
    if not (h_abs >= 0.0 and h_abs < math.inf):
        return OUTCOME_INTEGRATION_FAILED, n, node_t, node_x, node_f, guard_node, nfev
    phase = 0
    event_values(phase, y, f, p, settings, work, g_old)
    # the step must start inside its admissible set (D330): a limit that already fails at t0 (a
    # normal force below zero just after the impact) never crosses zero, so it ends the step here
    for k in START_CHECKS:
        if EVENT_DIRECTIONS[k] * g_old[k] > 0.0:
            return EVENT_OUTCOMES[k], n, node_t, node_x, node_f, guard_node, nfev
    while True:
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
        accepted = False
        rejected = 0
        h = 0.0
        t_new = t
        while not accepted:
            if not (h_abs >= min_step and rejected < MAX_REJECTED):
                return OUTCOME_INTEGRATION_FAILED, n, node_t, node_x, node_f, guard_node, nfev
            if not (t < t_bound):  # the step-time budget, inside the retries too
                return OUTCOME_NO_TOUCHDOWN, n, node_t, node_x, node_f, guard_node, nfev
            t_new = t + h_abs
            if t_new > t_bound:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            rk_step(t, y, f, h, A, B, C, K, y_new, ytmp, p, coeffs, kp, kd, torque_free, work)
            nfev += N_STAGES
            err = error_norm(K, h, y, y_new, rtol, atol, E3, E5)
            if not (err >= 0.0 and err < math.inf):
                # an estimate that is not a number: the closed loop broke down within the try
                return OUTCOME_INTEGRATION_FAILED, n, node_t, node_x, node_f, guard_node, nfev
            if err < 1.0:
                if err == 0.0:
                    factor = MAX_FACTOR
                else:
                    factor = min(MAX_FACTOR, SAFETY * err ** ERROR_EXPONENT)
                if rejected > 0:
                    factor = min(1.0, factor)
                h_abs *= factor
                accepted = True
            else:
                shrink = SAFETY * err ** ERROR_EXPONENT
                h_abs *= shrink if shrink > MIN_FACTOR else MIN_FACTOR
                rejected += 1
        for i in range(10):
            f_new[i] = K[N_STAGES, i]
        event_values(phase, y_new, f_new, p, settings, work, g_new)
        # scipy's find_active_events, then the earliest root along the interpolant
        first = -1
        first_tau = math.inf
        first_slope = 0.0
        first_end = h          # the bracket of the event's root: [0, first_end] from t
        first_g_end = 0.0
        for k in range(N_EVENTS):
            up = g_old[k] <= 0.0 and g_new[k] >= 0.0
            down = g_old[k] >= 0.0 and g_new[k] <= 0.0
            direction = EVENT_DIRECTIONS[k]
            if (up and direction > 0.0) or (down and direction < 0.0):
                tau, slope = interpolant_root(k, phase, t, y, f, t_new, y_new, f_new, g_old[k],
                                              g_new[k], p, coeffs, kp, kd, settings, work, ytmp,
                                              ftmp, g)
                if tau < first_tau:
                    first, first_tau, first_slope, first_end, first_g_end = k, tau, slope, h, g_new[k]
        # the contact inequalities between the ends: a dip below zero within the step (a
        # crossing at the ends is found above); both sampled at once, each then as on its own
        slip_checked = math.isfinite(settings[S_FRICTION])
        lift_open = g_old[EV_LIFT_OFF] > 0.0 and g_new[EV_LIFT_OFF] > 0.0
        slip_open = slip_checked and g_old[EV_SLIP] > 0.0 and g_new[EV_SLIP] > 0.0
        if lift_open or slip_open:
            contact_dips(lift_open, slip_open, t, y, f, t_new, y_new, f_new, g_old, g_new, p, settings,
                         work, ytmp, ftmp, dip_vals, dips)
        for k in range(EV_LIFT_OFF, EV_SLIP + 1):
            if not (lift_open if k == EV_LIFT_OFF else slip_open):
                continue
            a, b = dips[2 * (k - EV_LIFT_OFF)], dips[2 * (k - EV_LIFT_OFF) + 1]
            if not (b > 0.0 and b < first_tau):
                continue
            fa = g_old[k]
            if a > 0.0:
                fa = _interp_event(k, phase, t, y, f, t_new, y_new, f_new, a, p, coeffs, kp, kd,
                                   settings, work, ytmp, ftmp, g)
            fb = _interp_event(k, phase, t, y, f, t_new, y_new, f_new, b, p, coeffs, kp, kd,
                               settings, work, ytmp, ftmp, g)
            if not (fa > 0.0):  # the closed loop's value is below zero already at a
                a, b, fa, fb = 0.0, a, g_old[k], fa
            elif not (fb <= 0.0):
                continue  # a dip of the interpolant's q'' only, not of the closed loop's
            tau, slope = bracket_root(k, phase, t, y, f, t_new, y_new, f_new, a, b, fa, fb, p, coeffs,
                                      kp, kd, settings, work, ytmp, ftmp, g)
            if tau < first_tau:
                first, first_tau, first_slope, first_end, first_g_end = k, tau, slope, b, fb
        if first >= 0:
            tau, evals = refine_event(first, phase, t, y, f, first_end, g_old[first], first_g_end,
                                      first_tau, first_slope, A, B, C, K, y_e, ytmp, f_e, p,
                                      coeffs, kp, kd, settings, work, g)
            nfev += evals
            if t + tau == node_t[n - 1] or (n >= 2 and n - 1 != guard_node
                                            and tau <= NEAR_NODE * (node_t[n - 1] - node_t[n - 2])):
                # an event at the step's start instant, or so close after it that the two nodes would
                # make the dense interpolant ill-conditioned (D112, D227), replaces that node
                n -= 1
            node_t, node_x, node_f = store_node(n, node_t, node_x, node_f, t + tau, y_e, f_e)
            n += 1
            if phase == 0 and first == EV_TOUCHDOWN:
                # the guard: switch the touchdown test on and go on from the guard state
                if settings[S_TRIP_CHECK] != 0.0:
                    swing_foot_at(y_e, p, work, W_FOOT)
                    if work[W_FOOT + 1] < settings[S_LANDING]:
                        return OUTCOME_TRIP, n, node_t, node_x, node_f, guard_node, nfev
                phase = 1
                guard_node = n - 1
                t = t + tau
                for i in range(10):
                    y[i] = y_e[i]
                    f[i] = f_e[i]
                event_values(phase, y, f, p, settings, work, g_old)
                continue
            return EVENT_OUTCOMES[first], n, node_t, node_x, node_f, guard_node, nfev
        node_t, node_x, node_f = store_node(n, node_t, node_x, node_f, t_new, y_new, f_new)
        n += 1
        t = t_new
        for i in range(10):
            y[i] = y_new[i]
            f[i] = f_new[i]
        for k in range(N_EVENTS):
            g_old[k] = g_new[k]
        if t == t_bound:
            return OUTCOME_NO_TOUCHDOWN, n, node_t, node_x, node_f, guard_node, nfev
