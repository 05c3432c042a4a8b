"""Many steps without Python (``run_steps``: integration, statistics, impact and the new frame per
step) and the per-step statistics on the dense output, as compiled kernels."""

import math

import numpy as np

from .biped import accelerations, apply_push, cached_trig, closed_loop, momentum_xi, new_work, reaction_from_terms
from .dop853 import DENSE_NODES
from .impact import impact_failure, impact_modes
from .layout import (
    C_LANDING_BEFORE,
    C_STEP,
    C_T,
    C_TREAD_X,
    C_X_ORIGIN,
    C_Y_ORIGIN,
    EDGE_SWING_CROSSING,
    EDGE_TRAILING_CONTACT,
    END_DIG,
    END_IMPACT,
    END_OFF_EDGE,
    END_OUTCOME,
    END_SCUFF,
    I_END,
    I_LANDING_MODE,
    I_OUTCOME,
    I_SIZE,
    I_TRAILING_MODE,
    K_MODE,
    K_NOISE,
    FAILURE_NONE,
    MAX_MODE_PAIRS,
    N_COLUMNS,
    OUTCOME_TOUCHDOWN,
    P_RADIUS,
    R_BELOW,
    R_CLEARANCE,
    R_DTH3_PRE,
    R_DURATION,
    R_EDGE,
    R_LANDING,
    R_MAX_RATIO,
    R_MIN_RY,
    R_SIZE,
    R_TH3_PRE,
    R_TRACKING,
    R_TREAD,
    R_T_START,
    R_XI_PRE,
    R_XI_START,
    R_X_ORIGIN,
    R_Y_ORIGIN,
    S_BEHIND,
    S_EDGE_DISTANCE,
    S_EDGE_MODE,
    S_FRICTION,
    S_GRAVITY,
    S_LANDING,
    S_MASS,
    S_TH3_GUARD,
    S_TORQUE_FREE,
    S_TRIP_CHECK,
    W_COM,
    W_E,
    W_FOOT,
    W_J,
    W_R,
    W_TAU,
    W_TRIG,
)
from .model import com_trig_at, event_terms_trig_at, swing_foot_at
from .step import dense_rolling, dense_value, integrate_step
from .jit import kernel, leaf


@leaf
def dense_walk(node_t, node_x, node_f, n, ti, seg, first, z, coef, table, out, width):
    """The nodes' dense interpolant at ti (its first ``width`` components) into ``out``, for a
    caller that walks forward in time: the segment is found from ``seg`` on, and the window's
    coefficients are updated (``dense_rolling``, ``z``, ``coef``, ``table`` kept between calls)
    only where it moved. Returns (seg, first) to pass back next time; (0, -1) the first time.
    The samplers' one loop: ``sample_step``, ``interpolate`` and ``lowest_swing_height``."""
    moved = first < 0
    while seg < n - 2 and node_t[seg + 1] < ti:
        seg += 1
        moved = True
    if moved:
        _, first = dense_rolling(node_t, node_x, node_f, n, seg, z, coef, table, first, width)
    dense_value(z, coef, 2 * min(DENSE_NODES, n), ti, out, width)
    return seg, first


@kernel
def sample_step(node_t, node_x, node_f, n, t_lo, t_hi, n_grid, stride, step_index, x_origin,
                p, coeffs, kp, kd, settings):
    """Per-step statistics on ``n_grid + 1`` equispaced instants, and trajectory rows.

    States at the instants come from the degree-11 Hermite interpolant of the nodes (``dense_value``).

    The instants and statistics are those of ``Simulator._step_statistics``: the largest output
    error, the smallest R_y, the largest |R_x| / R_y (where R_y > 0), the lowest swing-foot
    height above the ground under it away from both ends of the step, and how long it was below
    that ground (between instants by linear interpolation of the height). Every ``stride``-th
    instant and the last one become a row (``stride`` 0: none).

    Returns
    -------
    stats : (tracking, min_ry, max_ratio, min_height, below_time)
    rows : ndarray (m, 26)
    """
    torque_free = settings[S_TORQUE_FREE] != 0.0
    mass = settings[S_MASS]
    gravity = settings[S_GRAVITY]
    radius = p[P_RADIUS]
    work = new_work()
    xs = np.empty(10)
    fs = np.empty(10)
    n_rows = 0
    if stride > 0:
        for j in range(n_grid + 1):
            if j % stride == 0 or j == n_grid:
                n_rows += 1
    rows = np.empty((n_rows, N_COLUMNS))
    tracking = 0.0
    min_ry = math.inf
    max_ratio = 0.0
    min_height = math.inf
    below = 0.0
    previous = math.nan  # the height over the ground at the last instant inside the step
    z = np.empty(2 * DENSE_NODES)
    coef = np.empty((2 * DENSE_NODES, 10))
    table = np.empty((2 * DENSE_NODES, 2 * DENSE_NODES, 10))  # dense_rolling's divided differences
    seg, first = 0, -1
    step = (t_hi - t_lo) / n_grid
    r = 0
    for j in range(n_grid + 1):
        ti = t_lo + j * step if j < n_grid else t_hi
        seg, first = dense_walk(node_t, node_x, node_f, n, ti, seg, first, z, coef, table, xs, 10)
        is_row = stride > 0 and (j % stride == 0 or j == n_grid)
        if is_row and kp.shape[0] <= K_MODE:  # the torques are only recorded: D and H in full only where a row is written
            closed_loop(xs, p, coeffs, kp, kd, torque_free, work, fs)
        else:
            accelerations(xs, p, coeffs, kp, kd, torque_free, work, fs)
        cached_trig(xs, work)  # the ground reaction's and the swing foot's terms at once, the sines cached
        event_terms_trig_at(xs, p, work, W_J, work, W_TRIG)
        reaction_from_terms(fs, mass, gravity, work)
        rx = work[W_R]
        ry = work[W_R + 1]
        for i in range(4):
            tracking = max(tracking, abs(work[W_E + i]))
        min_ry = min(min_ry, ry)
        if ry > 0.0:
            max_ratio = max(max_ratio, abs(rx) / ry)
        height = work[W_FOOT + 1]
        if 0 < j < n_grid:
            under = settings[S_BEHIND] if xs[4] > 0.0 else settings[S_LANDING]
            over = height - under
            min_height = min(min_height, over)
            if j > 1 and (over < 0.0 or previous < 0.0):
                if over < 0.0 and previous < 0.0:
                    below += step
                elif over < 0.0:
                    below += step * over / (over - previous)
                else:
                    below += step * previous / (previous - over)
            previous = over
        if is_row:
            com_trig_at(xs, p, work, W_COM, work, W_TRIG)
            com = work[W_COM:W_COM + 2]
            row = rows[r]
            row[0] = ti
            row[1] = step_index
            for i in range(10):
                row[2 + i] = xs[i]
            for i in range(4):
                row[12 + i] = work[W_TAU + i]
            row[16] = com[0] + x_origin
            row[17] = com[1]
            row[18] = -radius * xs[4] + x_origin
            row[19] = rx
            row[20] = ry
            row[21] = height
            for i in range(4):
                row[22 + i] = work[W_E + i]
            r += 1
    return (tracking, min_ry, max_ratio, min_height, below), rows


@kernel
def interpolate(node_t, node_x, node_f, n, ts):
    """States at the (sorted) times ts from the nodes, (len(ts), 10)."""
    out = np.empty((ts.shape[0], 10))
    z = np.empty(2 * DENSE_NODES)
    coef = np.empty((2 * DENSE_NODES, 10))
    table = np.empty((2 * DENSE_NODES, 2 * DENSE_NODES, 10))  # dense_rolling's divided differences
    seg, first = 0, -1
    for j in range(ts.shape[0]):
        seg, first = dense_walk(node_t, node_x, node_f, n, ts[j], seg, first, z, coef, table, out[j], 10)
    return out


@kernel
def _append_rows(buf, n_buf, rows):
    """Append rows to a doubling buffer; returns the (possibly new) buffer."""
    need = n_buf + rows.shape[0]
    if need > buf.shape[0]:
        cap = max(2 * buf.shape[0], need)
        grown = np.empty((cap, buf.shape[1]))
        grown[:n_buf] = buf[:n_buf]
        buf = grown
    buf[n_buf:need] = rows
    return buf


@kernel
def run_steps(x0, steps, ground, max_step_time, check_rate, stride, ground_tolerance, th3_guard,
              p, coeffs, kp, kd, settings, A, B, C, E3, E5, disturb, carry):
    """``Simulator.run``'s step loop in one call: for each step its ground levels
    (``sim.ground.ground_levels``: step k lands on ``ground[k]``, 0 past the array), xi at its start,
    ``integrate_step``, ``sample_step`` (on ``max(int(duration check_rate), 20)`` instants, every
    ``stride``-th a trajectory row, 0: none; -1: no statistics, only the scuff test's clearance,
    ``step_clearance``, and no rows), the scuff test, xi before the impact,
    ``impact_coulomb`` with ``settings[S_FRICTION]`` at both feet, and the new frame; until
    ``steps`` steps or the first that ends the run. ``settings``' ground levels are overwritten.

    A drop's edge (``settings[S_EDGE_MODE]``): at th3 = 0 as the levels say, or at an x (the
    stance contact at the impact, or S_EDGE_DISTANCE ahead of the foothold), where the swing foot
    is over the stance level until it passes that x (a graze there is a ``scuff``), the stance
    foot's contact at the impact must not be past it (``END_OFF_EDGE``), and in the next step the
    foot leaving the upper tread must stay above it until it passes the edge (``END_DIG``).
    ``disturb`` (rows per step, none past its rows): a horizontal impulse at the hip at the step's
    start [N s] (``apply_push``), and the six sensor offsets (K_NOISE) held through the step, when
    ``kp`` carries disturbances. ``carry`` (C_SIZE, in and out: ``C_*``) is where the run stands:
    steps ``carry[C_STEP]`` to ``carry[C_STEP] + steps - 1`` of a run are taken, so a run taken a
    step per call (a step controller choosing each step's path between calls) is the run taken in
    one call, bit for bit.

    Returns
    -------
    n : int
        Steps recorded (the last one ended the run unless it is ``END_NEXT``).
    floats : ndarray (n, R_SIZE), ints : ndarray (n, I_SIZE)
        Per-step records (columns ``R_*``, ``I_*``).
    x_end : ndarray (10,)
        The state where the last recorded step's integration ended (step frame).
    x : ndarray (10,)
        The state after the last admissible impact (x0 when there was none).
    rows : ndarray (m, N_COLUMNS)
        Trajectory rows of every step.
    nfev : int
        Closed-loop evaluations.
    """
    radius = p[P_RADIUS]
    mu = settings[S_FRICTION]
    floats = np.full((steps, R_SIZE), np.nan)
    ints = np.zeros((steps, I_SIZE), np.int64)
    work = new_work()
    x = x0.copy()
    x_end = x0.copy()
    q_plus = np.empty(5)
    dq_plus = np.empty(5)
    dqe_plus = np.empty(7)
    imp = np.empty((2, 2))
    v = np.empty((2, 2))
    held = np.empty((2, 2))
    consistent = np.empty((MAX_MODE_PAIRS, 2), np.int64)
    buf = np.empty((256 if stride > 0 else 0, N_COLUMNS))
    n_buf = 0
    dv = np.empty(10)
    disturbed = kp.shape[0] > K_MODE
    if disturbed:
        kp = kp.copy()  # the sensor offsets change per step
    edge_mode = settings[S_EDGE_MODE]
    first = int(carry[C_STEP])
    tread_x = carry[C_TREAD_X]  # the upper tread the swing foot leaves: it ends at this x (step frame)
    t = carry[C_T]
    x_origin = carry[C_X_ORIGIN]
    y_origin = carry[C_Y_ORIGIN]
    landing_before = carry[C_LANDING_BEFORE]
    nfev = 0
    n = 0
    for j in range(steps):
        k = first + j
        # sim.ground.ground_levels and GroundLevels' properties
        landing = ground[k] if k < ground.shape[0] else 0.0
        takeoff = -landing_before if k > 0 else 0.0
        behind = min(takeoff, 0.0)
        trip_checked = landing > behind
        settings[S_TH3_GUARD] = min(th3_guard, 0.0) if trip_checked else th3_guard
        settings[S_LANDING] = landing
        settings[S_BEHIND] = behind
        settings[S_TRIP_CHECK] = 1.0 if trip_checked else 0.0
        if k < disturb.shape[0]:
            if disturb[k, 0] != 0.0:
                apply_push(x, p, disturb[k, 0], work, dv)
            if disturbed:
                for i in range(6):
                    kp[K_NOISE + i] = disturb[k, 1 + i]
        rec = floats[j]
        rec[R_T_START] = t
        rec[R_XI_START] = momentum_xi(x, p, work)
        foothold = -radius * x[4]
        rec[R_X_ORIGIN] = x_origin
        rec[R_LANDING] = landing
        rec[R_Y_ORIGIN] = y_origin
        code, nn, node_t, node_x, node_f, _, evals = integrate_step(
            x, t, t + max_step_time, p, coeffs, kp, kd, settings, A, B, C, E3, E5)
        nfev += evals
        n = j + 1
        t_lo = node_t[0]
        t_hi = node_t[nn - 1]
        n_grid = max(int((t_hi - t_lo) * check_rate), 20)
        if stride >= 0:
            stats, rows = sample_step(node_t, node_x, node_f, nn, t_lo, t_hi, n_grid, stride, k, x_origin,
                                      p, coeffs, kp, kd, settings)
        else:  # Simulator.walks: the scuff test's clearance alone, on the same instants
            stats = (math.nan, math.nan, math.nan, step_clearance(node_t, node_x, node_f, nn, t_lo, t_hi,
                                                                  n_grid, p, settings), math.nan)
            rows = np.empty((0, N_COLUMNS))
        if stride > 0:
            buf = _append_rows(buf, n_buf, rows)
            n_buf += rows.shape[0]
        for i in range(10):
            x_end[i] = node_x[nn - 1, i]
        rec[R_DURATION] = t_hi - t
        rec[R_TH3_PRE] = x_end[4]
        rec[R_DTH3_PRE] = x_end[9]
        rec[R_TRACKING] = stats[0]
        rec[R_MIN_RY] = stats[1]
        rec[R_MAX_RATIO] = stats[2]
        rec[R_CLEARANCE] = stats[3]
        rec[R_BELOW] = stats[4]
        ints[j, I_OUTCOME] = code
        # the drop's edge at an x: the swing foot over the stance level until it passes it
        edge_x = math.nan
        if landing < 0.0 and edge_mode != EDGE_SWING_CROSSING:
            edge_x = -radius * x_end[4] if edge_mode == EDGE_TRAILING_CONTACT else foothold + settings[S_EDGE_DISTANCE]
            over_stance = window_clearance(node_t, node_x, node_f, nn, t_lo, t_hi, n_grid, p, edge_x, 0.0, 0.0)
            rec[R_CLEARANCE] = min(rec[R_CLEARANCE], over_stance)
        rec[R_EDGE] = edge_x
        rec[R_TREAD] = math.inf
        if tread_x > -math.inf:
            rec[R_TREAD] = window_clearance(node_t, node_x, node_f, nn, t_lo, t_hi, n_grid, p, tread_x, takeoff,
                                            math.inf)
        if code != OUTCOME_TOUCHDOWN:
            ints[j, I_END] = END_OUTCOME
            break
        if rec[R_TREAD] < -ground_tolerance:
            ints[j, I_END] = END_DIG
            break
        if rec[R_CLEARANCE] < -ground_tolerance:
            ints[j, I_END] = END_SCUFF
            break
        if edge_x < -radius * x_end[4]:
            ints[j, I_END] = END_OFF_EDGE
            break
        rec[R_XI_PRE] = momentum_xi(x_end, p, work)
        # the first consistent mode pair is the impact (the others are only listed: not needed here)
        _, mode2, mode1, found, _, _ = impact_modes(x_end, p, mu, mu, q_plus, dq_plus, dqe_plus,
                                                    imp, v, held, consistent, True)
        ints[j, I_LANDING_MODE] = mode2
        ints[j, I_TRAILING_MODE] = mode1
        if impact_failure(found, mode2) != FAILURE_NONE:  # the rule's verdict: slides or lifts
            ints[j, I_END] = END_IMPACT
            break
        # new frame: the new contact point sits at -R th3_new, on the level just landed on
        swing_foot_at(x_end, p, work, W_FOOT)
        shift = work[W_FOOT] + radius * q_plus[4]
        x_origin += shift
        # an edge ahead of the trailing foot's contact: the next swing foot leaves over the upper tread
        tread_x = edge_x - shift if edge_x > -radius * x_end[4] else -math.inf
        y_origin += landing
        landing_before = landing
        for i in range(5):
            x[i] = q_plus[i]
            x[5 + i] = dq_plus[i]
        t = t_hi
        carry[C_STEP] = k + 1
    carry[C_T] = t
    carry[C_X_ORIGIN] = x_origin
    carry[C_Y_ORIGIN] = y_origin
    carry[C_LANDING_BEFORE] = landing_before
    carry[C_TREAD_X] = tread_x
    return n, floats[:n], ints[:n], x_end, x, buf[:n_buf], nfev


@kernel
def lowest_swing_height(node_t, node_x, node_f, n, t_lo, t_hi, n_grid, p, x_limit, th3_max, behind, landing):
    """The lowest swing-foot height above the ground under it at the statistics' interior instants
    (``sample_step``'s, from the same interpolant): the ground is ``behind`` while th3 > 0 and
    ``landing`` after; only instants where the foot's lowest point is behind ``x_limit`` and
    th3 <= ``th3_max`` count (inf where there are none) [m]."""
    work = new_work()
    xs = np.zeros(10)
    low = math.inf
    z = np.empty(2 * DENSE_NODES)
    coef = np.empty((2 * DENSE_NODES, 10))
    table = np.empty((2 * DENSE_NODES, 2 * DENSE_NODES, 5))  # dense_rolling's divided differences
    seg, first = 0, -1
    step = (t_hi - t_lo) / n_grid
    for j in range(1, n_grid):  # sample_step skips both ends of the step for the clearance
        ti = t_lo + j * step
        # the swing foot's position needs q alone
        seg, first = dense_walk(node_t, node_x, node_f, n, ti, seg, first, z, coef, table, xs, 5)
        if xs[4] > th3_max:
            continue
        swing_foot_at(xs, p, work, W_FOOT)
        if work[W_FOOT] < x_limit:
            under = behind if xs[4] > 0.0 else landing
            low = min(low, work[W_FOOT + 1] - under)
    return low


@kernel
def window_clearance(node_t, node_x, node_f, n, t_lo, t_hi, n_grid, p, x_limit, level, th3_max):
    """The lowest swing-foot height above ``level`` at the statistics' interior instants where the
    foot's lowest point is behind ``x_limit`` and th3 <= ``th3_max`` (inf where there are none) [m]:
    the clearance over a tread that ends at ``x_limit``."""
    return lowest_swing_height(node_t, node_x, node_f, n, t_lo, t_hi, n_grid, p, x_limit, th3_max, level, level)


# --- Monte Carlo: a walk's step without statistics ----------------------------------------------------------
@kernel
def step_clearance(node_t, node_x, node_f, n, t_lo, t_hi, n_grid, p, settings):
    """``sample_step``'s lowest swing-foot height above the ground under it (its ``min_height``, on
    the same instants from the same interpolant, so equal to it bitwise), without the other
    statistics: the one a walk's outcome needs (the scuff test) [m]."""
    return lowest_swing_height(node_t, node_x, node_f, n, t_lo, t_hi, n_grid, p, math.inf, math.inf,
                               settings[S_BEHIND], settings[S_LANDING])
