"""What a cyclic step asks of the robot and the ground, evaluated along the path without simulating.

On the constraint surface every quantity of the motion follows from xi(th3) (``analysis.cycle``):
the ground reaction R = a + b xi (eq. 60), the joint torques (eq. 22), the actuator power and the
swing foot's height. ``stance_limits`` evaluates them all at once on a grid of th3 for one
pre-impact xi, vectorised over the grid, so that a gait optimiser can constrain them pointwise and
a stability study can report them.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial import chebyshev as C

from ..control.reference import ReferencePath
from ..model.biped import Biped
from .energy import cost_columns, work_measures
from .cycle import PathProfile, ground_reaction_coefficients, path_profile, speeds
from .poincare import PoincareMap, path_quantities, spectral_operators
from .speed import step_length

#: The swing foot's clearance is the minimum height over th3 in [0.8 th3_f, 0.8 th3_i]: the middle
#: of the step, away from lift-off and touchdown where the foot is on the ground by design.
CLEARANCE_WINDOW = 0.8


@dataclass
class StanceLimits:
    """Along-path demands of one step (grids run from th3_i down to th3_f).

    Attributes
    ----------
    th3 : ndarray (N,)
        Stance-leg angle [rad].
    xi : ndarray (N,)
        xi(th3) over the step [(kg m^2/s)^2].
    reaction : ndarray (2, N)
        Stance-foot ground reaction (R_x, R_y) [N].
    torques : ndarray (4, N)
        Joint torques (knee 1, knee 2, hip 1, hip 2) [N, N, N m, N m] (the knees are prismatic).
    power : ndarray (N,)
        Actuator power q'^T B Gamma [W].
    joint_power : ndarray (4, N)
        Each actuator's power q'_j Gamma_j (knee 1, knee 2, hip 1, hip 2) [W].
    dt_weights : ndarray (N,)
        Quadrature weights in time: int f dt = dt_weights @ f over the step [s].
    th3_clearance, swing_height : ndarray (C,)
        Swing-foot height over the clearance window [rad, m].
    weight : float
        M g [N].
    duration, step_length, speed : float
        Step duration [s], advance of the contact point per step [m], average walking speed [m/s].
    work_abs, work_net : float
        int |power| dt and int power dt over the step [J].
    torque_squared : float
        int sum_j Gamma_j^2 dt over the step [N^2 m^2 s].
    """

    th3: np.ndarray
    xi: np.ndarray
    reaction: np.ndarray
    torques: np.ndarray
    power: np.ndarray
    joint_power: np.ndarray
    dt_weights: np.ndarray
    th3_clearance: np.ndarray
    swing_height: np.ndarray
    weight: float
    duration: float
    step_length: float
    speed: float
    work_abs: float
    work_net: float
    torque_squared: float

    @property
    def friction_ratio(self) -> float:
        """max |R_x| / R_y over the step [-] (inf if R_y <= 0 somewhere)."""
        rx, ry = self.reaction
        if np.any(ry <= 0):
            return float("inf")
        return float(np.max(np.abs(rx) / ry))

    @property
    def normal_force(self) -> float:
        """min R_y / (M g) over the step [-]."""
        return float(np.min(self.reaction[1]) / self.weight)

    @property
    def clearance(self) -> float:
        """Minimum swing-foot height over the clearance window [m]."""
        return float(np.min(self.swing_height))

    @property
    def max_torques(self) -> np.ndarray:
        """max |Gamma_j| over the step, per joint [N, N, N m, N m]."""
        return np.max(np.abs(self.torques), axis=1)

    @property
    def cost_of_transport(self) -> float:
        """work_abs / (M g step_length) [-]."""
        return self.work_abs / (self.weight * self.step_length)

    @property
    def cost_of_transport_net(self) -> float:
        """work_net / (M g step_length) [-]."""
        return self.work_net / (self.weight * self.step_length)

    def works(self, actuators=None, regeneration: float = 0.0, smooth: float = 0.0) -> dict:
        """Every energy measure's work over the step (``analysis.energy.work_measures``) [J];
        ``work_total_power`` and ``work_net`` are this step's ``work_abs`` and ``work_net`` (the
        same integrals, by the grid's own rule, smoothed as ``stance_limits`` was asked to)."""
        out = work_measures(self.joint_power, self.torques, lambda f: float(self.dt_weights @ f), actuators,
                            regeneration, smooth)
        out.update(work_total_power=self.work_abs, work_net=self.work_net)
        return out


@lru_cache(maxsize=4)
def _node_operators(nodes: int):
    """Chebyshev nodes on x in [-1, 1] (x = +1 is th3_i), the first and second differentiation
    matrices at them (d/dx) and the quadrature row giving int_{-1}^{1} of the interpolant."""
    ops = spectral_operators(nodes, 2)
    x, to_coeffs = ops["x"], ops["to_coeffs"]
    eye = np.eye(nodes)
    d1 = np.array([C.chebder(eye[:, j]) for j in range(nodes)]).T
    d2 = np.array([C.chebder(eye[:, j], 2) for j in range(nodes)]).T
    D1 = C.chebvander(x, nodes - 2) @ d1 @ to_coeffs
    D2 = C.chebvander(x, nodes - 3) @ d2 @ to_coeffs
    return x, D1, D2, -ops["int_end"]


def node_profile(biped: Biped, path: ReferencePath, pm: PoincareMap) -> tuple[PathProfile, np.ndarray]:
    """The path's functions at the map's Chebyshev nodes (no interpolation: derivatives by the
    differentiation matrices, delta_ss and V from the map's own node values), and the quadrature
    weights over th3 in [th3_f, th3_i]."""
    nodes = len(pm.zd.values["G"])
    x, D1, D2, quad = _node_operators(nodes)
    half = 0.5 * (path.th3_i - path.th3_f)
    th3 = 0.5 * (path.th3_i + path.th3_f) + half * x
    pq = path_quantities(biped, path, th3)
    G, W = pm.zd.values["G"], pm.zd.values["W"]
    prof = PathProfile(
        th3=th3, I_sigma=pq["I_sigma"], dI_sigma=D1 @ pq["I_sigma"] / half,
        y_g=pq["y_G"], dy_g=pq["dy_G"], d2y_g=D2 @ pq["y_G"] / half ** 2,
        x_g=pq["x_G"], dx_g=D1 @ pq["x_G"] / half, d2x_g=D2 @ pq["x_G"] / half ** 2,
        K1=pq["K1"], K2=pq["K2"], delta_ss=np.exp(G), V=np.exp(2.0 * G) * W)
    return prof, half * quad


def stance_limits(biped: Biped, path: ReferencePath, pm: PoincareMap, xi_pre: float,
                  points: int = 401, clearance_points: int = 41, grid: str = "uniform",
                  smooth_power: float = 0.0) -> StanceLimits:
    """Evaluate the step after an impact from pre-impact ``xi_pre`` [(kg m^2/s)^2] along the path.

    Parameters
    ----------
    points : int
        th3 samples of the uniform grid (trapezoid integrals, as the energy study) [-].
    clearance_points : int
        Swing-foot heights sampled over the clearance window [-].
    grid : {"uniform", "chebyshev"}
        ``"chebyshev"`` evaluates at the map's own Chebyshev nodes and integrates spectrally: about
        3x faster and smooth in the design parameters (what the optimiser uses); ``points`` is
        then ignored.
    smooth_power : float
        When > 0, ``work_abs`` integrates sqrt(power^2 + smooth_power^2) instead of |power|: a
        smooth stand-in (larger by at most smooth_power x duration) an optimiser can differentiate
        where the power changes sign [W].

    Raises
    ------
    ValueError
        When xi(th3) reaches zero: the step is not completed from this xi.
    """
    if grid == "chebyshev":
        prof, weights = node_profile(biped, path, pm)

        def integrate(f):
            return float(weights @ f)
    else:
        prof = path_profile(biped, path, pm, points)
        span = -np.diff(prof.th3)  # the grid runs from th3_i down: positive spacings
        weights = np.zeros(prof.th3.size)  # the trapezoid rule as weights (dt_weights)
        weights[1:] += 0.5 * span
        weights[:-1] += 0.5 * span

        def integrate(f):
            return float(np.sum(0.5 * (f[1:] + f[:-1]) * span))
    xi = prof.delta_ss ** 2 * pm.delta_sigma ** 2 * xi_pre + prof.V
    if np.any(xi <= 0):
        raise ValueError("the step is not completed from this xi")
    M, g = biped.total_mass, biped.robot.gravity
    (ax, bx), (ay, by) = ground_reaction_coefficients(prof, M, g)
    reaction = np.array([ax + bx * xi, ay + by * xi])

    w, ddth3, w2 = speeds(prof, xi)
    th3 = prof.th3
    q = path.q(th3)
    c = path.dq_dth3(th3)
    dq = c * w
    ddq = c * ddth3 + path.d2q_dth3(th3) * w2
    D = np.array(biped.gen.mass_matrix_vec(q, biped.p)).reshape(5, 5, th3.size)
    H = np.array(biped.gen.bias_vec(q, dq, biped.p))
    torques = np.einsum("ijn,jn->in", D[:4], ddq) + H[:4]
    joint_power = dq[:4] * torques
    power = np.sum(joint_power, axis=0)
    dt_dth3 = 1.0 / np.abs(w)  # th3 decreases: dt = -dth3 / th3' > 0

    duration = integrate(dt_dth3)
    length = step_length(biped, path)
    th3_c = np.linspace(CLEARANCE_WINDOW * path.th3_i, CLEARANCE_WINDOW * path.th3_f, clearance_points)
    height = np.asarray(biped.gen.swing_foot_vec(path.q(th3_c), biped.p)[1], float)
    return StanceLimits(
        th3=th3, xi=xi, reaction=reaction, torques=torques, power=power, joint_power=joint_power,
        dt_weights=weights * dt_dth3, th3_clearance=th3_c,
        swing_height=height, weight=M * g, duration=duration, step_length=length,
        speed=length / duration,
        work_abs=integrate((np.hypot(power, smooth_power) if smooth_power > 0 else np.abs(power)) * dt_dth3),
        work_net=integrate(power * dt_dth3),
        torque_squared=integrate(np.sum(torques ** 2, axis=0) * dt_dth3))


def cycle_energy(biped: Biped, path: ReferencePath, pm: PoincareMap, xi_pre: float, points: int = 4001,
                 measure: str = "total_power", actuators=None, regeneration: float = 0.0):
    """Actuator work over one step that starts after an impact from pre-impact ``xi_pre``.

    Returns a dict: ``work_abs`` = int |q'^T B Gamma| dt (the paper's "consumed" energy, eq. 61
    with absolute power), ``work_net`` = int q'^T B Gamma dt [J], ``duration`` [s],
    ``step_length`` [m] (advance of the contact point per step), ``speed`` [m/s],
    ``cost_of_transport_net`` [-], and every energy measure's work and cost of transport
    (``analysis.energy.cost_columns``: ``cost_of_transport`` is ``measure``'s, named in
    ``energy_measure``; the default ``total_power`` is work_abs / (M g step_length)).
    """
    lim = stance_limits(biped, path, pm, xi_pre, points=points, clearance_points=2)
    out = {
        "work_abs": lim.work_abs, "work_net": lim.work_net, "duration": lim.duration,
        "step_length": lim.step_length, "speed": lim.speed,
        "cost_of_transport_net": lim.cost_of_transport_net,
    }
    out.update(cost_columns(lim.works(actuators, regeneration), lim.weight, lim.step_length, measure))
    if measure == "total_power":  # the paper's figure: the same number as before, bit for bit
        out["cost_of_transport"] = out["cot_total_power"] = lim.cost_of_transport
    return out
