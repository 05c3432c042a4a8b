"""The biped's closed loop under the tracking law (eqs. 17, 21, 22), the stance foot's ground
reaction and the event functions of a single-support phase, as compiled kernels."""

import math

import numpy as np

from .layout import (
    EV_BEYOND_RANGE,
    EV_LIFT_OFF,
    EV_ROCKED_BACK,
    EV_SLIP,
    EV_TOUCHDOWN,
    K_LIMIT,
    K_MODE,
    K_MODEL,
    K_NOISE,
    P_RADIUS,
    S_FRICTION,
    S_GRAVITY,
    S_LANDING,
    S_MASS,
    S_TH3_GUARD,
    TH3_LIMIT,
    W_A,
    W_CQ,
    W_D,
    W_E,
    W_FM,
    W_FOOT,
    W_H,
    W_J,
    W_L,
    W_R,
    W_RHS,
    W_SJ,
    W_TAU,
    W_TRIG,
    W_TRIG_BASE,
    W_SIZE,
    W_VQ,
    W_XM,
    W_Z,
)
from .model import (
    com_terms_at,
    event_terms_at,
    hip_jacobian_at,
    mass_matrix_at,
    momentum_row_at,
    plant_terms_at,
    swing_foot_at,
    swing_foot_jacobian_at,
    TRIG_ANGLES,
    plant_terms_trig_at,
    zero_dynamics_row_trig_at,
)
from .dop853 import hermite_bounds
from .jit import adapter, kernel, leaf


@adapter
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


@adapter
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


#: ``cached_sincos``: how far an angle may be from the cached one [rad] for its sine and cosine to
#: come from the cached pair and the Taylor series of the difference (to degree 9 and 10 here: the
#: next terms are below 1e-20), instead of from ``math.sin`` and ``math.cos``.
TRIG_STEP = 0.0625

if TRIG_ANGLES != ("th3", "th1 - th3", "-th1 + th2 + th3"):  # pragma: no cover - a derivation change
    raise ImportError(f"the generated *_trig_at functions take sines and cosines of {TRIG_ANGLES}, "
                      "not of the angles cached_trig computes")


@adapter
def cached_sincos(a, work, k):
    """The sine and cosine of the angle a into ``work[W_TRIG + 2 k:]``, from the cache of angle
    k (``work[W_TRIG_BASE + 3 k:]``: the angle b last computed, sin b, cos b).

    Within TRIG_STEP of b, by the angle-sum formulae with d = a - b, sin d and cos d - 1 from
    their Taylor series: a few products instead of ``math.sin`` and ``math.cos`` (~10 ns an angle,
    together a quarter of a right-hand side; the stages of one integration step are a few
    milliradians apart). Else (or without a cache: NaN) they are computed and become the cache. Each value is
    within ~2 ulp of sin a, cos a (the libm's within 1), so results move at round-off (D451);
    a ``new_work`` vector starts without a cache, so a kernel's results do not depend on what
    ran before it."""
    base = W_TRIG_BASE + 3 * k
    d = a - work[base]
    if abs(d) <= TRIG_STEP:
        sb = work[base + 1]
        cb = work[base + 2]
        d2 = d * d
        sd = d + d * d2 * (-1.0 / 6.0 + d2 * (1.0 / 120.0 + d2 * (-1.0 / 5040.0 + d2 * (1.0 / 362880.0))))
        cm = d2 * (-0.5 + d2 * (1.0 / 24.0 + d2 * (-1.0 / 720.0 + d2 * (1.0 / 40320.0 - d2 * (1.0 / 3628800.0)))))
        work[W_TRIG + 2 * k] = sb + (sb * cm + cb * sd)
        work[W_TRIG + 2 * k + 1] = cb + (cb * cm - sb * sd)
        return
    sa = math.sin(a)
    ca = math.cos(a)
    work[base] = a
    work[base + 1] = sa
    work[base + 2] = ca
    work[W_TRIG + 2 * k] = sa
    work[W_TRIG + 2 * k + 1] = ca


@adapter
def cached_trig(x, work):
    """The sines and cosines of the generated model's angles at x (``model.TRIG_ANGLES``: th3,
    th1 - th3, th2 - th1 + th3) into ``work[W_TRIG:]``, by ``cached_sincos``: what the generated
    ``*_trig_at`` functions read."""
    cached_sincos(x[4], work, 0)
    cached_sincos(x[2] - x[4], work, 1)
    cached_sincos(-x[2] + x[3] + x[4], work, 2)


@adapter
def zero_dynamics_row_cached(x, p, work):
    """``zero_dynamics_row_at(x, p, work, W_Z)`` with its sines and cosines from ``cached_trig``
    (the generated ``zero_dynamics_row_trig_at``: the same expressions, the same order)."""
    cached_trig(x, work)
    zero_dynamics_row_trig_at(x, p, work, W_Z, work, W_TRIG)


@adapter
def plant_terms_cached(x, p, work):
    """``plant_terms_at(x, p, work, W_D)`` (D and H) with its sines and cosines from
    ``cached_trig``."""
    cached_trig(x, work)
    plant_terms_trig_at(x, p, work, W_D, work, W_TRIG)


@kernel
def new_work():
    """A work vector for the kernels (``W_*``), its sine and cosine cache empty (NaN)."""
    work = np.empty(W_SIZE)
    for i in range(9):
        work[W_TRIG_BASE + i] = math.nan
    return work


@leaf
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
    zero_dynamics_row_cached(x, p, work)
    tracking_terms(x, coeffs, kp, kd, work)
    tracked_accelerations(work, W_Z, W_Z + 5, f)
    for i in range(5):
        f[i] = x[5 + i]


@leaf
def closed_loop(x, p, coeffs, kp, kd, torque_free, work, f):
    """f = [q', q''] of the closed loop at x; leaves D, H, the torques and e in ``work``.

    The controller is ``TrackingController.torques`` (eqs. 17, 21, 22). With torques, q'' is the
    one the tracking law imposes (``tracked_accelerations``, with D's last row) and the torques are
    Gamma_i = D_i q'' + H_i; torque-free, the plant ``D q'' = -H`` is solved by a Cholesky
    factorisation (D is symmetric positive definite).
    """
    plant_terms_cached(x, p, work)  # D and H in one call (W_H = W_D + 25), their shared sines and cosines once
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


@leaf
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


@leaf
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
        zero_dynamics_row_cached(x, p, work)
        tracking_terms(x, coeffs, kp, kd, work)
        tracked_accelerations(work, W_Z, W_Z + 5, f)
        plant_terms_at(x, p, work, W_D)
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
        plant_terms_at(x, p, work, W_D)
    for i in range(4):
        work[W_RHS + i] = work[W_TAU + i] - work[W_H + i]
    work[W_RHS + 4] = -work[W_H + 4]
    plant_solve(work, f)


@leaf
def apply_push(x, p, impulse, work, dv):
    """A horizontal impulse ``impulse`` [N s] at the hip, applied to the state x in place:
    q' += D^-1 J_x^T P, J_x the hip's horizontal row of its Jacobian. The stance foot's rolling
    contact is built into the coordinates, so it holds through the push (its impulse is the one the
    constraint takes). The trailing foot touches the ground at the step's start: where the push
    would drive it into the ground (J_n q' < 0, J_n the vertical row of the swing foot's Jacobian),
    the ground takes a normal impulse there too, lambda = -J_n q' / (J_n D^-1 J_n^T) >= 0, which
    stops it vertically (a unilateral, frictionless contact: q' += D^-1 J_n^T lambda); where it
    rises it takes none. ``dv`` is scratch (10)."""
    mass_matrix_at(x, p, work, W_D)
    hip_jacobian_at(x, p, work, W_SJ)
    for i in range(5):
        work[W_RHS + i] = work[W_SJ + i] * impulse
    plant_solve(work, dv)
    for i in range(5):
        x[5 + i] += dv[5 + i]
    swing_foot_jacobian_at(x, p, work, W_SJ)
    vn = 0.0
    for i in range(5):
        vn += work[W_SJ + 5 + i] * x[5 + i]
    if vn < 0.0:
        for i in range(5):
            work[W_RHS + i] = work[W_SJ + 5 + i]
        plant_solve(work, dv)
        s = 0.0
        for i in range(5):
            s += work[W_SJ + 5 + i] * dv[5 + i]
        lam = -vn / s
        for i in range(5):
            x[5 + i] += lam * dv[5 + i]


@adapter
def ground_reaction(x, f, p, mass, gravity, work):
    """Stance-foot reaction (R_x, R_y) = M (x_G'', y_G'' + g) [N] into work[W_R:W_R+2] (eq. 60)."""
    com_terms_at(x, p, work, W_J)  # the CoM's Jacobian and acceleration bias (W_A = W_J + 10) at once
    reaction_from_terms(f, mass, gravity, work)


@adapter
def reaction_from_terms(f, mass, gravity, work):
    """``ground_reaction`` from the CoM's Jacobian and acceleration bias already in ``work``."""
    ax = work[W_A]
    ay = work[W_A + 1]
    for k in range(5):
        ax += work[W_J + k] * f[5 + k]
        ay += work[W_J + 5 + k] * f[5 + k]
    work[W_R] = mass * ax
    work[W_R + 1] = mass * (ay + gravity)


@leaf
def event_values(phase, x, f, p, settings, work, g):
    """The five event functions at (x, f) into g (disabled ones are held at +1).

    0 th3' (rocked_back, upward), 1 R_y (lift_off), 2 mu R_y - |R_x| (slip), 3 phase 0: th3 minus
    the guard angle / phase 1: swing-foot height above the landing level (touchdown),
    4 TH3_LIMIT - |th3| (beyond the range), 5 phase 1: the swing foot's vertical speed (upward:
    a lowest point above the landing level).
    """
    if phase == 0:
        ground_reaction(x, f, p, settings[S_MASS], settings[S_GRAVITY], work)
    else:  # the swing foot's terms too, from one generated call (W_J, W_A, W_FOOT, W_SJ in a row)
        event_terms_at(x, p, work, W_J)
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
    g[4] = TH3_LIMIT - abs(x[4])


@leaf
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
        return TH3_LIMIT - abs(x[4])
    if k == EV_TOUCHDOWN:
        if phase == 0:
            return x[4] - settings[S_TH3_GUARD]
        swing_foot_at(x, p, work, W_FOOT)
        return work[W_FOOT + 1] - settings[S_LANDING]
    if phase == 0:  # EV_FOOT_RISES
        return 1.0
    swing_foot_jacobian_at(x, p, work, W_SJ)
    vy = 0.0
    for j in range(5):
        vy += work[W_SJ + 5 + j] * x[5 + j]
    return vy


@adapter
def closed_loop_rhs(t, x, args, f):
    """The closed loop as ``dop853.integrator``'s right-hand side: ``accelerations`` at x, with
    ``args = (p, coeffs, kp, kd, torque_free, settings, work)`` (autonomous: t unused)."""
    accelerations(x, args[0], args[1], args[2], args[3], args[4], args[6], f)


@adapter
def closed_loop_event(k, phase, t, x, f, args, g):
    """``event_value`` as ``dop853.integrator``'s event function (``args`` as ``closed_loop_rhs``)."""
    return event_value(k, phase, x, f, args[0], args[5], args[6], g)


@adapter
def event_uses_derivative(k):
    """Whether event k reads q'' (the contact forces: lift-off and slip)."""
    return k == EV_LIFT_OFF or k == EV_SLIP


@leaf
def contact_margins(x, f, p, settings, work):
    """(R_y, mu R_y - |R_x|) at (x, f) [N]: the normal force and the friction cone's margin (+1
    with infinite friction), event functions 1 and 2 of ``event_values``."""
    ground_reaction(x, f, p, settings[S_MASS], settings[S_GRAVITY], work)
    rx = work[W_R]
    ry = work[W_R + 1]
    mu = settings[S_FRICTION]
    return ry, (mu * ry - abs(rx) if math.isfinite(mu) else 1.0)


@leaf
def com_lengths(l1, l2, p):
    """The CoM in its trigonometric form: (La, dLa/dl1, Lb, dLb/dl2, Lc) [m] at the knee lengths
    l1, l2, with x_G = -R th3 - La sin th3 + Lb sin phi2 - Lc sin phi1 and
    y_G = R + La cos th3 - Lb cos phi2 - Lc cos phi1 (phi1 = th1 - th3, the torso; phi2 =
    th2 - th1 + th3, the swing leg): the generated ``com`` collected by angle, which a test checks.
    The lengths are M-weighted: La the stance leg's (affine in l1), Lb the swing leg's (affine in
    l2), Lc the torso's."""
    radius, torso_mass, _, torso_com, thigh_mass, _, thigh_com, shank_mass, _, shank_com, _ = p
    m = 2.0 * shank_mass + 2.0 * thigh_mass + torso_mass
    ka = (m - shank_mass) / m
    kb = shank_mass / m
    la = ka * l1 + (shank_mass * shank_com - thigh_mass * thigh_com) / m - radius
    lb = kb * l2 + (thigh_mass * thigh_com - shank_mass * shank_com) / m
    return la, ka, lb, kb, torso_mass * torso_com / m


@leaf
def _term_jerk(size, l1, l2, l3, p1, p2, p3):
    """A bound on the third time derivative of L u(phi), u a sine or a cosine, from bounds on |L|
    (``size``), on its derivatives (``l1``..``l3``) and on phi's (``p1``..``p3``): Leibniz's rule
    and the chain rule with |u^(k)| <= 1."""
    return (l3 + 3.0 * l2 * p1 + 3.0 * l1 * (p2 + p1 * p1)
            + size * (p3 + 3.0 * p1 * p2 + p1 * p1 * p1))


@leaf
def com_jerk_bounds(y, f, y_new, f_new, h, p):
    """Bounds on |d3 x_G / dt3| and |d3 y_G / dt3| [m s^-3] along the quintic Hermite of a step
    of length h (``dop853.hermite``: q, q', q'' at its ends from y, f and y_new, f_new). The
    contact forces on the interpolant, M (x_G'', y_G'' + g) (``contact_dips``' samples: q'' there
    is the quintic's own), change by at most M times these per second along the step.

    From the CoM in its trigonometric form (``com_lengths``), each term bounded by ``_term_jerk``
    from ``hermite_bounds`` of its length and its angle."""
    la, ka, lb, kb, lc = com_lengths(y[0], y[1], p)
    la = abs(la)
    lb = abs(lb)
    lc = abs(lc)
    ka = abs(ka)
    kb = abs(kb)
    dl1, vl1, al1, jl1 = hermite_bounds(y[0], y_new[0], y[5], y_new[5], f[5], f_new[5], h)
    dl2, vl2, al2, jl2 = hermite_bounds(y[1], y_new[1], y[6], y_new[6], f[6], f_new[6], h)
    _, v3, a3, j3 = hermite_bounds(y[4], y_new[4], y[9], y_new[9], f[9], f_new[9], h)
    _, v1, a1, j1 = hermite_bounds(y[2] - y[4], y_new[2] - y_new[4], y[7] - y[9], y_new[7] - y_new[9],
                                   f[7] - f[9], f_new[7] - f_new[9], h)
    _, v2, a2, j2 = hermite_bounds(y[3] - y[2] + y[4], y_new[3] - y_new[2] + y_new[4],
                                   y[8] - y[7] + y[9], y_new[8] - y_new[7] + y_new[9],
                                   f[8] - f[7] + f[9], f_new[8] - f_new[7] + f_new[9], h)
    trig = (_term_jerk(la + ka * dl1, ka * vl1, ka * al1, ka * jl1, v3, a3, j3)
            + _term_jerk(lb + kb * dl2, kb * vl2, kb * al2, kb * jl2, v2, a2, j2)
            + _term_jerk(lc, 0.0, 0.0, 0.0, v1, a1, j1))
    return abs(p[P_RADIUS]) * j3 + trig, trig


@leaf
def momentum_xi(x, p, work):
    """xi = sigma^2 / 2 at x, sigma = S(q) q' the angular momentum about the contact point."""
    momentum_row_at(x, p, work, 0)
    s = 0.0
    for i in range(5):
        s += work[i] * x[5 + i]
    return 0.5 * s * s
