"""Compiled kernels of the passive walker: single support (RK4, heel-strike event) and the impact.

The generated functions of ``arcstudy.model.passive`` (``arcstudy/model/generated/passive.py``,
their ``<name>_into(args..., out)`` flavour) are compiled here; every kernel caches in the directory
keyed by this file, the generated model and numba (``sim.passive_compile.passive_cache_dir``).

State ``x = [th1, th2, dth1, dth2]`` [rad, rad, rad/s, rad/s], ``p`` the parameter vector
(``PassiveParams.vector()``). A classical RK4 with a fixed step: the map it defines is a smooth
function of the initial state (no step-size control switching), which the Newton iteration and the
finite-difference Jacobian of the Poincaré map need; the heel strike is located by regula falsi on
the size of the last step, so it is on the event surface to round-off.
"""

import math

import numpy as np

from ..model.generated import passive as generated
from .compile import njit_cached_in
from .passive_compile import passive_cache_dir

#: numpy's error model: a division by zero gives inf/NaN (the step then fails as data) instead of raising.
kernel = njit_cached_in(passive_cache_dir(), error_model="numpy")

mass_matrix_into = kernel(generated.mass_matrix_into)
bias_into = kernel(generated.bias_into)
com_jacobian_into = kernel(generated.com_jacobian_into)
com_accel_bias_into = kernel(generated.com_accel_bias_into)
hip_jacobian_into = kernel(generated.hip_jacobian_into)
mass_matrix_ext_into = kernel(generated.mass_matrix_ext_into)
contact_jacobians_ext_into = kernel(generated.contact_jacobians_ext_into)

# --- outcomes of integrate_step --------------------------------------------------------------------
OUT_HEEL_STRIKE = 0
OUT_FELL_BACKWARD = 1   # the stance leg stopped and rotates back (dth1 >= 0)
OUT_FELL_FORWARD = 2    # the stance leg passed the fall angle without a heel strike
OUT_LIFT_OFF = 3        # the stance foot's normal force became negative
OUT_TIMEOUT = 4
OUT_FAILED = 5          # non-finite state

# slots of the parameter vector used here
P_RADIUS = 0
P_LEG_LENGTH = 1
P_HIP_MASS = 2
P_LEG_MASS = 3
P_GRAVITY = 6
P_SLOPE = 7


# --- offsets into the work vector (no allocation inside the integration loop) ----------------------
W_D = 0       # mass matrix, 2x2
W_H = 4       # bias, 2
W_K = 6       # RK4 stages, 4 x 4
W_Y = 22      # RK4 stage state, 4
W_F = 26      # accelerations for the normal force, 4
W_J = 30      # CoM Jacobian, 2x2
W_A = 34      # CoM acceleration bias, 2
W_SIZE = 36


@kernel
def accelerations(x, p, work, f):
    """f = [dth1, dth2, ddth1, ddth2] at x (the 2x2 mass matrix solved in closed form)."""
    D = work[W_D:W_D + 4]
    H = work[W_H:W_H + 2]
    mass_matrix_into(x[:2], p, D)
    bias_into(x[:2], x[2:], p, H)
    det = D[0] * D[3] - D[1] * D[2]
    f[0] = x[2]
    f[1] = x[3]
    f[2] = (-D[3] * H[0] + D[1] * H[1]) / det
    f[3] = (D[2] * H[0] - D[0] * H[1]) / det


@kernel
def normal_force(x, p, work):
    """The slope-normal ground force on the stance foot [N]: M (a_G,y + g cos gamma)."""
    f = work[W_F:W_F + 4]
    accelerations(x, p, work, f)
    J = work[W_J:W_J + 4]
    a = work[W_A:W_A + 2]
    com_jacobian_into(x[:2], p, J)
    com_accel_bias_into(x[:2], x[2:], p, a)
    mass = p[P_HIP_MASS] + 2.0 * p[P_LEG_MASS]
    accel_y = J[2] * f[2] + J[3] * f[3] + a[1]
    return mass * (accel_y + p[P_GRAVITY] * math.cos(p[P_SLOPE]))


@kernel
def rk4(x, h, p, work, out):
    """One classical Runge-Kutta step of size h from x into out."""
    k1 = work[W_K:W_K + 4]
    k2 = work[W_K + 4:W_K + 8]
    k3 = work[W_K + 8:W_K + 12]
    k4 = work[W_K + 12:W_K + 16]
    y = work[W_Y:W_Y + 4]
    accelerations(x, p, work, k1)
    for i in range(4):
        y[i] = x[i] + 0.5 * h * k1[i]
    accelerations(y, p, work, k2)
    for i in range(4):
        y[i] = x[i] + 0.5 * h * k2[i]
    accelerations(y, p, work, k3)
    for i in range(4):
        y[i] = x[i] + h * k3[i]
    accelerations(y, p, work, k4)
    for i in range(4):
        out[i] = x[i] + h * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0


@kernel
def integrate_step(x0, p, dt, t_max, fall_angle, out):
    """Single support from x0 until heel strike or a failure.

    The heel strike is the swing foot's lowest point reaching the slope, ``th1 + th2`` crossing
    zero downwards once the stance leg is past the normal (``th1 < 0``): with equal legs the foot
    heights are equal exactly when the legs are symmetric about the normal. The crossing at mid-stance
    (the swing foot passing the stance foot) is the scuffing that compass gaits ignore.

    Returns
    -------
    (outcome, t) : (int, float)
        ``OUT_*`` code and the time at its end [s]; ``out`` holds the final state.
    """
    x = x0.copy()
    y = np.empty(4)
    work = np.empty(W_SIZE)
    t = 0.0
    while True:
        rk4(x, dt, p, work, y)
        if not (math.isfinite(y[0]) and math.isfinite(y[1]) and math.isfinite(y[2]) and math.isfinite(y[3])):
            out[:] = y
            return OUT_FAILED, t
        e0 = x[0] + x[1]
        e1 = y[0] + y[1]
        if y[0] < 0.0 and e0 > 0.0 and e1 <= 0.0:
            # regula falsi (Illinois) on the size of this step
            lo, hi = 0.0, dt
            f_lo, f_hi = e0, e1
            side = 0
            h = dt
            for _ in range(100):
                h = hi - f_hi * (hi - lo) / (f_hi - f_lo)
                rk4(x, h, p, work, y)
                fm = y[0] + y[1]
                if abs(fm) < 1e-15 or hi - lo < 1e-15:
                    break
                if fm > 0.0:
                    lo, f_lo = h, fm
                    if side == -1:
                        f_hi *= 0.5
                    side = -1
                else:
                    hi, f_hi = h, fm
                    if side == 1:
                        f_lo *= 0.5
                    side = 1
            out[:] = y
            return OUT_HEEL_STRIKE, t + h
        t += dt
        x[:] = y
        if x[2] >= 0.0:
            out[:] = x
            return OUT_FELL_BACKWARD, t
        if x[0] < -fall_angle:
            out[:] = x
            return OUT_FELL_FORWARD, t
        if normal_force(x, p, work) < 0.0:
            out[:] = x
            return OUT_LIFT_OFF, t
        if t > t_max:
            out[:] = x
            return OUT_TIMEOUT, t


@kernel
def impact(x, p, out):
    """Heel strike: perfectly inelastic rolling contact of the swing foot, the stance foot released.

    Solves ``De (qe+ - qe-) = J2^T Lambda, J2 qe+ = 0`` in the free-hip coordinates, with J2 the
    velocity of the landing foot's material contact point.

    Parameters
    ----------
    x : array (4,)
        State just before the strike [rad, rad, rad/s, rad/s].
    out : array (8,)
        Filled with the state just after, legs relabelled (the landing leg is the new stance
        leg) [4], the impulse on the landing foot (along, normal to the slope) [N s], the trailing
        foot's normal velocity just after [m/s] and the landing foot's just before [m/s].
    """
    q = x[:2]
    Jh = np.empty(4)
    hip_jacobian_into(q, p, Jh)
    hip = np.zeros(2)  # the impact does not depend on where the hip is, only on the angles
    qe = np.array([hip[0], hip[1], x[0], x[1]])
    dqe = np.array([Jh[0] * x[2] + Jh[1] * x[3], Jh[2] * x[2] + Jh[3] * x[3], x[2], x[3]])
    De = np.empty(16)
    Jc = np.empty(16)
    mass_matrix_ext_into(qe, p, De)
    contact_jacobians_ext_into(qe, p, Jc)
    A = np.zeros((6, 6))
    b = np.zeros(6)
    for i in range(4):
        for j in range(4):
            A[i, j] = De[4 * i + j]
            b[i] += De[4 * i + j] * dqe[j]
        for k in range(2):
            A[i, 4 + k] = -Jc[4 * (2 + k) + i]
            A[4 + k, i] = Jc[4 * (2 + k) + i]
    sol = np.linalg.solve(A, b)
    trailing_vy = 0.0
    landing_vy = 0.0
    for j in range(4):
        trailing_vy += Jc[4 * 1 + j] * sol[j]
        landing_vy += Jc[4 * 3 + j] * dqe[j]
    out[0] = x[1]
    out[1] = x[0]
    out[2] = sol[3]
    out[3] = sol[2]
    out[4] = sol[4]
    out[5] = sol[5]
    out[6] = trailing_vy
    out[7] = landing_vy
