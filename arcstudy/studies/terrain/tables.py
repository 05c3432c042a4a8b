"""The terrain study's tables, declared once (the rough-ground point columns are step_height's).

Imports nothing of the physics, so ``arcstudy --help`` and ``validate`` stay fast.
"""

from __future__ import annotations

from ...declare import Column, Table
from ..quantities import XI, quantity
from ..step_height.tables import POINT as _POINT
from ..step_height.tables import REASON as _REASON

_HEIGHT_STD = quantity("height_std")

#: The falls a walk can end with, counted per point in ``terrain`` (``other``: anything else).
FALLS = ("rocked_back", "lift_off", "fell_forward", "slip", "trip", "scuff", "dig", "off_edge", "no_touchdown",
         "impact_inadmissible", "other")
_PUSH_STD = quantity("push_std")

_FALL_COUNTS = tuple(Column(f"falls_{name}", "int64", "-", f"runs that ended with {name}") for name in FALLS)

TERRAIN = Table("terrain", "Steps to a fall on random ground, per point and roughness", (
    *_POINT,
    _HEIGHT_STD,
    _PUSH_STD,
    Column("mass_std", "float64", "-", "relative standard deviation of the plant's masses, drawn per walk (the "
                                       "controller keeps the nominal model)"),
    Column("sensor_std", "float64", "-", "standard deviation of the offsets on the measured th3 [rad] and rates "
                                         "[m/s, rad/s], drawn per step"),
    Column("torque_limit", "string", "-", "saturation of the plant's actuators: one limit, or knees [N], hips [N m] "
                                          "(empty: none)"),
    Column("distribution", "string", "-", "normal or uniform"),
    Column("runs", "int64", "-", "Monte Carlo walks"),
    Column("max_steps", "int64", "-", "steps after which a walk is censored"),
    Column("falls", "int64", "-", "walks that fell before max_steps"),
    Column("steps_total", "int64", "-", "steps completed without a fall, all walks"),
    Column("mfpt_mc", "float64", "steps", "Monte Carlo MFPT (geometric MLE, censoring included; inf: no fall)"),
    Column("mfpt_mc_low", "float64", "steps", "95 % profile-likelihood interval, low end"),
    Column("mfpt_mc_high", "float64", "steps", "95 % profile-likelihood interval, high end (inf: unbounded)"),
    Column("mfpt_markov", "float64", "steps", "expected steps to the fall of the meshed Markov chain"),
    quantity("lambda2", "largest eigenvalue of the chain's transient block"),
    Column("fall_per_step_markov", "float64", "-", "the chain's fall probability of the first step"),
    Column("markov_note", "string", "-", "why the chain's columns are null although markov is on: a disturbance "
                                         "the chain cannot include (empty otherwise)"),
    Column("gsn", "float64", "1/m", "gait sensitivity norm, indicators xi/xi_c and duration/T_c"),
    Column("gsn_xi", "float64", "1/m", "the GSN's xi part"),
    Column("step_time", "float64", "s", "duration of the cycle's step T_c"),
    quantity("xi_c", "pre-impact xi of the cycle"),
    quantity("delta2", "slope of the analytic Poincaré map"),
    quantity("xi_min", "lower basin edge (pre-impact)"),
    *_FALL_COUNTS,
    Column("mesh_states", "int64", "-", "reachable states of the chain's mesh"),
    quantity("engine", "simulator engine"),
    Column("controller", "string", "-", "how each step's path is chosen: fixed (the designed path), renormalised "
                                        "(re-timed from the post-impact state), event (feedback) or library (gait "
                                        "switching; control:)"),
    Column("information", "string", "-", "what the controller knows: none, proprioceptive or preview (the "
                                         "height of the step it plans)"),
    Column("parameter_low", "float64", "-", "smallest value of the event law's parameter over the walks, in its unit"),
    Column("parameter_high", "float64", "-", "largest value of the event law's parameter over the walks, in its unit"),
    Column("saturated_share", "float64", "-", "share of the walks' steps whose parameter was clipped to its "
                                              "feasible range"),
    *(quantity(name, f"with a control: section, the walks' {what} per completed step (else null)")
      for name, what in (("work_total_power", "int |sum_j P_j| dt (eq. 61)"),
                         ("work_actuator_abs", "sum_j int |P_j| dt"),
                         ("work_positive", "positive actuator work sum_j int max(P_j, 0) dt"),
                         ("work_negative", "negative actuator work sum_j int max(-P_j, 0) dt"),
                         ("work_electrical", "electrical energy (the default motors of actuators:)"))),
    *(quantity(name, f"with a control: section, the walks' {what} over M g times the distance walked (else null)")
      for name, what in (("cot_total_power", "work_total_power"), ("cot_actuator_abs", "work_actuator_abs"),
                         ("cot_positive_work", "positive work (no regeneration)"),
                         ("cot_electrical", "electrical energy"))),
    quantity("cost_of_transport", "with a control: section, the walks' cost of transport of energy_measure "
                                  "(positive_work) (else null)"),
    quantity("energy_measure", "with a control: section, the measure cost_of_transport is (else null)"),
    _REASON,
))

TERRAIN_RUNS = Table("terrain_runs", "One Monte Carlo walk on random ground", (
    *_POINT,
    _HEIGHT_STD,
    _PUSH_STD,
    Column("controller", "string", "-", "with a list of controllers in control:, the one of this row (else null)"),
    Column("information", "string", "-", "with a list of controllers in control:, what it knows (else null)"),
    quantity("run", "index of the walk (its random stream is (seed, point, roughness, run))"),
    quantity("steps", "steps completed without a fall"),
    Column("failure", "string", "-", "the fall that ended the walk, ok if censored"),
    Column("censored", "bool", "-", "the walk reached max_steps"),
    Column("scuff_depth", "float64", "m", "deepest graze of the swing foot in the step that ended the walk, when "
                                          "it is a scuff (0 otherwise)"),
    Column("scuff_duration", "float64", "s", "how long that graze lasted (0 when the fall is not a scuff)"),
    _REASON,
))

TERRAIN_SURVIVAL = Table("terrain_survival", "P(no fall in the first k steps)", (
    *_POINT,
    _HEIGHT_STD,
    _PUSH_STD,
    Column("controller", "string", "-", "with a list of controllers in control:, the one of this row (else null)"),
    Column("information", "string", "-", "with a list of controllers in control:, what it knows (else null)"),
    quantity("step", "k"),
    Column("survival_mc", "float64", "-", "Kaplan-Meier estimate from the walks"),
    Column("survival_markov", "float64", "-", "the Markov chain's"),
))

TERRAIN_STEPS = Table("terrain_steps", "One step of a Monte Carlo walk (written with terrain.record: true)", (
    *_POINT,
    _HEIGHT_STD,
    _PUSH_STD,
    quantity("run", "index of the walk"),
    quantity("step", "index of the step in the walk"),
    quantity("ground_height", "height of the level the step lands on, relative to its stance ground"),
    Column("xi_pre", "float64", XI, "xi just before the step's impact"),
    quantity("duration", "duration of the step"),
    quantity("step_status", "ok, or the fall that ended the walk in this step"),
))

POLICY = Table("policy", "One state of a gait library's controlled Markov chain and the gait its policy takes "
               "(written with control.library)", (
    *_POINT,
    _HEIGHT_STD,
    Column("information", "string", "-", "proprioceptive or preview"),
    Column("gait_before", "string", "-", "the library gait of the step that ended in this state"),
    Column("xi", "float64", XI, "pre-impact xi of the state (a mesh node)"),
    Column("height", "float64", "m", "level the state's step landed on, relative to its stance foot's ground"),
    Column("next_height", "float64", "m", "preview: the node of the next step's height the choice is for; else NaN"),
    Column("gait", "string", "-", "the library gait the policy takes for the next step"),
    Column("mfpt", "float64", "steps", "expected steps to the fall from the state under the policy (the chain's)"),
    Column("mfpt_fixed", "float64", "steps", "the same when the library's first (fixed) gait is always taken"),
    _REASON,
))

TABLES: tuple[Table, ...] = (TERRAIN, TERRAIN_RUNS, TERRAIN_SURVIVAL, TERRAIN_STEPS, POLICY)
