"""The ``optimize:`` config section: the study's options model (``arcstudy schema`` documents it)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AllowInfNan, Field, Strict, field_validator, model_validator

from ...model.paper import PAPER_XI_C
from ...model.params import MAX_PATH_DEGREE
from ..options import ENGINE_HELP, Count, Energetic, Engine, Real, StudyOptions
from ..terrain.options import TerrainOptions

FreeParameter = Literal["final_slopes", "stance_extension", "swing_retraction", "torso_mid_ratio",
                        "torso_angle", "step_angle", "extra_coefficients"]


class MfptOptions(StudyOptions):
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


class RequireOptions(StudyOptions):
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
    max_iterations: Count = Field(30, ge=1, le=10000, description="SLSQP iterations per front point of the "
                                  "descent to cheaper designs in a trust region; the restoration before it, from "
                                  "the point before to the nearest design that meets N, may take twice as many "
                                  "(D491) [-]")

    def terrain(self, engine: str = "fast") -> "TerrainOptions":
        """The terrain study's options whose simulator walks the Monte Carlo (its defaults)."""
        return TerrainOptions(calibrate_xi=None, height_std=self.height_std, engine=engine)

    def required(self) -> tuple[float, ...]:
        """The required MFPTs, increasing [steps]."""
        values = self.mfpt if isinstance(self.mfpt, tuple) else (self.mfpt,)
        return tuple(sorted(float(v) for v in values))


class OptimizeOptions(Energetic):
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
