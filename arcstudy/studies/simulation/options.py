"""The ``simulation:`` config section: the study's options model (``arcstudy schema`` documents it)."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from ..mujoco_options import SIMULATION_ENGINE_HELP, MujocoOptions, SimulationEngine, mujoco_missing
from ..options import ENERGY_MEASURE_HELP, Count, Energetic, EnergyMeasure, Real, Simulated, scuff_tolerance


class SimulationOptions(Simulated, Energetic):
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
    scuff_tolerance: Real = scuff_tolerance()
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
