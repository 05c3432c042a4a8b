"""Declarations of the energy measures' columns (issue 20), in one place: the energy, optimize and
simulation tables take them from here (no physics imported).

Definitions: ``arcstudy.analysis.energy`` and docs/model.md §6.
"""

from __future__ import annotations

from ..declare import Column

JOINTS = ("knee1", "knee2", "hip1", "hip2")
_JOINT_NAMES = {"knee1": "stance knee", "knee2": "swing knee", "hip1": "stance hip", "hip2": "swing hip"}

#: Every measure's work and cost of transport, and the measure ``cost_of_transport`` is.
ENERGY_MEASURE_COLUMNS = (
    Column("work_total_power", "float64", "J", "int |sum_j P_j| dt over the step: the paper's eq. 61 (Fig. 12)"),
    Column("work_actuator_abs", "float64", "J", "sum_j int |P_j| dt over the step: every actuator pays for its work either way"),
    Column("work_positive", "float64", "J", "sum_j int max(P_j, 0) dt over the step: positive actuator work"),
    Column("work_negative", "float64", "J", "sum_j int max(-P_j, 0) dt over the step: negative actuator work (>= 0)"),
    Column("work_electrical", "float64", "J", "electrical energy the motors draw over the step (Joule losses, "
                                              "transmission, regeneration; the actuators' model)"),
    Column("cot_total_power", "float64", "-", "work_total_power / (M g step length): the paper's measure"),
    Column("cot_actuator_abs", "float64", "-", "work_actuator_abs / (M g step length)"),
    Column("cot_positive_work", "float64", "-", "(work_positive - regeneration x work_negative) / (M g step length)"),
    Column("cot_electrical", "float64", "-", "work_electrical / (M g step length)"),
    Column("energy_measure", "string", "-", "the measure cost_of_transport is: total_power | actuator_abs | "
                                            "positive_work | electrical"),
)

#: Per actuator, the positive and the negative work over the step.
JOINT_WORK_COLUMNS = tuple(
    Column(f"work_{sign}_{joint}", "float64", "J", f"int max({'' if sign == 'positive' else '-'}P, 0) dt of the "
                                                   f"{_JOINT_NAMES[joint]} over the step")
    for joint in JOINTS for sign in ("positive", "negative"))

COST_OF_TRANSPORT = Column("cost_of_transport", "float64", "-",
                           "work of the measure in use (energy_measure) / (M g step length)")


def prefixed(columns, prefix: str, what: str) -> tuple:
    """The columns renamed ``prefix + name``, their descriptions led by ``what``."""
    return tuple(Column(prefix + c.name, c.dtype, c.unit, f"{what}: {c.description}") for c in columns)


#: The other quantities issue 20's tables share (optimize, optimize_front, decision, terrain):
#: registered in ``studies.quantities`` with the energy measures above.
SHARED_COLUMNS = (
    Column("basin_width", "float64", "-", "(xi_max - xi_min) / xi_c: relative width of the basin"),
    Column("converged", "bool", "-", "the solver reported success"),
    Column("iterations", "int64", "-", "solver iterations"),
    Column("active_constraints", "string", "-", "constraints (and bounds) active at the optimum"),
    Column("max_violation", "float64", "-", "largest constraint violation (scaled) at the optimum"),
    Column("seconds", "float64", "s", "wall time of the optimisation"),
    Column("required_mfpt", "float64", "steps", "the MFPT the gait was required to reach (optimize.require.mfpt)"),
    Column("mfpt_markov", "float64", "steps", "expected steps to a fall by a Markov chain of the step map"),
    Column("mfpt_mc", "float64", "steps", "Monte Carlo MFPT (geometric MLE, censoring included; inf: no fall)"),
    Column("mfpt_mc_low", "float64", "steps", "95 % profile-likelihood interval of mfpt_mc, low end"),
    Column("mfpt_mc_high", "float64", "steps", "95 % profile-likelihood interval of mfpt_mc, high end (inf: unbounded)"),
)

#: Every quantity declared here, for ``studies.quantities``.
ISSUE20_QUANTITIES = (*ENERGY_MEASURE_COLUMNS, *JOINT_WORK_COLUMNS, *SHARED_COLUMNS)
