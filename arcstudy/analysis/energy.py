"""What a step's actuation costs: four energy measures of the same joint powers.

Every measure integrates over one step the joint powers ``P_j = q'_j Gamma_j`` [W] of the four
actuators (knee 1, knee 2: prismatic, force times rate; hip 1, hip 2: torque times rate):

- ``total_power``: int |sum_j P_j| dt, the paper's eq. 61. In single support sum_j P_j = dE/dt, so
  this is the total variation of the mechanical energy: one motor's negative work pays for
  another's positive work at no cost.
- ``actuator_abs``: sum_j int |P_j| dt, every actuator paying for the work it does either way.
- ``positive_work``: sum_j int max(P_j, 0) dt - eta sum_j int max(-P_j, 0) dt, the mechanical cost
  of transport of the walking literature (Collins et al. 2005) with eta = 0; a regeneration
  efficiency eta in [0, 1] credits the negative work.
- ``electrical``: one DC motor and transmission per actuator (``Actuator``). The motor turns at
  G q'_j and gives the torque Gamma_j / G (G a gear ratio [-] at the hips, 2 pi / lead [rad/m] at
  the prismatic knees); the transmission passes the power with efficiency eta_t (the motor supplies
  P_j / eta_t when it drives the joint, receives eta_t P_j when driven); the winding dissipates
  (Gamma_j / G)^2 R / k^2 [W] (Joule) whether or not the joint moves, so holding the body's weight
  on a knee costs energy. The electrical power of an actuator is the shaft power plus the Joule
  loss; when it is negative (the motor generates) an efficiency eta_regen of it returns to the
  supply (0: a drive that dumps it in a brake resistor).

The cost of transport of a measure is its work over (M g step length) [-].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: The measures, in the order of the tables' columns: name -> (work column, cost-of-transport column).
MEASURES = {
    "total_power": ("work_total_power", "cot_total_power"),
    "actuator_abs": ("work_actuator_abs", "cot_actuator_abs"),
    "positive_work": ("work_positive", "cot_positive_work"),
    "electrical": ("work_electrical", "cot_electrical"),
}
#: The joints, in the order of ``Gamma`` (knees prismatic [N], hips revolute [N m]).
JOINTS = ("knee1", "knee2", "hip1", "hip2")


@dataclass(frozen=True)
class Actuator:
    """One motor and its transmission.

    Attributes
    ----------
    torque_constant : float
        Motor torque per ampere k [N m / A] (= back-EMF per rad/s [V s]).
    resistance : float
        Winding resistance, terminal to terminal [Ohm].
    ratio : float
        Motor angle per joint coordinate: a gear ratio [rad/rad] for a hip, 2 pi / lead [rad/m]
        for a prismatic knee driven by a screw.
    efficiency : float
        Transmission efficiency eta_t in (0, 1] [-].
    """

    torque_constant: float
    resistance: float
    ratio: float
    efficiency: float = 1.0


@dataclass(frozen=True)
class Actuators:
    """The four actuators (knee 1, knee 2, hip 1, hip 2; the legs are identical) and the drive's
    regeneration efficiency eta_regen in [0, 1] (0: none) [-]."""

    knee: Actuator
    hip: Actuator
    regeneration: float = 0.0

    def per_joint(self) -> tuple[Actuator, ...]:
        return (self.knee, self.knee, self.hip, self.hip)


def smooth_positive(x: np.ndarray, scale: float) -> np.ndarray:
    """max(x, 0), or its smooth stand-in (x + sqrt(x^2 + scale^2)) / 2 when ``scale`` > 0 (larger
    by at most scale / 2) [unit of x]."""
    if scale > 0:
        return 0.5 * (x + np.hypot(x, scale))
    return np.maximum(x, 0.0)


def smooth_abs(x: np.ndarray, scale: float) -> np.ndarray:
    """|x|, or sqrt(x^2 + scale^2) when ``scale`` > 0 [unit of x]."""
    return np.hypot(x, scale) if scale > 0 else np.abs(x)


def electrical_power(joint_power: np.ndarray, torques: np.ndarray, actuators: Actuators,
                     smooth: float = 0.0) -> np.ndarray:
    """Electrical power of each actuator, shaft power plus Joule loss (4, N) [W] (negative: generating).

    ``joint_power`` and ``torques`` are (4, N): P_j [W] and Gamma_j [N or N m]; ``smooth`` > 0
    replaces the transmission's switch between driving and driven by a smooth one [W]."""
    out = np.empty_like(joint_power)
    for j, act in enumerate(actuators.per_joint()):
        p = joint_power[j]
        drive = smooth_positive(p, smooth)
        shaft = drive / act.efficiency + (p - drive) * act.efficiency
        motor_torque = torques[j] / act.ratio
        out[j] = shaft + act.resistance * (motor_torque / act.torque_constant) ** 2
    return out


def work_measures(joint_power: np.ndarray, torques: np.ndarray, integrate, actuators: Actuators | None,
                  regeneration: float = 0.0, smooth: float = 0.0) -> dict:
    """Every measure's work over one step [J].

    Parameters
    ----------
    joint_power, torques : ndarray (4, N)
        P_j = q'_j Gamma_j [W] and Gamma_j [N, N, N m, N m] at the samples of the step.
    integrate : callable
        ``f (N,) -> int f dt`` over the step [unit of f x s].
    actuators : Actuators or None
        The electrical model's motors (None: ``work_electrical`` is NaN).
    regeneration : float
        eta in [0, 1] crediting negative mechanical work in ``work_positive_credited`` [-].
    smooth : float
        > 0: every kink (|.|, max(., 0)) smoothed at this power [W], for an optimiser.

    Returns
    -------
    dict
        ``work_total_power``, ``work_actuator_abs``, ``work_positive``, ``work_negative`` (>= 0,
        sum_j int max(-P_j, 0) dt), ``work_positive_credited`` (positive - eta negative),
        ``work_net`` (int sum_j P_j dt), ``work_electrical`` (NaN without actuators) and the
        per-joint ``work_positive_<joint>``, ``work_negative_<joint>`` [J].
    """
    total = np.sum(joint_power, axis=0)
    positive_j = [integrate(smooth_positive(p, smooth)) for p in joint_power]
    negative_j = [integrate(smooth_positive(-p, smooth)) for p in joint_power]
    out = {
        "work_total_power": integrate(smooth_abs(total, smooth)),
        "work_actuator_abs": float(sum(integrate(smooth_abs(p, smooth)) for p in joint_power)),
        "work_positive": float(sum(positive_j)),
        "work_negative": float(sum(negative_j)),
        "work_net": integrate(total),
    }
    out["work_positive_credited"] = out["work_positive"] - regeneration * out["work_negative"]
    if actuators is None:
        out["work_electrical"] = math.nan
    else:
        pe = electrical_power(joint_power, torques, actuators, smooth)
        eta = actuators.regeneration
        out["work_electrical"] = float(sum(integrate(smooth_positive(p, smooth) - eta * smooth_positive(-p, smooth))
                                           for p in pe))
    for name, wp, wn in zip(JOINTS, positive_j, negative_j):
        out[f"work_positive_{name}"], out[f"work_negative_{name}"] = float(wp), float(wn)
    return out


def measure_work(works: dict, measure: str) -> float:
    """The work [J] of one measure from ``work_measures``' dict (positive_work: credited)."""
    if measure == "positive_work":
        return works["work_positive_credited"]
    return works[MEASURES[measure][0]]


def cost_columns(works: dict, weight: float, step_length: float, measure: str) -> dict:
    """The tables' energy columns from ``work_measures``' dict: every work, every cost of
    transport (work / (M g step length)), ``cost_of_transport`` (the measure in use) and
    ``energy_measure``; ``weight`` = M g [N], ``step_length`` [m]."""
    scale = weight * step_length
    out = {name: float(works[name]) for name in ("work_total_power", "work_actuator_abs", "work_positive",
                                                  "work_negative", "work_electrical")}
    for name, (_, cot) in MEASURES.items():
        out[cot] = measure_work(works, name) / scale
    out["cost_of_transport"] = out[MEASURES[measure][1]]
    out["energy_measure"] = measure
    return out


def sampled_works(t: np.ndarray, joint_rates: np.ndarray, torques: np.ndarray, actuators: Actuators | None,
                  regeneration: float = 0.0) -> dict:
    """``work_measures`` of a sampled motion (a simulated step), by the trapezoid rule in time.

    Parameters
    ----------
    t : ndarray (N,)
        Increasing sample times [s].
    joint_rates, torques : ndarray (4, N)
        q'_j of the actuated coordinates (l1, l2, th1, th2) [m/s, m/s, rad/s, rad/s] and Gamma_j
        [N, N, N m, N m] at the samples.
    """
    t = np.asarray(t, float)
    span = np.diff(t)
    weights = np.zeros(t.size)
    weights[1:] += 0.5 * span
    weights[:-1] += 0.5 * span
    joint_rates, torques = np.asarray(joint_rates, float), np.asarray(torques, float)
    return work_measures(joint_rates * torques, torques, lambda f: float(weights @ f), actuators, regeneration)
