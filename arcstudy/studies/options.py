"""The option pieces the studies' config sections share: value types, the top-level ``control:``
section, calibration, the actuators, a simulated walk's settings, rough ground's integration.

Each study's own section is its package's ``options.py`` (``studies/<kind>/options.py``); every model
is strict (``extra="forbid"``), every field typed, ranged and described with its unit; ``arcstudy
schema`` documents them.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import AllowInfNan, BaseModel, ConfigDict, Field, Strict, model_validator

from ..model.paper import PAPER_SPEED, PAPER_XI_C

Real = Annotated[float, Strict(), AllowInfNan(False)]
Count = Annotated[int, Strict()]
#: A walking speed to calibrate to [m/s], or ``paper``: the paper robot's (resolved by the study).
SpeedTarget = Annotated[float, Strict(), AllowInfNan(False), Field(gt=0)] | Literal[PAPER_SPEED]
SPEED_HELP = (f"or {PAPER_SPEED}: the paper robot's speed on its calibrated cycle (R = 0.5 m, xi_c = "
              f"{PAPER_XI_C:g}), what a robot file that states no speed gives; a robot file sets it [m/s]")


#: The studies' simulator. The scipy reference engine (``Simulator(engine="reference")``) is the tests'
#: independent check of it, not a study option (docs/decisions D311).
Engine = Literal["fast"]
ENGINE_HELP = ("simulator: 'fast' (numba-compiled DOP853, events refined on the step size; the tests check "
               "it against an independent scipy solve_ivp engine, to ~1e-12) [-]")


class StudyOptions(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


# --- issue 21: step-to-step control ------------------------------------------------------------------
ControlParameter = Literal["torso_mid", "torso_mid_ratio", "stance_extension", "swing_retraction",
                           "torso_angle", "step_angle", "final_slope_h1", "final_slope_torso", "final_slope_l1",
                           "final_slope_l2"]


class EventOptions(StudyOptions):
    """``control.event:`` one or more path parameters of each step chosen at the impact that starts it."""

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


class ControlOptions(StudyOptions):
    """The top-level ``control:`` section: how each step's path is chosen, for every study that walks
    (simulation, step_height, terrain, basin; stability reports the closed loop's multipliers).
    Absent, every step tracks the designed path, as the paper does."""

    phase: Literal["fixed", "renormalised"] = Field(
        "fixed", description="fixed: the designed path in th3; renormalised: at each impact the path is "
                             "re-designed in the normalised phase from the actual post-impact th3 to th3_f, "
                             "starting on the actual outputs and their slopes [-]")
    event: EventOptions | None = Field(None, description="step-to-step feedback on one or more path parameters; "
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


def control_field():
    return Field(None, exclude=True, description="set by the top-level control: section [-]")


class Calibrated(StudyOptions):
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


class _Motor(StudyOptions):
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


class ActuatorOptions(StudyOptions):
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


class Energetic(StudyOptions):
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


def scuff_tolerance():
    return Field(1e-6, gt=0, lt=0.05,
                 description="depth the swing foot may graze the ground under or behind it before the run "
                             "ends as scuff; strict by default (1e-6: round-off, any graze counts); a stub of "
                             "a real foot that brushes the ground is a few mm [m]")


class Simulated(Calibrated):
    control: ControlOptions | tuple[ControlOptions, ...] | None = control_field()
    engine: Engine = Field("fast", description=ENGINE_HELP)
    omega: Real = Field(50.0, gt=0, description="critically damped PD bandwidth: Kp = omega^2, Kd = 2 omega [rad/s]")
    kp: tuple[Real, Real, Real, Real] | None = Field(None, description="Kp for (h1, h2, l1, l2), overrides omega [s^-2]")
    kd: tuple[Real, Real, Real, Real] | None = Field(None, description="Kd for (h1, h2, l1, l2), overrides omega [s^-1]")


# --- issue 10: rough ground ------------------------------------------------------------------------
class Rough(Simulated):
    # 1e-8: 200 steps on random ground end within 1e-10 of 1e-10's xi, at two thirds of the cost
    rtol: Real = Field(1e-8, gt=0, lt=1e-3, description="relative tolerance of the integration [-]")
    atol: Real = Field(1e-8, gt=0, lt=1e-3, description="absolute tolerance of the integration [-]")
    max_step_time: Real = Field(10.0, gt=0, description="a step lasting longer ends the run as no_touchdown [s]")
    max_height: Real = Field(0.08, gt=0, le=0.5, description="largest step height searched, up or down [m]")
    scuff_tolerance: Real = scuff_tolerance()
    edge: Literal["swing_crossing", "trailing_contact"] | Annotated[Real, Field(gt=-0.5, lt=2.0)] = Field(
        "swing_crossing",
        description="where the lower level of a step down begins: swing_crossing (where the swing foot passes "
                    "the stance leg, th3 = 0, docs/decisions D30; the stance foot of R > 0 rolls on past it "
                    "as if the tread went on), trailing_contact (the stance foot's contact at the impact: the "
                    "upper tread ends under the trailing foot), or a distance ahead of the stance foot's "
                    "foothold, where the swing foot must pass it above the upper level, the stance foot must "
                    "not roll past it (off_edge) and the trailing foot must leave without going into the "
                    "tread (dig); other than swing_crossing needs engine: fast and no control: [m]")

    @model_validator(mode="after")
    def _edge_needs_the_compiled_loop(self):
        if self.edge != "swing_crossing" and (self.engine != "fast" or self.control is not None):
            raise ValueError(f"edge: {self.edge!r} needs engine: fast and no control: section (the compiled "
                             "step loop); swing_crossing works everywhere")
        return self

