"""One single-support phase of the biped (``integrate_step``): DOP853 steps of the closed loop,
its events located on the dense output and refined to full accuracy, as compiled kernels."""

import math

import numpy as np

from .biped import (
    closed_loop_event,
    closed_loop_rhs,
    com_jerk_bounds,
    contact_margins,
    event_uses_derivative,
    event_values,
    new_work,
)
from .dop853 import N_STAGES, STEP_BOUND, STEP_FAILED, integrator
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
    S_GRAVITY,
    S_LANDING,
    S_MASS,
    S_RTOL,
    S_TORQUE_FREE,
    S_TRIP_CHECK,
    W_FOOT,
)
from .model import swing_foot_at
from .jit import kernel, leaf


#: Interior instants of each accepted step at which the contact inequalities are sampled on the
#: step's interpolant (``contact_dips``), besides its two ends.
N_DIP = 4


@leaf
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


#: ``contact_dips_possible``'s allowance for round-off, relative to the forces' scale: the samples
#: and the bound are each computed to ~1e-15 of it.
DIP_BOUND_SLACK = 1e-8


@leaf
def contact_dips_possible(lift, slip, t, y, f, t_new, y_new, f_new, g_old, g_new, p, settings):
    """Which of the contact inequalities asked (``lift``, ``slip``: as ``contact_dips``) may dip
    below zero on the step's interpolant: (lift, slip), False where a bound proves they cannot.

    Along the step each inequality changes by at most its Lipschitz constant times the time from
    either end: M |y_G'''| for R_y, M (|mu| |y_G'''| + |x_G'''|) for mu R_y - |R_x|
    (``com_jerk_bounds``). So its lowest value on [t, t_new] is at least
    (g_old + g_new - constant (t_new - t)) / 2; where that is above zero by more than round-off,
    every sample ``contact_dips`` would take, and the vertex it would refine, is above zero too and
    it would report no dip: skipping it changes nothing, bitwise. A bound that is not a number
    (a zero-length step) proves nothing."""
    h = t_new - t
    bx, by = com_jerk_bounds(y, f, y_new, f_new, h, p)
    mass = settings[S_MASS]
    scale = mass * (abs(settings[S_GRAVITY]) + (bx + by) * h)
    if lift:
        lo, hi = g_old[EV_LIFT_OFF], g_new[EV_LIFT_OFF]
        low = 0.5 * (lo + hi - mass * by * h)
        if low > DIP_BOUND_SLACK * (abs(lo) + abs(hi) + scale):
            lift = False
    if slip:
        lo, hi = g_old[EV_SLIP], g_new[EV_SLIP]
        low = 0.5 * (lo + hi - mass * (abs(settings[S_FRICTION]) * by + bx) * h)
        if low > DIP_BOUND_SLACK * (abs(lo) + abs(hi) + abs(settings[S_FRICTION]) * scale + scale):
            slip = False
    return lift, slip


#: An event closer than this share of the previous accepted step after that step's end replaces
#: the end's node (``integrate_step``): two nodes 3e-6 steps apart made the degree-11 Hermite through
#: them swing by metres between its nodes (D227).
NEAR_NODE = 1e-3


#: The DOP853 kernels of the biped's closed loop (``dop853.integrator``, states of 10): the stepping,
#: the event location and the dense output of ``integrate_step`` and ``run``.
_DOP853 = integrator(closed_loop_rhs, closed_loop_event, event_uses_derivative, 10)
hermite_accelerations = _DOP853.hermite_accelerations
dense_rolling = _DOP853.dense_rolling
dense_value = _DOP853.dense_value
store_node = _DOP853.store_node
initial_step = _DOP853.initial_step
advance = _DOP853.advance
interpolated_event = _DOP853.interpolated_event
bracket_root = _DOP853.bracket_root
first_crossing = _DOP853.first_crossing
refine_event = _DOP853.refine_event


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
    work = new_work()
    args = (p, coeffs, kp, kd, torque_free, settings, work)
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
    # instead of trying again forever (``advance``).
    finite = math.isfinite(t0) and math.isfinite(t_bound)
    for i in range(10):
        finite = finite and math.isfinite(x0[i])
    if not finite:
        return OUTCOME_INTEGRATION_FAILED, n, node_t, node_x, node_f, guard_node, 0
    closed_loop_rhs(t, y, args, f)
    nfev = 1
    for i in range(10):
        node_f[0, i] = f[i]
        finite = finite and math.isfinite(f[i])
    if not finite:
        return OUTCOME_INTEGRATION_FAILED, n, node_t, node_x, node_f, guard_node, nfev
    h_abs = initial_step(t, y, f, t_bound, rtol, atol, args, ytmp, ftmp)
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
        status, t_new, h, h_abs, evals = advance(t, y, f, t_bound, h_abs, rtol, atol, A, B, C, E3, E5, K, y_new,
                                                 ytmp, args)
        nfev += evals
        if status == STEP_FAILED:
            return OUTCOME_INTEGRATION_FAILED, n, node_t, node_x, node_f, guard_node, nfev
        if status == STEP_BOUND:  # the step-time budget
            return OUTCOME_NO_TOUCHDOWN, n, node_t, node_x, node_f, guard_node, nfev
        for i in range(10):
            f_new[i] = K[N_STAGES, i]
        event_values(phase, y_new, f_new, p, settings, work, g_new)
        # first_crossing's own test of the ends first, inline: most steps cross nothing, and the
        # call (its arrays passed) cost more than the test
        crossed = False
        for k in range(N_EVENTS):
            up = g_old[k] <= 0.0 and g_new[k] >= 0.0
            down = g_old[k] >= 0.0 and g_new[k] <= 0.0
            crossed = crossed or (up and EVENT_DIRECTIONS[k] > 0.0) or (down and EVENT_DIRECTIONS[k] < 0.0)
        first, first_tau, first_slope = -1, math.inf, 0.0
        if crossed:
            first, first_tau, first_slope = first_crossing(phase, t, y, f, t_new, y_new, f_new, g_old, g_new,
                                                           EVENT_DIRECTIONS, args, ytmp, ftmp, g)
        first_end = h          # the bracket of the event's root: [0, first_end] from t
        first_g_end = g_new[first] if first >= 0 else 0.0
        # the contact inequalities between the ends: a dip below zero within the step (a
        # crossing at the ends is found above); both sampled at once, each then as on its own
        slip_checked = math.isfinite(settings[S_FRICTION])
        lift_open = g_old[EV_LIFT_OFF] > 0.0 and g_new[EV_LIFT_OFF] > 0.0
        slip_open = slip_checked and g_old[EV_SLIP] > 0.0 and g_new[EV_SLIP] > 0.0
        if lift_open or slip_open:  # a cheap bound first: most steps cannot dip
            lift_open, slip_open = contact_dips_possible(lift_open, slip_open, t, y, f, t_new, y_new, f_new,
                                                         g_old, g_new, p, settings)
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
                fa = interpolated_event(k, phase, t, y, f, t_new, y_new, f_new, a, args, ytmp, ftmp, g)
            fb = interpolated_event(k, phase, t, y, f, t_new, y_new, f_new, b, args, ytmp, ftmp, g)
            if not (fa > 0.0):  # the closed loop's value is below zero already at a
                a, b, fa, fb = 0.0, a, g_old[k], fa
            elif not (fb <= 0.0):
                continue  # a dip of the interpolant's q'' only, not of the closed loop's
            tau, slope = bracket_root(k, phase, t, y, f, t_new, y_new, f_new, a, b, fa, fb, args, ytmp, ftmp, g)
            if tau < first_tau:
                first, first_tau, first_slope, first_end, first_g_end = k, tau, slope, b, fb
        if first >= 0:
            tau, evals = refine_event(first, phase, t, y, f, first_end, g_old[first], first_g_end,
                                      first_tau, first_slope, rtol, A, B, C, K, y_e, ytmp, f_e, args, g)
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
