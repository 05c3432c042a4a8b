"""Compiled kernels of the fast simulator: closed loop, DOP853 with events, dense sampling.

This file is *source text*, not a module to import on its own: ``arcstudy.sim.compile`` compiles
it together with the generated model functions (``<name>_into(args..., out)`` and, for functions of q, q' and p,
``<name>_at(x, p, out, offset)``, which fill flat float arrays: ``mass_matrix``, ``bias``,
``zero_dynamics_row``, ``com_jacobian``, ``com_accel_bias``, ``swing_foot``,
``swing_foot_jacobian``, ``com``) and the outcome codes of ``arcstudy.sim.outcomes``
(``OUTCOME_<NAME>``, ``TH3_LIMIT``) into one module in the cache directory, whose numba cache
(``cache=True``) then sits next to it. A change of the model, the outcome table or this file gives
a new module name, so numba never reuses machine code built from stale source.

Conventions: a state ``x = [q, q']`` (10), ``q = [l1, l2, th1, th2, th3]`` [m, m, rad, rad, rad];
``p`` the model parameter vector (``RobotParams.vector()``); ``coeffs`` the (4, degree + 1)
monomial reference-path coefficients (degree 4: the paper's quartic); ``kp``, ``kd`` the PD gains
[s^-2, s^-1]. Everything is allocation-free inside the integration loop: scratch arrays live in a
``work`` vector (offsets below).
"""

import math

import numpy as np
from numba import njit

#: Every kernel: cached on disk; numpy's error model (a division by zero gives inf/NaN, which fails
#: the integration as data, instead of raising ZeroDivisionError out of the simulator).
kernel = njit(cache=True, error_model="numpy")

# --- offsets into the work vector ------------------------------------------------------------------
W_D = 0        # D(q), 5x5 row-major
W_H = 25       # H(q, q'), 5
W_TAU = 30     # torques Gamma, 4 [N, N, N m, N m]
W_E = 34       # output errors e, 4
W_L = 38       # Cholesky factor of D, 5x5
W_RHS = 63     # B Gamma - H, 5
# W_J, W_A, W_FOOT, W_SJ in a row, the order of the generated ``event_terms`` (and W_J, W_A of
# ``com_terms``), which fill them in one call; W_D, W_H likewise for ``plant_terms``.
W_J = 68       # CoM Jacobian, 2x5
W_A = 78       # CoM acceleration bias, 2
W_FOOT = 80    # swing foot (x, height) [m]
W_SJ = 82      # swing-foot Jacobian, 2x5
W_R = 92       # ground reaction (R_x, R_y) [N]
W_COM = 94     # CoM (x_G, y_G) [m]
W_Z = 96       # the unactuated row of the dynamics: D[4, :], H[4]
W_CQ = 102     # q'' = cq th3'' + vq under the tracking law: cq, 5
W_VQ = 107     # and vq, 5
W_XM = 112     # the state the controller measures (disturbed loop), 10
W_FM = 122     # the controller's own [q', q''] there, 10
W_SIZE = 132

# --- settings vector ---------------------------------------------------------------------------------
S_TORQUE_FREE = 0   # 1.0: apply no torques
S_FRICTION = 1      # Coulomb coefficient (inf: no slip test) [-]
S_MASS = 2          # total mass M [kg]
S_GRAVITY = 3       # g [m s^-2]
S_TH3_GUARD = 4     # th3 where the touchdown test is switched on [rad]
S_LANDING = 5       # height of the level the swing foot lands on [m]
S_RTOL = 6
S_ATOL = 7
S_BEHIND = 8        # height of the ground under the swing foot while th3 > 0 [m]
S_TRIP_CHECK = 9    # 1.0: at the guard the swing foot must be above S_LANDING (else OUTCOME_TRIP)
S_EDGE_MODE = 10    # where a drop's lower level begins (run_steps): EDGE_SWING_CROSSING, EDGE_TRAILING_CONTACT, EDGE_DISTANCE
S_EDGE_DISTANCE = 11  # EDGE_DISTANCE: the edge's distance ahead of the stance foot's foothold [m]
S_SIZE = 12

# --- the step edge of a drop (S_EDGE_MODE) ------------------------------------------------------------
EDGE_SWING_CROSSING = 0    # th3 = 0 (D30): the swing foot is over the upper level while th3 > 0
EDGE_TRAILING_CONTACT = 1  # the stance foot's contact at the impact: the upper tread ends under the trailing foot
EDGE_DISTANCE = 2          # S_EDGE_DISTANCE ahead of the foothold the stance foot landed on

# --- disturbances, carried in ``kp`` after its four gains (a 4-vector kp: none) ---------------------
# The disturbed closed loop (``disturbed_accelerations``): the controller computes its torques with its
# own model, at the state it measures; the torques saturate; the plant (``p``) integrates them.
K_MODE = 4        # 1.0: torque limits only (the controller's model is the plant's, exact sensors); 2.0: full
K_LIMIT = 5       # torque limits, 4 [N, N, N m, N m] (inf: none)
K_NOISE = 9       # sensor offsets of th3 and the five rates, 6 [rad; m/s, m/s, rad/s, rad/s, rad/s]
K_MODEL = 15      # the controller's model parameters (its ``p``), to the end of kp

# --- events of integrate_step --------------------------------------------------------------------------
EV_ROCKED_BACK = 0
EV_LIFT_OFF = 1
EV_SLIP = 2
EV_TOUCHDOWN = 3    # the guard in phase 0
EV_BEYOND_RANGE = 4 # |th3| passed TH3_LIMIT
EV_FOOT_RISES = 5   # phase 1: the swing foot's height passed a minimum above the landing level
N_EVENTS = 6
#: Direction of each event (scipy's convention: +1 upward crossings only, -1 downward only).
EVENT_DIRECTIONS = (1.0, -1.0, -1.0, -1.0, -1.0, 1.0)
#: The outcome (code of ``sim.outcomes.OUTCOMES``) of a step that event k ends.
EVENT_OUTCOMES = (OUTCOME_ROCKED_BACK, OUTCOME_LIFT_OFF, OUTCOME_SLIP,  # noqa: F821
                  OUTCOME_TOUCHDOWN, OUTCOME_NO_TOUCHDOWN, OUTCOME_NO_TOUCHDOWN)  # noqa: F821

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
def tracking_terms(x, coeffs, kp, kd, work):
    """The tracking law's part of the closed loop at x, which does not involve the dynamics.

    Writes the output errors e (eq. 17) to ``work[W_E:]`` and, for the torques of eqs. 21-22
    (the outputs' accelerations e'' = v = -Kp e - Kd e'), the affine map q'' = cq th3'' + vq to
    ``work[W_CQ:]`` and ``work[W_VQ:]`` (q = [l1, l2, th1, th2, th3], h = [th2 - th1,
    th3 - th1 + pi, l1, l2], h_d(th3) the path polynomials).
    """
    l1, l2, th1, th2, th3 = x[0], x[1], x[2], x[3], x[4]
    dl1, dl2, dth1, dth2, w = x[5], x[6], x[7], x[8], x[9]
    # h_d and its th3-derivatives by Horner at any degree n >= 3 (coeffs (4, n + 1)). The top two
    # terms are taken in the order of the quartic's a0 + t (a1 + t (2 a2 + t (3 a3 + (t 4) a4)))...,
    # so that degree 4 rounds exactly as it always did (docs/decisions.md D101).
    n = coeffs.shape[1] - 1
    hd0 = hd1 = hd2 = hd3 = 0.0
    s0 = s1 = s2 = s3 = 0.0
    c0 = c1 = c2 = c3 = 0.0
    for i in range(4):
        top, below = coeffs[i, n], coeffs[i, n - 1]
        v = below + th3 * top
        s = (n - 1) * below + (th3 * n) * top
        c = ((n - 1) * (n - 2)) * below + (th3 * (n * (n - 1))) * top
        for k in range(n - 2, 1, -1):
            a = coeffs[i, k]
            v = a + th3 * v
            s = k * a + th3 * s
            c = (k * (k - 1)) * a + th3 * c
        a = coeffs[i, 1]  # the last two terms without branches in the loop
        v = coeffs[i, 0] + th3 * (a + th3 * v)
        s = a + th3 * s
        if i == 0:
            hd0, s0, c0 = v, s, c
        elif i == 1:
            hd1, s1, c1 = v, s, c
        elif i == 2:
            hd2, s2, c2 = v, s, c
        else:
            hd3, s3, c3 = v, s, c
    # e = h - h_d, e' = h' - h_d' th3'  with h = [th2 - th1, th3 - th1 + pi, l1, l2]
    e0 = th2 - th1 - hd0
    e1 = th3 - th1 + math.pi - hd1
    e2 = l1 - hd2
    e3 = l2 - hd3
    work[W_E + 0] = e0
    work[W_E + 1] = e1
    work[W_E + 2] = e2
    work[W_E + 3] = e3
    de0 = dth2 - dth1 - s0 * w
    de1 = w - dth1 - s1 * w
    de2 = dl1 - s2 * w
    de3 = dl2 - s3 * w
    ww = w * w
    v0 = c0 * ww - kp[0] * e0 - kd[0] * de0
    v1 = c1 * ww - kp[1] * e1 - kd[1] * de1
    v2 = c2 * ww - kp[2] * e2 - kd[2] * de2
    v3 = c3 * ww - kp[3] * e3 - kd[3] * de3
    # c = Q_H dh_d/dth3 + Q_TH3 and Q_H v, for q = [l1, l2, th1, th2, th3]
    work[W_CQ + 0] = s2
    work[W_CQ + 1] = s3
    work[W_CQ + 2] = 1.0 - s1
    work[W_CQ + 3] = 1.0 + s0 - s1
    work[W_CQ + 4] = 1.0
    work[W_VQ + 0] = v2
    work[W_VQ + 1] = v3
    work[W_VQ + 2] = -v1
    work[W_VQ + 3] = v0 - v1
    work[W_VQ + 4] = 0.0


@kernel
def tracked_accelerations(work, row, h4, f):
    """q'' of the tracked closed loop into f[5:], from the unactuated row of the dynamics.

    With the outputs' accelerations imposed (q'' = cq th3'' + vq, ``tracking_terms``) the four
    actuated rows of D q'' + H = B Gamma only define the torques; the unactuated one,
    row . q'' + h4 = 0, gives th3'' = -(row . vq + h4) / (row . cq). So q'' needs neither the
    rest of D nor a solve: it is the full plant's solution, exactly (to round-off). The row is
    ``work[row:row + 5]`` and h4 ``work[h4]`` (offsets, not slices: see ``sim.compile._at_source``).
    """
    num = work[h4]
    den = 0.0
    for j in range(5):
        num += work[row + j] * work[W_VQ + j]
        den += work[row + j] * work[W_CQ + j]
    ddth3 = -num / den
    for i in range(5):
        f[5 + i] = work[W_CQ + i] * ddth3 + work[W_VQ + i]


@kernel
def accelerations(x, p, coeffs, kp, kd, torque_free, work, f):
    """f = [q', q''] of the closed loop at x, the integrator's right-hand side.

    With torques, by the zero dynamics (``tracked_accelerations``: one generated row of the
    dynamics, ``zero_dynamics_row``, instead of all of D and H and a Cholesky solve); torque-free,
    by ``closed_loop``. Leaves e in ``work`` (not the torques).
    """
    if torque_free:
        closed_loop(x, p, coeffs, kp, kd, True, work, f)
        return
    if kp.shape[0] > K_MODE:
        disturbed_accelerations(x, p, coeffs, kp, kd, work, f)
        return
    zero_dynamics_row_at(x, p, work, W_Z)  # noqa: F821 -- supplied by the compiled module
    tracking_terms(x, coeffs, kp, kd, work)
    tracked_accelerations(work, W_Z, W_Z + 5, f)
    for i in range(5):
        f[i] = x[5 + i]


@kernel
def closed_loop(x, p, coeffs, kp, kd, torque_free, work, f):
    """f = [q', q''] of the closed loop at x; leaves D, H, the torques and e in ``work``.

    The controller is ``TrackingController.torques`` (eqs. 17, 21, 22). With torques, q'' is the
    one the tracking law imposes (``tracked_accelerations``, with D's last row) and the torques are
    Gamma_i = D_i q'' + H_i; torque-free, the plant ``D q'' = -H`` is solved by a Cholesky
    factorisation (D is symmetric positive definite).
    """
    plant_terms_at(x, p, work, W_D)  # noqa: F821 -- D and H (W_H = W_D + 25), supplied by the compiled module
    tracking_terms(x, coeffs, kp, kd, work)
    for i in range(5):
        f[i] = x[5 + i]
    if not torque_free:
        tracked_accelerations(work, W_D + 20, W_H + 4, f)  # D's last row, H[4]
        for i in range(4):
            tau = work[W_H + i]
            for j in range(5):
                tau += work[W_D + 5 * i + j] * f[5 + j]
            work[W_TAU + i] = tau
        return
    # plant: D q'' = -H
    for i in range(4):
        work[W_TAU + i] = 0.0
    for i in range(5):
        work[W_RHS + i] = -work[W_H + i]
    plant_solve(work, f)


@kernel
def plant_solve(work, f):
    """q'' of the plant D q'' = rhs into f[5:], D from ``work[W_D:]`` and rhs from ``work[W_RHS:]``,
    by a Cholesky factorisation (D = L L^T, symmetric positive definite), indexing the work vector
    by offset (no slices: a slice in ``closed_loop`` was measured to double the cost of
    ``accelerations``)."""
    for j in range(5):
        s = work[W_D + 5 * j + j]
        for k in range(j):
            s -= work[W_L + 5 * j + k] * work[W_L + 5 * j + k]
        d = math.sqrt(s)
        work[W_L + 5 * j + j] = d
        for i in range(j + 1, 5):
            s = work[W_D + 5 * i + j]
            for k in range(j):
                s -= work[W_L + 5 * i + k] * work[W_L + 5 * j + k]
            work[W_L + 5 * i + j] = s / d
    for i in range(5):  # L z = rhs
        s = work[W_RHS + i]
        for k in range(i):
            s -= work[W_L + 5 * i + k] * f[5 + k]
        f[5 + i] = s / work[W_L + 5 * i + i]
    for i in range(4, -1, -1):  # L^T q'' = z
        s = f[5 + i]
        for k in range(i + 1, 5):
            s -= work[W_L + 5 * k + i] * f[5 + k]
        f[5 + i] = s / work[W_L + 5 * i + i]


@kernel
def disturbed_accelerations(x, p, coeffs, kp, kd, work, f):
    """f = [q', q''] of the disturbed closed loop (``kp`` carries the disturbances, K_*).

    K_MODE 1 (torque limits alone): the tracked closed loop (``accelerations``' operations, so
    bitwise its q'') and its torques Gamma = D q'' + H; where none exceeds its limit that is the
    answer, else the torques are clipped and the plant D q'' = B Gamma - H is solved. K_MODE 2:
    the controller evaluates the tracking law (``closed_loop``) with its own model ``kp[K_MODEL:]``
    at the state it measures (th3 and the rates plus the sensor offsets ``kp[K_NOISE:]``), its
    torques are clipped, and the plant ``p`` at the true state integrates them. Leaves the applied
    torques in ``work[W_TAU:]``.
    """
    for i in range(5):
        f[i] = x[5 + i]
    if kp[K_MODE] == 1.0:
        zero_dynamics_row_at(x, p, work, W_Z)  # noqa: F821
        tracking_terms(x, coeffs, kp, kd, work)
        tracked_accelerations(work, W_Z, W_Z + 5, f)
        plant_terms_at(x, p, work, W_D)  # noqa: F821
        saturated = False
        for i in range(4):
            tau = work[W_H + i]
            for j in range(5):
                tau += work[W_D + 5 * i + j] * f[5 + j]
            limit = kp[K_LIMIT + i]
            if tau > limit:
                tau = limit
                saturated = True
            elif tau < -limit:
                tau = -limit
                saturated = True
            work[W_TAU + i] = tau
        if not saturated:
            return
    else:
        for i in range(10):
            work[W_XM + i] = x[i]
        work[W_XM + 4] += kp[K_NOISE]
        for i in range(5):
            work[W_XM + 5 + i] += kp[K_NOISE + 1 + i]
        closed_loop(work[W_XM:W_XM + 10], kp[K_MODEL:], coeffs, kp, kd, False, work, work[W_FM:W_FM + 10])
        for i in range(4):
            limit = kp[K_LIMIT + i]
            work[W_TAU + i] = min(max(work[W_TAU + i], -limit), limit)
        plant_terms_at(x, p, work, W_D)  # noqa: F821
    for i in range(4):
        work[W_RHS + i] = work[W_TAU + i] - work[W_H + i]
    work[W_RHS + 4] = -work[W_H + 4]
    plant_solve(work, f)


@kernel
def apply_push(x, p, impulse, work, dv):
    """A horizontal impulse ``impulse`` [N s] at the hip, applied to the state x in place:
    q' += D^-1 J_x^T P, J_x the hip's horizontal row of its Jacobian. The stance foot's rolling
    contact is built into the coordinates, so it holds through the push (its impulse is the one the
    constraint takes); ``dv`` is scratch (10)."""
    mass_matrix_at(x, p, work, W_D)  # noqa: F821
    hip_jacobian_at(x, p, work, W_SJ)  # noqa: F821
    for i in range(5):
        work[W_RHS + i] = work[W_SJ + i] * impulse
    plant_solve(work, dv)
    for i in range(5):
        x[5 + i] += dv[5 + i]


@kernel
def ground_reaction(x, f, p, mass, gravity, work):
    """Stance-foot reaction (R_x, R_y) = M (x_G'', y_G'' + g) [N] into work[W_R:W_R+2] (eq. 60)."""
    com_terms_at(x, p, work, W_J)  # noqa: F821 -- the CoM's Jacobian and acceleration bias at once
    reaction_from_terms(f, mass, gravity, work)


@kernel
def reaction_from_terms(f, mass, gravity, work):
    """``ground_reaction`` from the CoM's Jacobian and acceleration bias already in ``work``."""
    ax = work[W_A]
    ay = work[W_A + 1]
    for k in range(5):
        ax += work[W_J + k] * f[5 + k]
        ay += work[W_J + 5 + k] * f[5 + k]
    work[W_R] = mass * ax
    work[W_R + 1] = mass * (ay + gravity)


@kernel
def event_values(phase, x, f, p, settings, work, g):
    """The five event functions at (x, f) into g (disabled ones are held at +1).

    0 th3' (rocked_back, upward), 1 R_y (lift_off), 2 mu R_y - |R_x| (slip), 3 phase 0: th3 minus
    the guard angle / phase 1: swing-foot height above the landing level (touchdown),
    4 TH3_LIMIT - |th3| (beyond the range), 5 phase 1: the swing foot's vertical speed (upward:
    a lowest point above the landing level).
    """
    if phase == 0:
        ground_reaction(x, f, p, settings[S_MASS], settings[S_GRAVITY], work)
    else:  # the swing foot's terms too, from one generated call (shared sines and cosines)
        event_terms_at(x, p, work, W_J)  # noqa: F821
        reaction_from_terms(f, settings[S_MASS], settings[S_GRAVITY], work)
    rx = work[W_R]
    ry = work[W_R + 1]
    g[0] = x[9]
    g[1] = ry
    mu = settings[S_FRICTION]
    g[2] = mu * ry - abs(rx) if math.isfinite(mu) else 1.0
    if phase == 0:
        g[3] = x[4] - settings[S_TH3_GUARD]
        g[5] = 1.0
    else:
        g[3] = work[W_FOOT + 1] - settings[S_LANDING]
        vy = 0.0
        for k in range(5):
            vy += work[W_SJ + 5 + k] * x[5 + k]
        g[5] = vy
    g[4] = TH3_LIMIT - abs(x[4])  # noqa: F821


@kernel
def event_value(k, phase, x, f, p, settings, work, g):
    """Event k alone at (x, f): ``event_values``' g[k], bitwise, from only the terms it needs
    (the root searches evaluate one event many times: touchdown needs the swing foot alone).
    ``g`` is not used."""
    if k == EV_ROCKED_BACK:
        return x[9]
    if k == EV_LIFT_OFF or k == EV_SLIP:
        ground_reaction(x, f, p, settings[S_MASS], settings[S_GRAVITY], work)
        ry = work[W_R + 1]
        if k == EV_LIFT_OFF:
            return ry
        mu = settings[S_FRICTION]
        return mu * ry - abs(work[W_R]) if math.isfinite(mu) else 1.0
    if k == EV_BEYOND_RANGE:
        return TH3_LIMIT - abs(x[4])  # noqa: F821
    if k == EV_TOUCHDOWN:
        if phase == 0:
            return x[4] - settings[S_TH3_GUARD]
        swing_foot_at(x, p, work, W_FOOT)  # noqa: F821
        return work[W_FOOT + 1] - settings[S_LANDING]
    if phase == 0:  # EV_FOOT_RISES
        return 1.0
    swing_foot_jacobian_at(x, p, work, W_SJ)  # noqa: F821
    vy = 0.0
    for j in range(5):
        vy += work[W_SJ + 5 + j] * x[5 + j]
    return vy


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


@kernel
def contact_margins(x, f, p, settings, work):
    """(R_y, mu R_y - |R_x|) at (x, f) [N]: the normal force and the friction cone's margin (+1
    with infinite friction), event functions 1 and 2 of ``event_values``."""
    ground_reaction(x, f, p, settings[S_MASS], settings[S_GRAVITY], work)
    rx = work[W_R]
    ry = work[W_R + 1]
    mu = settings[S_FRICTION]
    return ry, (mu * ry - abs(rx) if math.isfinite(mu) else 1.0)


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
def _store(n, node_t, node_x, node_f, t, x, f):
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
    node_t, node_x, node_f = _store(n, node_t, node_x, node_f, t, y, y)
    n += 1
    guard_node = -1
    # Every test below that lets the integration go on is written so that NaN fails it: a state,
    # step size or error estimate that is not a number ends the step as OUTCOME_INTEGRATION_FAILED
    # instead of trying again forever (a NaN step never falls below min_step).
    finite = math.isfinite(t0) and math.isfinite(t_bound)
    for i in range(10):
        finite = finite and math.isfinite(x0[i])
    if not finite:
        return OUTCOME_INTEGRATION_FAILED, n, node_t, node_x, node_f, guard_node, 0  # noqa: F821
    accelerations(y, p, coeffs, kp, kd, torque_free, work, f)
    nfev = 1
    for i in range(10):
        node_f[0, i] = f[i]
        finite = finite and math.isfinite(f[i])
    if not finite:
        return OUTCOME_INTEGRATION_FAILED, n, node_t, node_x, node_f, guard_node, nfev  # noqa: F821
    h_abs = initial_step(t, y, f, t_bound, rtol, atol, p, coeffs, kp, kd, torque_free, work, ytmp, ftmp)
    nfev += 1
    if not (h_abs >= 0.0 and h_abs < math.inf):
        return OUTCOME_INTEGRATION_FAILED, n, node_t, node_x, node_f, guard_node, nfev  # noqa: F821
    phase = 0
    event_values(phase, y, f, p, settings, work, g_old)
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
                return OUTCOME_INTEGRATION_FAILED, n, node_t, node_x, node_f, guard_node, nfev  # noqa: F821
            if not (t < t_bound):  # the step-time budget, inside the retries too
                return OUTCOME_NO_TOUCHDOWN, n, node_t, node_x, node_f, guard_node, nfev  # noqa: F821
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
                return OUTCOME_INTEGRATION_FAILED, n, node_t, node_x, node_f, guard_node, nfev  # noqa: F821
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
            node_t, node_x, node_f = _store(n, node_t, node_x, node_f, t + tau, y_e, f_e)
            n += 1
            if phase == 0 and first == EV_TOUCHDOWN:
                # the guard: switch the touchdown test on and go on from the guard state
                if settings[S_TRIP_CHECK] != 0.0:
                    swing_foot_at(y_e, p, work, W_FOOT)  # noqa: F821
                    if work[W_FOOT + 1] < settings[S_LANDING]:
                        return OUTCOME_TRIP, n, node_t, node_x, node_f, guard_node, nfev  # noqa: F821
                phase = 1
                guard_node = n - 1
                t = t + tau
                for i in range(10):
                    y[i] = y_e[i]
                    f[i] = f_e[i]
                event_values(phase, y, f, p, settings, work, g_old)
                continue
            return EVENT_OUTCOMES[first], n, node_t, node_x, node_f, guard_node, nfev
        node_t, node_x, node_f = _store(n, node_t, node_x, node_f, t_new, y_new, f_new)
        n += 1
        t = t_new
        for i in range(10):
            y[i] = y_new[i]
            f[i] = f_new[i]
        for k in range(N_EVENTS):
            g_old[k] = g_new[k]
        if t == t_bound:
            return OUTCOME_NO_TOUCHDOWN, n, node_t, node_x, node_f, guard_node, nfev  # noqa: F821


#: Columns of sample_step's rows (hybrid.TRAJECTORY_COLUMNS, with com_x and contact_x shifted).
N_COLUMNS = 26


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
    radius = p[0]
    work = np.empty(W_SIZE)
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
    seg = 0
    terms = dense_coefficients(node_t, node_x, node_f, n, seg, z, coef)
    step = (t_hi - t_lo) / n_grid
    r = 0
    for j in range(n_grid + 1):
        ti = t_lo + j * step if j < n_grid else t_hi
        moved = False
        while seg < n - 2 and node_t[seg + 1] < ti:
            seg += 1
            moved = True
        if moved:
            terms = dense_coefficients(node_t, node_x, node_f, n, seg, z, coef)
        dense_value(z, coef, terms, ti, xs)
        is_row = stride > 0 and (j % stride == 0 or j == n_grid)
        if is_row and kp.shape[0] <= K_MODE:  # the torques are only recorded: D and H in full only where a row is written
            closed_loop(xs, p, coeffs, kp, kd, torque_free, work, fs)
        else:
            accelerations(xs, p, coeffs, kp, kd, torque_free, work, fs)
        event_terms_at(xs, p, work, W_J)  # noqa: F821 -- the ground reaction's and the swing foot's terms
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
            com_at(xs, p, work, W_COM)  # noqa: F821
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
    seg = 0
    terms = dense_coefficients(node_t, node_x, node_f, n, seg, z, coef)
    for j in range(ts.shape[0]):
        moved = False
        while seg < n - 2 and node_t[seg + 1] < ts[j]:
            seg += 1
            moved = True
        if moved:
            terms = dense_coefficients(node_t, node_x, node_f, n, seg, z, coef)
        dense_value(z, coef, terms, ts[j], out[j])
    return out


@kernel
def closed_loop_outputs(x, p, coeffs, kp, kd, settings):
    """(torques, q'', (R_x, R_y)) at one state, for Python callers."""
    work = np.empty(W_SIZE)
    f = np.empty(10)
    closed_loop(x, p, coeffs, kp, kd, settings[S_TORQUE_FREE] != 0.0, work, f)
    ground_reaction(x, f, p, settings[S_MASS], settings[S_GRAVITY], work)
    return work[W_TAU:W_TAU + 4].copy(), f[5:].copy(), work[W_R:W_R + 2].copy()


@kernel
def repeat_closed_loop(x, p, coeffs, kp, kd, settings, repeats):
    """Evaluate the closed loop ``repeats`` times at slightly different states (for timing)."""
    work = np.empty(W_SIZE)
    f = np.empty(10)
    xs = x.copy()
    total = 0.0
    torque_free = settings[S_TORQUE_FREE] != 0.0
    for r in range(repeats):
        xs[9] = x[9] * (1.0 + 1e-9 * r)
        accelerations(xs, p, coeffs, kp, kd, torque_free, work, f)
        total += f[9]
    return total


@kernel
def integrator_rhs(x, p, coeffs, kp, kd, settings):
    """[q', q''] at one state as the integrator computes it (``accelerations``), for Python callers."""
    work = np.empty(W_SIZE)
    f = np.empty(10)
    accelerations(x, p, coeffs, kp, kd, settings[S_TORQUE_FREE] != 0.0, work, f)
    return f



# --- the impact map: Coulomb friction at both feet, every mode pair ---------------------------------
# Mode codes and orders (``MODE_STICK``, ``MODE_SLIDE``, ``MODE_LIFT``, ``LANDING_ORDER``,
# ``TRAILING_ORDER_CODES``) are written into the compiled module by ``sim.compile`` from
# ``model.biped.CONTACT_MODES`` and ``TRAILING_ORDER``: one table for both engines.

#: At most this many consistent mode pairs (3 x 3 pairs, a sliding foot in either direction).
MAX_MODE_PAIRS = 16
#: Floats of the impact's scratch vector: hip 0-1, its Jacobian 2-11, De 12-60, contact Jacobians 61-88.
IMPACT_WORK = 89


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
        if mode == MODE_STICK:  # noqa: F821 -- supplied by sim.compile
            for b in range(7):
                cols[m, b] = J[jx, b]
                rws[m, b] = J[jx, b]
                cols[m + 1, b] = J[jy, b]
                rws[m + 1, b] = J[jy, b]
            m += 2
        elif mode == MODE_SLIDE:  # noqa: F821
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
        if mode == MODE_STICK:  # noqa: F821
            imp[leg, 0] = sol[c]
            imp[leg, 1] = sol[c + 1]
            c += 2
        elif mode == MODE_SLIDE:  # noqa: F821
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


@kernel
def _mode_consistent(mode, direction, ix, iy, vx, vy, mu, tol_v, tol_i):
    """``model.biped._consistent``: one foot's impulse and post-impact contact velocity fit its mode."""
    if mode == MODE_STICK:  # noqa: F821
        if math.isinf(mu):
            return iy >= -tol_i
        return iy >= -tol_i and abs(ix) <= mu * iy + tol_i
    if mode == MODE_SLIDE:  # noqa: F821
        return iy >= -tol_i and direction * vx > tol_v
    return vy > tol_v


@kernel
def impact_coulomb(x, p, mu_landing, mu_trailing, q_plus, dq_plus, dqe_plus, imp, v, held, consistent):
    """``impact_modes`` with every consistent mode pair listed (``first_only`` False)."""
    return impact_modes(x, p, mu_landing, mu_trailing, q_plus, dq_plus, dqe_plus, imp, v, held, consistent,
                        False)


@kernel
def impact_modes(x, p, mu_landing, mu_trailing, q_plus, dq_plus, dqe_plus, imp, v, held, consistent,
                 first_only):
    """``Biped.impact`` at the pre-impact state x (10), every landing mode allowed: each mode pair
    in the order of preference (landing stick, slide, lift; trailing stick, lift, slide; a sliding
    foot +1 then -1) solved and checked, the first consistent one used; with none, the held impact
    (released when it pulls the old stance foot down).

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
    hip_at(x, p, work, 0)  # noqa: F821
    hip_jacobian_at(x, p, work, 2)  # noqa: F821
    for i in range(5):
        qe[i] = x[i]
        dqe[i] = x[5 + i]
    for r in range(2):
        qe[5 + r] = work[r]
        s = 0.0
        for k in range(5):
            s += work[2 + 5 * r + k] * x[5 + k]
        dqe[5 + r] = s
    mass_matrix_ext_at(qe, p, work, 12)  # noqa: F821
    contact_jacobians_ext_at(qe, p, work, 61)  # noqa: F821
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
    scale_v = IMPACT_SCALE_FLOOR  # noqa: F821 -- supplied by sim.compile (model.biped's)
    scale_i = IMPACT_SCALE_FLOOR  # noqa: F821
    for a in range(7):
        s = 0.0
        for b in range(7):
            s += De[a, b] * dqe[b]
        momentum[a] = s
        kinetic_before += dqe[a] * s
        scale_v = max(scale_v, abs(dqe[a]))
        scale_i = max(scale_i, abs(s))
    kinetic_before *= 0.5
    tol_v = IMPACT_TOLERANCE * scale_v  # noqa: F821
    tol_i = IMPACT_TOLERANCE * scale_i  # noqa: F821
    cols = np.empty((4, 7))
    rws = np.empty((4, 7))
    kkt = np.empty((11, 11))
    sol = np.empty(11)
    imp_try = np.empty((2, 2))
    v_try = np.empty((2, 2))
    n_found = 0
    first2 = -1
    first1 = -1
    for a2 in range(3):
        mode2 = LANDING_ORDER[a2]  # noqa: F821
        for a1 in range(3):
            mode1 = TRAILING_ORDER_CODES[a1]  # noqa: F821
            n2 = 1 if mode2 != MODE_SLIDE else (2 if math.isfinite(mu_landing) else 0)  # noqa: F821
            n1 = 1 if mode1 != MODE_SLIDE else (2 if math.isfinite(mu_trailing) else 0)  # noqa: F821
            if first_only and n_found > 0:
                n2 = 0
            for o2 in range(n2):
                dir2 = 0.0 if mode2 != MODE_SLIDE else (1.0 if o2 == 0 else -1.0)  # noqa: F821
                for o1 in range(n1):
                    if first_only and n_found > 0:
                        break
                    dir1 = 0.0 if mode1 != MODE_SLIDE else (1.0 if o1 == 0 else -1.0)  # noqa: F821
                    if not impact_modes_solve(De, momentum, J, mode1, dir1, mode2, dir2, mu_trailing,
                                              mu_landing, cols, rws, kkt, sol, imp_try):
                        continue
                    _contact_velocities(J, sol, v_try)
                    if (_mode_consistent(mode1, dir1, imp_try[0, 0], imp_try[0, 1], v_try[0, 0],
                                         v_try[0, 1], mu_trailing, tol_v, tol_i)
                            and _mode_consistent(mode2, dir2, imp_try[1, 0], imp_try[1, 1], v_try[1, 0],
                                                 v_try[1, 1], mu_landing, tol_v, tol_i)):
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
        # the held impact, released when held pulls the old stance foot down (Biped.impact)
        impact_modes_solve(De, momentum, J, MODE_STICK, 0.0, MODE_STICK, 0.0, mu_trailing,  # noqa: F821
                           mu_landing, cols, rws, kkt, sol, imp)
        for leg in range(2):
            for c in range(2):
                held[leg, c] = imp[leg, c]
        first2, first1 = MODE_STICK, MODE_STICK  # noqa: F821
        if imp[0, 1] < 0.0:
            first1 = MODE_LIFT  # noqa: F821
            impact_modes_solve(De, momentum, J, MODE_LIFT, 0.0, MODE_STICK, 0.0, mu_trailing,  # noqa: F821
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


# --- many steps without Python: integration, statistics, impact and the frame, per step ------------
#: Columns of run_steps' per-step float records.
R_T_START = 0
R_DURATION = 1
R_XI_START = 2
R_XI_PRE = 3
R_TH3_PRE = 4
R_DTH3_PRE = 5
R_TRACKING = 6
R_MIN_RY = 7
R_MAX_RATIO = 8
R_X_ORIGIN = 9
R_LANDING = 10
R_Y_ORIGIN = 11
R_CLEARANCE = 12
R_BELOW = 13      # time the swing foot spent below the ground under it [s]
R_TREAD = 14      # lowest swing-foot height above the upper tread it leaves after a drop (inf: none) [m]
R_EDGE = 15       # x of the edge of the drop the step lands on, step frame (NaN: none or th3 = 0) [m]
R_SIZE = 16
#: Columns of its integer records: the integration's outcome code, how the step ended (below), the
#: impact's (landing, trailing) mode codes and whether its mode pair was consistent.
I_OUTCOME = 0
I_END = 1
I_LANDING_MODE = 2
I_TRAILING_MODE = 3
I_SIZE = 4
END_NEXT = 0      # touchdown and an admissible impact: the run goes on
END_OUTCOME = 1   # the integration ended the step otherwise (the outcome code says how)
END_SCUFF = 2     # touchdown, but the swing foot went below the ground during the step (scuff)
END_IMPACT = 3    # the impact is not admissible
END_DIG = 4       # the swing foot, leaving the upper tread after a drop, went into it (dig)
END_OFF_EDGE = 5  # the stance foot rolled past the edge of the upper tread before the impact (off_edge)


@kernel
def momentum_xi(x, p, work):
    """xi = sigma^2 / 2 at x, sigma = S(q) q' the angular momentum about the contact point."""
    momentum_row_at(x, p, work, 0)  # noqa: F821
    s = 0.0
    for i in range(5):
        s += work[i] * x[5 + i]
    return 0.5 * s * s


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
              p, coeffs, kp, kd, settings, A, B, C, E3, E5, disturb):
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
    ``kp`` carries disturbances.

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
    radius = p[0]
    mu = settings[S_FRICTION]
    floats = np.full((steps, R_SIZE), np.nan)
    ints = np.zeros((steps, I_SIZE), np.int64)
    work = np.empty(W_SIZE)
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
    tread_x = -math.inf  # the upper tread the swing foot leaves: it ends at this x (step frame)
    t = 0.0
    x_origin = 0.0
    y_origin = 0.0
    landing_before = 0.0
    nfev = 0
    n = 0
    for k in range(steps):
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
        rec = floats[k]
        rec[R_T_START] = t
        rec[R_XI_START] = momentum_xi(x, p, work)
        foothold = -radius * x[4]
        rec[R_X_ORIGIN] = x_origin
        rec[R_LANDING] = landing
        rec[R_Y_ORIGIN] = y_origin
        code, nn, node_t, node_x, node_f, _, evals = integrate_step(
            x, t, t + max_step_time, p, coeffs, kp, kd, settings, A, B, C, E3, E5)
        nfev += evals
        n = k + 1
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
        ints[k, I_OUTCOME] = code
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
        if code != OUTCOME_TOUCHDOWN:  # noqa: F821
            ints[k, I_END] = END_OUTCOME
            break
        if rec[R_TREAD] < -ground_tolerance:
            ints[k, I_END] = END_DIG
            break
        if rec[R_CLEARANCE] < -ground_tolerance:
            ints[k, I_END] = END_SCUFF
            break
        if edge_x < -radius * x_end[4]:
            ints[k, I_END] = END_OFF_EDGE
            break
        rec[R_XI_PRE] = momentum_xi(x_end, p, work)
        # the first consistent mode pair is the impact (the others are only listed: not needed here)
        _, mode2, mode1, found, _, _ = impact_modes(x_end, p, mu, mu, q_plus, dq_plus, dqe_plus,
                                                    imp, v, held, consistent, True)
        ints[k, I_LANDING_MODE] = mode2
        ints[k, I_TRAILING_MODE] = mode1
        if not found or mode2 != MODE_STICK:  # noqa: F821 -- a landing foot that slides or lifts
            ints[k, I_END] = END_IMPACT
            break
        # new frame: the new contact point sits at -R th3_new, on the level just landed on
        swing_foot_at(x_end, p, work, W_FOOT)  # noqa: F821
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
    return n, floats[:n], ints[:n], x_end, x, buf[:n_buf], nfev


@kernel
def window_clearance(node_t, node_x, node_f, n, t_lo, t_hi, n_grid, p, x_limit, level, th3_max):
    """The lowest swing-foot height above ``level`` at the statistics' interior instants (those of
    ``step_clearance``) where the foot's lowest point is behind ``x_limit`` and th3 <= ``th3_max``
    (inf where there are none) [m]: the clearance over a tread that ends at ``x_limit``."""
    work = np.empty(W_SIZE)
    xs = np.zeros(10)
    low = math.inf
    z = np.empty(2 * DENSE_NODES)
    coef = np.empty((2 * DENSE_NODES, 10))
    seg = 0
    terms = dense_coefficients(node_t, node_x, node_f, n, seg, z, coef, 5)
    step = (t_hi - t_lo) / n_grid
    for j in range(1, n_grid):
        ti = t_lo + j * step
        moved = False
        while seg < n - 2 and node_t[seg + 1] < ti:
            seg += 1
            moved = True
        if moved:
            terms = dense_coefficients(node_t, node_x, node_f, n, seg, z, coef, 5)
        dense_value(z, coef, terms, ti, xs, 5)
        if xs[4] > th3_max:
            continue
        swing_foot_at(xs, p, work, W_FOOT)  # noqa: F821
        if work[W_FOOT] < x_limit:
            low = min(low, work[W_FOOT + 1] - level)
    return low


# --- Monte Carlo: a walk's step without statistics ----------------------------------------------------------
@kernel
def step_clearance(node_t, node_x, node_f, n, t_lo, t_hi, n_grid, p, settings):
    """``sample_step``'s lowest swing-foot height above the ground under it (its ``min_height``, on
    the same instants from the same interpolant, so equal to it bitwise), without the other
    statistics: the one a walk's outcome needs (the scuff test) [m]."""
    work = np.empty(W_SIZE)
    xs = np.zeros(10)
    min_height = math.inf
    z = np.empty(2 * DENSE_NODES)
    coef = np.empty((2 * DENSE_NODES, 10))
    seg = 0
    terms = dense_coefficients(node_t, node_x, node_f, n, seg, z, coef, 5)
    step = (t_hi - t_lo) / n_grid
    for j in range(1, n_grid):  # sample_step skips both ends of the step for the clearance
        ti = t_lo + j * step
        moved = False
        while seg < n - 2 and node_t[seg + 1] < ti:
            seg += 1
            moved = True
        if moved:
            terms = dense_coefficients(node_t, node_x, node_f, n, seg, z, coef, 5)
        dense_value(z, coef, terms, ti, xs, 5)  # the swing foot's position needs q alone
        swing_foot_at(xs, p, work, W_FOOT)  # noqa: F821
        under = settings[S_BEHIND] if xs[4] > 0.0 else settings[S_LANDING]
        min_height = min(min_height, work[W_FOOT + 1] - under)
    return min_height
