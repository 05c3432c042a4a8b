"""The config sections of the studies that take options (``calibration:``, ``simulation:``, …).

Each model is strict (``extra="forbid"``), every field typed, ranged and described with its unit;
``arcstudy schema`` documents them from here.
"""

from __future__ import annotations

import math
from typing import Annotated, ClassVar, Literal

from pydantic import (AfterValidator, AllowInfNan, BaseModel, ConfigDict, Field, Strict, create_model,
                      field_validator, model_validator)

from ..model.paper import PAPER_SPEED, PAPER_XI_C
from ..model.params import MAX_PATH_DEGREE
from ..model.passive import PASSIVE
from .mujoco_options import SIMULATION_ENGINE_HELP, MujocoOptions, SimulationEngine, mujoco_missing

Real = Annotated[float, Strict(), AllowInfNan(False)]
Count = Annotated[int, Strict()]
#: A walking speed to calibrate to [m/s], or ``paper``: the paper robot's (resolved by the study).
SpeedTarget = Annotated[float, Strict(), AllowInfNan(False), Field(gt=0)] | Literal[PAPER_SPEED]
SPEED_HELP = (f"or {PAPER_SPEED}: the paper robot's speed on its calibrated cycle (R = 0.5 m, xi_c = "
              f"{PAPER_XI_C:g}), what a robot file that states no speed gives; a robot file sets it [m/s]")


Engine = Literal["fast", "reference"]
ENGINE_HELP = ("simulator: 'fast' (numba-compiled DOP853, events refined on the step size) or "
               "'reference' (scipy solve_ivp DOP853); they agree to ~1e-12 [-]")


class _Options(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


# --- issue 21: step-to-step control ------------------------------------------------------------------
ControlParameter = Literal["torso_mid", "torso_mid_ratio", "stance_extension", "swing_retraction",
                           "torso_angle", "step_angle", "final_slope_h1", "final_slope_torso", "final_slope_l1",
                           "final_slope_l2"]


class EventOptions(_Options):
    """``control.event:`` one path parameter of each step chosen at the impact that starts it."""

    parameter: ControlParameter | Annotated[tuple[ControlParameter, ...], Field(min_length=1, max_length=6)] = Field(
        "torso_mid", description="the path parameter the law sets: torso_mid (absolute torso angle at the "
                                 "middle condition, rad), torso_mid_ratio, stance_extension, swing_retraction "
                                 "(the middle condition: the impact that ends the step stays the designed one), "
                                 "torso_angle, step_angle or final_slope_h1 / _torso / _l1 / _l2 (the final "
                                 "conditions); a list sets several, by the minimum-norm update (each change in "
                                 "its feasible half-width) [-]")
    law: Literal["deadbeat", "linear"] = Field(
        "deadbeat", description="deadbeat: the value whose re-timed path the analytic map says ends the step at "
                                "xi_c; linear: that law linearised at the cycle, times gain [-]")
    gain: Real = Field(1.0, ge=0, le=2, description="linear law: fraction of the linearised deadbeat correction "
                                                    "(closed-loop multiplier (1 - gain) delta2) [-]")
    preview: bool = Field(False, description="the law also knows the height the step lands on and aims the step "
                                             "after it at xi_c [-]")
    bounds: tuple[Real, Real] | tuple[tuple[Real, Real], ...] | None = Field(
        None, description="[low, high] the parameter may take (a list of parameters: one [low, high] each), "
                          "intersected with the values whose cyclic path keeps the limits below; null: the designed "
                          "value +- span [unit of the parameter]")
    span: Real = Field(0.25, gt=0, le=2, description="half-width of the values searched for feasibility around "
                                                     "the designed one [unit of the parameter]")
    friction: Real | None = Field(0.6, ge=0, description="largest friction ratio |R_x|/R_y along the stance a "
                                                         "feasible value may need (or the designed path's, if "
                                                         "higher); null = no limit [-]")
    min_normal_force: Real = Field(0.1, ge=0, lt=1, description="smallest vertical reaction along the stance, "
                                                                "fraction of M g (or the designed path's, if lower) [-]")
    clearance: Real = Field(0.01, ge=0, lt=0.2, description="smallest swing-foot height over the middle of the "
                                                            "step (or the designed path's, if lower) [m]")
    torque_max: Real | None = Field(None, gt=0, description="largest |torque| of any joint along the stance; "
                                                            "null = no limit [N or N m]")

    @model_validator(mode="after")
    def _ordered(self) -> "EventOptions":
        names = self.names
        if len(set(names)) < len(names):
            raise ValueError(f"parameter: each parameter once, got {list(names)}")
        if {"torso_mid", "torso_mid_ratio"} <= set(names):
            raise ValueError("parameter: torso_mid and torso_mid_ratio set the same middle torso angle: give one")
        if self.bounds is None:
            return self
        several = isinstance(self.parameter, tuple)
        pairs = self.bounds if several else (self.bounds,)
        if several and not (all(isinstance(b, tuple) for b in pairs) and len(pairs) == len(names)):
            raise ValueError(f"bounds: expected one [low, high] per parameter ({len(names)}), got "
                             f"{[list(b) if isinstance(b, tuple) else b for b in pairs]}")
        if not several and not all(isinstance(b, float) for b in self.bounds):
            raise ValueError(f"bounds: expected [low, high] for the one parameter, got {list(self.bounds)}")
        for b in pairs:
            if not b[0] < b[1]:
                raise ValueError(f"bounds: expected [low, high] with low < high, got {list(b)}")
        return self

    @property
    def names(self) -> tuple:
        """The parameters, as a tuple."""
        return (self.parameter,) if isinstance(self.parameter, str) else tuple(self.parameter)

    def bounds_of(self, k: int) -> tuple[float, float] | None:
        """The given bounds of the k-th parameter (None: none given)."""
        if self.bounds is None:
            return None
        return self.bounds[k] if isinstance(self.parameter, tuple) else self.bounds


#: The key of a ``control.library`` entry that names its gait (the ``gait`` column of ``policy``), not a
#: gait key.
LIBRARY_NAME = "name"


class ControlOptions(_Options):
    """The top-level ``control:`` section: how each step's path is chosen, for every study that walks
    (simulation, step_height, terrain, basin; stability reports the closed loop's multipliers).
    Absent, every step tracks the designed path, as the paper does."""

    phase: Literal["fixed", "renormalised"] = Field(
        "fixed", description="fixed: the designed path in th3; renormalised: at each impact the path is "
                             "re-designed in the normalised phase from the actual post-impact th3 to th3_f, "
                             "starting on the actual outputs and their slopes [-]")
    event: EventOptions | None = Field(None, description="step-to-step feedback on one path parameter; "
                                                         "null = none [-]")
    library: tuple[dict, ...] | None = Field(
        None, min_length=1, max_length=3,
        description="terrain study: gaits the next step may switch to (with phase: fixed each step tracks its "
                    "gait's designed path, a switch starting off it; renormalised: re-timed), each a partial "
                    "gait: section over the "
                    "point's gait (which is the library's first, fixed gait; an entry without torso_angle is "
                    "calibrated as the study calibrates; {path: {from: OUT/NAME/optimize.parquet, point: K}} takes an "
                    "optimum's gait, its own torso angle; name: a label), chosen at each impact by a policy on the "
                    "controlled Markov chain; null = none [-]")
    policy: Literal["value_iteration"] = Field(
        "value_iteration", description="how the library's policy is found: value iteration for the largest MFPT on "
                                       "the chain, from the fixed gait's MFPT, then exact policy evaluation [-]")
    information: Literal["proprioceptive", "preview"] = Field(
        "proprioceptive", description="what the library's policy knows: the state (pre-impact xi, the level "
                                      "landed on, the gait), and with preview the height of the next step [-]")

    @model_validator(mode="after")
    def _event_needs_retiming(self) -> "ControlOptions":
        if self.event is not None and self.phase != "renormalised":
            raise ValueError("event feedback changes the next step's path, which then starts off the designed "
                             "one: it needs phase: renormalised")
        if self.library is not None and self.event is not None:
            raise ValueError("library and event are two controllers: give one of them")
        return self

    def library_gaits(self) -> tuple[tuple[str | None, dict], ...]:
        """(its ``name`` or None, its gait keys) of each ``library`` entry."""
        return tuple((entry.get(LIBRARY_NAME), {k: v for k, v in entry.items() if k != LIBRARY_NAME})
                     for entry in self.library or ())

    @property
    def active(self) -> bool:
        """Whether any step's path differs from the designed one's."""
        return self.phase != "fixed" or self.event is not None or self.library is not None


#: The field a walking study's options carry: the top-level ``control:`` section, placed there by the
#: config parser (never written in the study's own section, not part of its dump or its hash).
CONTROL_FIELD = "control"


def _control_field():
    return Field(None, exclude=True, description="set by the top-level control: section [-]")


class _Calibrated(_Options):
    calibrate_xi: Real | None = Field(
        PAPER_XI_C, gt=0,
        description="choose the torso angle at impact so that the cycle's xi_c equals this "
                    "(as the paper does for Figs 8-12); null keeps gait.torso_angle [(kg m^2/s)^2]")
    calibrate_speed: SpeedTarget | None = Field(
        None,
        description="instead of calibrate_xi, choose the torso angle at impact so that the cycle's average "
                    f"walking speed (step length / step duration) equals this, {SPEED_HELP}")


# --- issue 20: what the actuators pay ---------------------------------------------------------------
EnergyMeasure = Literal["total_power", "actuator_abs", "positive_work", "electrical"]
ENERGY_MEASURE_HELP = ("total_power: int |sum_j P_j| dt, the paper's eq. 61; actuator_abs: sum_j int |P_j| dt; "
                       "positive_work: sum_j int max(P_j, 0) dt (minus regeneration x the negative work); "
                       "electrical: the actuators' motors (Joule losses, transmission, regeneration) [-]")


class _Motor(_Options):
    torque_constant: Real = Field(gt=0, description="motor torque per ampere k [N m/A]")
    resistance: Real = Field(ge=0, description="winding resistance, terminal to terminal [Ohm]")
    efficiency: Real = Field(gt=0, le=1, description="transmission efficiency, each way [-]")


class KneeActuator(_Motor):
    """A prismatic knee: a motor driving a screw."""

    lead: Real = Field(gt=0, description="screw lead: shank travel per motor revolution [m]")

    def ratio(self) -> float:
        return 2.0 * math.pi / self.lead


class HipActuator(_Motor):
    """A hip: a motor and a gear."""

    gear_ratio: Real = Field(gt=0, description="motor revolutions per joint revolution [-]")

    def ratio(self) -> float:
        return self.gear_ratio


class ActuatorOptions(_Options):
    """``actuators:`` of a robot file (or of a study's section): one motor and transmission per joint
    (both legs alike), for the electrical energy measure. The defaults (robots/paper.yaml says where
    each comes from): a 70 W flat brushless motor, a 4 mm ball screw at the knees, a 100:1
    harmonic drive at the hips, no regeneration."""

    knee: KneeActuator = Field(default_factory=lambda: KneeActuator(
        torque_constant=0.0404, resistance=0.573, efficiency=0.9, lead=0.004), description="each knee")
    hip: HipActuator = Field(default_factory=lambda: HipActuator(
        torque_constant=0.0404, resistance=0.573, efficiency=0.8, gear_ratio=100.0), description="each hip")
    regeneration: Real = Field(0.0, ge=0, le=1, description="fraction of the electrical power a generating "
                                                            "motor returns to the supply (0: none) [-]")

    def to_model(self):
        """The physics' ``analysis.energy.Actuators``."""
        from ..analysis.energy import Actuator, Actuators
        knee, hip = self.knee, self.hip
        return Actuators(knee=Actuator(knee.torque_constant, knee.resistance, knee.ratio(), knee.efficiency),
                         hip=Actuator(hip.torque_constant, hip.resistance, hip.ratio(), hip.efficiency),
                         regeneration=self.regeneration)


class _Energetic(_Options):
    """What the energy measures need (the energy, optimize and simulation studies)."""

    regeneration: Real = Field(0.0, ge=0, le=1, description="efficiency eta crediting negative mechanical "
                                                            "work in positive_work: W+ - eta W- [-]")
    actuators: ActuatorOptions | None = Field(
        None, description="the motors of the electrical measure (a robot file's actuators: section lands "
                          "here); null = ActuatorOptions' defaults, and the optimiser's default objective "
                          "stays positive_work [-]")

    def actuator_model(self):
        """``analysis.energy.Actuators``: the given motors, or the defaults."""
        return (self.actuators or ActuatorOptions()).to_model()


class StabilityOptions(_Options):
    """``stability:`` section (Figs 8-9)."""

    control: ControlOptions | tuple[ControlOptions, ...] | None = _control_field()
    limits: bool = Field(
        False, description="also evaluate the limits along the cycle's stance (friction ratio, normal force, "
                           "swing-foot clearance, joint torques, speed); about 3 ms more per point, "
                           "against 0.6 ms for the map itself [-]")
    batched: bool = Field(
        False, description="evaluate the map for chunks of points at once (vectorised; ~0.05 ms a point "
                           "against ~0.5): equal to the point-by-point map to ~1e-12, not bitwise; needs "
                           "gait.friction null (no slip) and limits false [-]")

    @model_validator(mode="after")
    def _batched_without_limits(self) -> "StabilityOptions":
        if self.batched and self.control is not None and self.control.active:
            raise ValueError("batched: true computes the map only; the closed loop of a control: section needs "
                             "batched: false")
        if self.batched and self.limits:
            raise ValueError("batched: true computes the map only; the limits along the stance need "
                             "batched: false")
        return self


class CalibrationOptions(_Options):
    """``calibration:`` section (Table 2)."""

    xi_c: Real = Field(PAPER_XI_C, gt=0, description="target pre-impact xi of the cycle [(kg m^2/s)^2]")
    search: tuple[Real, Real] = Field((-0.3, 0.3), description="torso angles searched, [low, high] [rad]")
    calibrate_speed: SpeedTarget | None = Field(
        None,
        description="instead of xi_c, find the torso angle whose cycle walks at this average speed "
                    f"(step length / step duration), {SPEED_HELP}")


class ProfileOptions(_Calibrated):
    """``profile:`` section (Fig 7)."""

    points: Count = Field(61, ge=3, le=5001, description="th3 samples over the step [-]")


class EnergyOptions(_Calibrated, _Energetic):
    """``energy:`` section (Fig 12)."""

    points: Count = Field(4001, ge=101, le=100001, description="th3 samples for the work integrals [-]")
    measure: EnergyMeasure = Field("total_power", description="the measure of cost_of_transport (Fig 12 plots "
                                                              "the paper's, total_power): " + ENERGY_MEASURE_HELP)


class ComOptions(_Calibrated):
    """``com:`` section (Figs 5-6)."""

    points: Count = Field(61, ge=3, le=5001, description="th3 samples of the CoM path [-]")
    xi: Real | None = Field(PAPER_XI_C, gt=0, description="pre-impact xi at which the impact velocities are taken; "
                                                          "null = the cycle's xi_c (what a robot file sets) [(kg m^2/s)^2]")


class BasinOptions(_Calibrated):
    """``basin:`` section (Fig 10)."""

    grid: Count = Field(40, ge=2, le=10000, description="initial pre-impact xi values iterated with the map [-]")
    max_steps: Count = Field(300, ge=1, le=100000, description="map iterations per initial xi [-]")
    check: bool = Field(True, description="re-check both sides of each edge with the full simulation")
    check_margin: Real = Field(0.02, gt=0, lt=0.5, description="relative distance from an edge of the checked points [-]")
    engine: Engine = Field("fast", description=ENGINE_HELP)
    control: ControlOptions | tuple[ControlOptions, ...] | None = _control_field()


def _scuff_tolerance():
    return Field(1e-6, gt=0, lt=0.05,
                 description="depth the swing foot may graze the ground under or behind it before the run "
                             "ends as scuff; strict by default (1e-6: round-off, any graze counts); a stub of "
                             "a real foot that brushes the ground is a few mm [m]")


class _Simulated(_Calibrated):
    control: ControlOptions | tuple[ControlOptions, ...] | None = _control_field()
    engine: Engine = Field("fast", description=ENGINE_HELP)
    omega: Real = Field(50.0, gt=0, description="critically damped PD bandwidth: Kp = omega^2, Kd = 2 omega [rad/s]")
    kp: tuple[Real, Real, Real, Real] | None = Field(None, description="Kp for (h1, h2, l1, l2), overrides omega [s^-2]")
    kd: tuple[Real, Real, Real, Real] | None = Field(None, description="Kd for (h1, h2, l1, l2), overrides omega [s^-1]")


#: The base of a walking study's section, for the sections declared in other modules.
SimulatedSection = _Simulated


class SimulationOptions(_Simulated, _Energetic):
    """``simulation:`` section (Figs 3, 4, 11)."""

    measure: EnergyMeasure = Field("positive_work", description="the measure of each step's cost_of_transport: "
                                                                + ENERGY_MEASURE_HELP)
    steps: Count = Field(20, ge=1, le=100000, description="steps to simulate [-]")
    xi_pre: Real | None = Field(None, gt=0, description="pre-impact xi before the first step; default: the cycle's xi_c [(kg m^2/s)^2]")
    xi_scale: Real = Field(1.0, gt=0, description="multiplies the starting xi (a speed perturbation) [-]")
    h_error: tuple[Real, Real, Real, Real] = Field((0.0, 0.0, 0.0, 0.0), description="initial error added to h = (h1, h2, l1, l2) [rad, rad, m, m]")
    dh_error: tuple[Real, Real, Real, Real] = Field((0.0, 0.0, 0.0, 0.0), description="initial error added to h' [rad/s, rad/s, m/s, m/s]")
    rtol: Real = Field(1e-10, gt=0, lt=1e-3, description="relative tolerance of the integration [-]")
    atol: Real = Field(1e-10, gt=0, lt=1e-3, description="absolute tolerance of the integration [-]")
    sample_rate: Real = Field(100.0, ge=0, le=1e5, description="trajectory samples per simulated second; 0 records none [Hz]")
    max_step_time: Real = Field(10.0, gt=0, description="a step lasting longer ends the run as no_touchdown [s]")
    scuff_tolerance: Real = _scuff_tolerance()
    ground: tuple[Annotated[Real, Field(ge=-0.5, le=0.5)], ...] = Field(
        (), max_length=100000,
        description="height of the level each step lands on, relative to its stance foot's ground, one per "
                    "step, each within +-0.5 (> 0 a step up; steps after the list are level) [m]")
    engine: SimulationEngine = Field("fast", description=SIMULATION_ENGINE_HELP)
    mujoco: MujocoOptions = Field(default_factory=MujocoOptions,
                                  description="MuJoCo's plant, with engine: mujoco (arcstudy.sim.mujoco_sim) [-]")

    @model_validator(mode="after")
    def _mujoco_installed(self) -> "SimulationOptions":
        if self.engine == "mujoco" and mujoco_missing():
            raise ValueError(mujoco_missing())
        return self

    @model_validator(mode="after")
    def _ground_within_steps(self) -> "SimulationOptions":
        if len(self.ground) > self.steps:
            raise ValueError(f"ground: {len(self.ground)} heights for {self.steps} steps; the heights after "
                             f"step {self.steps} would never be walked on (give at most steps heights, "
                             "or raise steps)")
        return self


class FloquetOptions(_Simulated):
    """``floquet:`` section."""

    eps: Real = Field(1e-6, gt=0, lt=1e-2, description="relative central-difference step of the Jacobian [-]")
    rtol: Real = Field(1e-12, gt=0, lt=1e-6, description="integration tolerance (relative and absolute) [-]")


def _declared_field(param):
    """(annotation, pydantic Field) of a declared parameter: its default, bounds, description [unit]."""
    return Real, Field(param.default, description=f"{param.description} [{param.unit}]", **param.bounds())


#: The walker's parameters as config fields, from their one declaration (``model.passive.PASSIVE``).
_PassiveWalker = create_model("_PassiveWalker", __base__=_Options, __module__=__name__,
                              **{param.key: _declared_field(param) for param in PASSIVE})


class PassiveOptions(_PassiveWalker):
    """``passive:`` section (the passive compass-gait walker with arc feet; ``robot.radius`` is its
    foot radius and ``robot.gravity`` its g; the biped's other robot and gait keys do not apply)."""

    #: Fields a sweep may name (``sweep: {slope: [0.01, 0.002]}``), as ``slope`` or ``passive.slope``;
    #: not ``leg_length``, whose bare name is the robot's (``robot.leg_length``) in a sweep.
    SWEEPABLE: ClassVar[tuple[str, ...]] = ("slope", "hip_mass", "leg_mass", "leg_com", "leg_inertia")
    #: The only robot and gait keys the walker reads (a study without ``APPLIES`` reads them all):
    #: a config that sets or sweeps another is refused, since it would change nothing.
    APPLIES: ClassVar[tuple[str, ...]] = ("robot.radius", "robot.gravity")

    basin: bool = Field(True, description="also find the basin in the scaled initial stance rate (costs ~100 steps per edge) [-]")
    basin_steps: Count = Field(50, ge=1, le=10000, description="steps a start must survive, ending closer to the gait, to be in the basin [-]")
# --- issue 11: gait optimisation ----------------------------------------------------------------
FreeParameter = Literal["final_slopes", "stance_extension", "swing_retraction", "torso_mid_ratio",
                        "torso_angle", "step_angle", "extra_coefficients"]


class MfptOptions(_Options):
    """``optimize.mfpt:`` the roughness on which each optimum's (and the paper path's) mean first
    passage time is computed, with the terrain study's Markov chain (its simulator and mesh
    settings are the terrain study's defaults, the engine the optimize study's)."""

    height_std: Real = Field(0.01, gt=0, le=0.1, description="standard deviation of each step's landing height [m]")
    distribution: Literal["normal", "uniform"] = Field(
        "normal", description="distribution of the heights (uniform: on +-sqrt(3) height_std) [-]")
    mesh_xi: Count = Field(7, ge=2, le=200, description="xi nodes of the chain's mesh (7 x 5 is within "
                                                        "~1 % of the terrain study's 13 x 9) [-]")
    mesh_heights: Count = Field(5, ge=2, le=200, description="landing-height nodes of the chain's mesh [-]")
    cache_mesh: bool = Field(True, description="keep the mesh's one-step simulations in the cache directory [-]")
    weight: Real = Field(1.0, ge=0, description="weight of log10 MFPT next to optimize.weights in the report's "
                                                "recommended radius [-]")

    def terrain(self, engine: str = "fast") -> "TerrainOptions":
        """The terrain study's options that build this chain (its defaults for everything else)."""
        return TerrainOptions(calibrate_xi=None, height_std=self.height_std, distribution=self.distribution,
                              mesh_xi=self.mesh_xi, mesh_heights=self.mesh_heights, cache_mesh=self.cache_mesh,
                              engine=engine, markov=True)


Weight = Annotated[float, Strict(), AllowInfNan(False), Field(ge=0)]


class RequireOptions(_Options):
    """``optimize.require:`` robustness as a requirement (an epsilon-constraint): minimise the cost
    subject to a mean first passage time of at least ``mfpt`` steps on roughness ``height_std``, by
    the smooth surrogate chain (``analysis.mfpt_surrogate``); a list of ``mfpt`` gives, per radius,
    the front of cost against MFPT (table ``optimize_front``), each point checked by Monte Carlo."""

    mfpt: Annotated[float, Field(ge=1, le=1e8)] | tuple[Annotated[float, Field(ge=1, le=1e8)], ...] = Field(
        description="required mean first passage time, or a list (the front) [steps]")
    height_std: Real = Field(0.01, gt=0, le=0.1, description="standard deviation of each step's landing height [m]")
    runs: Count = Field(10, ge=1, le=100000, description="Monte Carlo walks of each front point [-]")
    max_steps: Count = Field(300, ge=1, le=1000000, description="a Monte Carlo walk that reaches this many "
                                                                "steps is censored [-]")
    seed: Count = Field(0, ge=0, description="seed of the Monte Carlo's random streams [-]")
    max_iterations: Count = Field(40, ge=1, le=10000, description="solver iterations per front point (each "
                                                                  "starts from the one before) [-]")

    def terrain(self, engine: str = "fast") -> "TerrainOptions":
        """The terrain study's options whose simulator walks the Monte Carlo (its defaults)."""
        return TerrainOptions(calibrate_xi=None, height_std=self.height_std, engine=engine)

    def required(self) -> tuple[float, ...]:
        """The required MFPTs, increasing [steps]."""
        values = self.mfpt if isinstance(self.mfpt, tuple) else (self.mfpt,)
        return tuple(sorted(float(v) for v in values))


class OptimizeOptions(_Energetic):
    """``optimize:`` section: the best reference path under friction, force, clearance, torque and
    speed limits (SLSQP or trust-constr from several starts), then a full-order check."""

    free: tuple[FreeParameter, ...] = Field(
        ("final_slopes", "stance_extension", "swing_retraction", "torso_mid_ratio", "torso_angle"),
        min_length=1, description="path parameters that vary (final_slopes is four numbers) [-]")
    objective: Literal["positive_work", "electrical", "actuator_abs", "total_power", "cost_of_transport",
                       "torque_squared", "delta2", "basin_width", "mfpt"] | None = Field(
        None, description="what is minimised: a cost of transport (positive_work, electrical, actuator_abs, or "
                          "total_power, the paper's eq. 61, which lets one motor's negative work pay for another's "
                          "positive work; cost_of_transport is its old name), torque_squared, delta2, basin_width "
                          "(maximised, relative to xi_c) or mfpt (-log MFPT on optimize.mfpt's roughness, one Markov "
                          "chain per evaluation, about 1 s each: opt-in); null = positive_work, or electrical when "
                          "the robot file gives actuators [-]")
    friction: Real | None = Field(
        0.6, ge=0, description="Coulomb coefficient at both feet, at impact and along the stance; "
                               "null = no limit [-]")
    delta2_max: Real = Field(0.99, gt=0, lt=1, description="largest slope of the Poincaré map [-]")
    min_normal_force: Real = Field(0.1, ge=0, lt=1, description="smallest vertical ground reaction along the stance, "
                                                                "as a fraction of M g [-]")
    clearance: Real = Field(0.01, ge=0, lt=0.2, description="smallest swing-foot height over th3 in "
                                                            "[0.8 th3_f, 0.8 th3_i] [m]")
    torque_max: Real | tuple[Real, Real, Real, Real] | None = Field(
        None, description="largest |torque| per joint (knee 1, knee 2, hip 1, hip 2; one number "
                                "for all); null = no limit [N, N, N m, N m]")
    speed: tuple[Real, Real] | None = Field(None, description="average walking speed range [low, high]; "
                                                              "null = free [m/s]")
    xi_c: Real | tuple[Real, Real] = Field(
        PAPER_XI_C, description="the cycle's pre-impact xi, or a [low, high] range [(kg m^2/s)^2]")
    method: Literal["SLSQP", "trust-constr", "COBYQA"] = Field(
        "SLSQP", description="scipy.optimize.minimize method; COBYQA (derivative-free) is the one for "
                             "objective mfpt [-]")
    starts: Count = Field(2, ge=1, le=100, description="starts: the paper's design, then seeded perturbations [-]")
    seed: Count = Field(0, ge=0, description="seed of the perturbed starts [-]")
    perturbation: Real = Field(0.1, gt=0, le=1, description="standard deviation of a perturbed start, "
                                                            "as a fraction of each parameter's range [-]")
    max_iterations: Count = Field(100, ge=1, le=10000, description="solver iterations per start [-]")
    simulate: bool = Field(True, description="check the optimum with the full-order simulation")
    steps: Count = Field(20, ge=1, le=1000, description="simulated steps of the check [-]")
    engine: Engine = Field("fast", description=ENGINE_HELP)
    sample_rate: Real = Field(500.0, gt=0, le=1e5, description="samples per second of the check's limits [Hz]")
    path_points: Count = Field(41, ge=3, le=2001, description="th3 samples of optimize_path [-]")
    weights: tuple[Weight, Weight, Weight] = Field(
        (1.0, 1.0, 1.0), description="weights of (cost of transport, delta2, basin width) with which the "
                                     "report recommends a foot radius, each normalised over the radii swept [-]")
    degree: Count = Field(4, ge=4, le=MAX_PATH_DEGREE,
                          description="polynomial degree of the path when extra_coefficients is free: "
                                      "degree - 4 terms per output that keep the impact conditions; 4 = the "
                                      "paper's quartic [-]")
    mfpt: MfptOptions | None = Field(
        None, description="compute each optimum's and the paper path's MFPT (columns mfpt, paper_mfpt) on this "
                          "roughness, a fourth criterion of the weighted foot-radius score; null = off [-]")
    require: RequireOptions | None = Field(
        None, description="robustness as a requirement: the cheapest gait with MFPT >= require.mfpt on "
                          "require.height_std (a single value constrains the optimum of table optimize; a list "
                          "gives the front, table optimize_front, and the decision table per required MFPT); "
                          "null = none [-]")

    @property
    def resolved_objective(self) -> str:
        """The objective minimised: the one named (``cost_of_transport`` read as ``total_power``), or
        by default ``electrical`` when actuators are given, else ``positive_work``."""
        if self.objective is None:
            return "electrical" if self.actuators is not None else "positive_work"
        return "total_power" if self.objective == "cost_of_transport" else self.objective

    @property
    def energy_measure(self) -> str:
        """The measure of the ``cost_of_transport`` columns: the objective's when it is one, else the
        default objective's."""
        objective = self.resolved_objective
        if objective in ("positive_work", "electrical", "actuator_abs", "total_power"):
            return objective
        return "electrical" if self.actuators is not None else "positive_work"

    @field_validator("free")
    @classmethod
    def _each_once(cls, free: tuple) -> tuple:
        repeated = sorted({name for name in free if free.count(name) > 1})
        if repeated:
            raise ValueError(f"{', '.join(repeated)} named more than once; name each variable once")
        return free

    @model_validator(mode="after")
    def _ranges(self):
        xi = (self.xi_c, self.xi_c) if isinstance(self.xi_c, float) else self.xi_c
        if max(self.weights) == 0 and (self.mfpt is None or self.mfpt.weight == 0):
            raise ValueError("weights: all zero, so no criterion would choose the foot radius; give at least "
                             "one positive weight (or optimize.mfpt.weight > 0)")
        if self.objective == "mfpt" and self.mfpt is None:
            raise ValueError("objective: mfpt needs the roughness: give optimize.mfpt (e.g. {height_std: 0.01})")
        if self.objective == "mfpt" and self.method != "COBYQA":
            raise ValueError("objective: mfpt needs method: COBYQA (derivative-free: the Markov chain is "
                             "piecewise constant at a gradient's difference step)")
        if not 0 < xi[0] <= xi[1]:
            raise ValueError(f"xi_c: expected a positive value or [low, high] with 0 < low <= high, got {self.xi_c}")
        if self.speed is not None and not 0 <= self.speed[0] < self.speed[1]:
            raise ValueError(f"speed: expected [low, high] with 0 <= low < high [m/s], got {list(self.speed)}")
        torques = self.torque_max if isinstance(self.torque_max, tuple) else (self.torque_max,)
        if self.torque_max is not None and min(torques) <= 0:
            raise ValueError(f"torque_max: expected positive limits, got {self.torque_max}")
        if ("extra_coefficients" in self.free) != (self.degree > 4):
            raise ValueError(f"degree: expected 5 ... {MAX_PATH_DEGREE} with extra_coefficients in free and "
                             f"4 without (got degree {self.degree}, free {list(self.free)})")
        return self


# --- issue 10: rough ground ------------------------------------------------------------------------
class _Rough(_Simulated):
    # 1e-8: 200 steps on random ground end within 1e-10 of 1e-10's xi, at two thirds of the cost
    rtol: Real = Field(1e-8, gt=0, lt=1e-3, description="relative tolerance of the integration [-]")
    atol: Real = Field(1e-8, gt=0, lt=1e-3, description="absolute tolerance of the integration [-]")
    max_step_time: Real = Field(10.0, gt=0, description="a step lasting longer ends the run as no_touchdown [s]")
    max_height: Real = Field(0.08, gt=0, le=0.5, description="largest step height searched, up or down [m]")
    scuff_tolerance: Real = _scuff_tolerance()


class StepHeightOptions(_Rough):
    """``step_height:`` section: the largest single step down and up that the cycle survives."""

    survive_steps: Count = Field(30, ge=0, le=10000, description="level steps after the step that must complete [-]")
    tolerance: Real = Field(2e-4, gt=0, lt=0.1, description="bisection tolerance of each limit [m]")
    scuff_allowance: Real = Field(
        1e-3, gt=0, lt=0.05,
        description="the second pair of limits (step_down_max_allowed, step_up_max_allowed) is found with "
                    "this scuff_tolerance: a graze up to this deep is not a fall [m]")


Roughness = Annotated[float, Strict(), AllowInfNan(False), Field(ge=0, le=0.1)]


def _not_empty(values: tuple) -> tuple:
    if not values:
        raise ValueError("empty list: give at least one value")
    return values


class TerrainOptions(_Rough):
    """``terrain:`` section: Monte Carlo walks on random ground, the Markov chain, the GSN."""

    def actuator_model(self):
        """The motors of the walks' electrical measure (with a ``control:`` section): the
        ``ActuatorOptions`` defaults (the section has no ``actuators`` field, so its hash, and every
        terrain table without control, is unchanged)."""
        return ActuatorOptions().to_model()

    height_std: Roughness | Annotated[tuple[Roughness, ...], AfterValidator(_not_empty)] = Field(
        (0.0, 0.008, 0.012), description="standard deviation of each step's landing height; a list gives "
                                          "one row per value on the same mesh [m]")
    distribution: Literal["normal", "uniform"] = Field(
        "normal", description="distribution of the heights (uniform: on +-sqrt(3) height_std) [-]")
    runs: Count = Field(100, ge=1, le=1000000, description="Monte Carlo walks per roughness [-]")
    max_steps: Count = Field(300, ge=1, le=1000000, description="a walk that reaches this many steps is censored [-]")
    seed: Count = Field(0, ge=0, description="seed of the random streams; run r draws from (seed, point, roughness, r) [-]")
    markov: bool = Field(True, description="build the Markov chain of the step map (mfpt_markov, lambda2) [-]")
    mesh_xi: Count = Field(13, ge=2, le=200, description="xi nodes of the mesh [-]")
    mesh_heights: Count = Field(9, ge=2, le=200, description="landing-height nodes of the mesh [-]")
    mesh_xi_span_sigmas: Real = Field(
        4.0, gt=0, description="half-width of the mesh's xi range in stationary standard deviations of "
                               "xi (GSN's xi part x the largest height_std) [-]")
    mesh_tolerance: Real = Field(5e-4, gt=0, lt=0.05, description="bisection tolerance of the mesh's fall boundaries [m]")
    cache_mesh: bool = Field(True, description="keep the mesh's one-step simulations in the cache directory "
                                               "($ARCSTUDY_CACHE_DIR/terrain-mesh) and reuse them [-]")
    gsn_eps: Real = Field(1e-3, gt=0, lt=0.05, description="height of the +- single steps of the GSN's central difference [m]")
    gsn_steps: Count = Field(30, ge=1, le=10000, description="steps of the GSN's impulse responses (a geometric tail follows) [-]")
    mc_rtol: Real | None = Field(
        None, gt=0, lt=1e-3, description="integration tolerance (relative and absolute) of the Monte Carlo walks "
                                         "alone (not the mesh's); 1e-6 keeps the MFPT inside its Monte Carlo "
                                         "interval at ~60 % of the cost of 1e-8 (docs/decisions/D170); null: rtol "
                                         "and atol [-]")
    record: bool = Field(False, description="also keep every step of every walk (landing height, pre-impact xi, "
                                            "duration) in the table terrain_steps; off, a walk leaves one row [-]")

