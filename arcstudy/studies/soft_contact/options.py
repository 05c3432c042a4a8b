"""``soft_contact:`` section: the same gait on MuJoCo's plant against the rigid model and its map."""

from __future__ import annotations

from typing import Annotated

from pydantic import AllowInfNan, Field, Strict, model_validator

from ..mujoco_options import MujocoOptions, mujoco_missing
from ..options import Simulated

Real = Annotated[float, Strict(), AllowInfNan(False)]
Count = Annotated[int, Strict()]


class SoftContactOptions(Simulated):
    """``soft_contact:`` section: for each MuJoCo setting, a nominal run from the map's cycle and a
    perturbed one on MuJoCo's plant and on the rigid model; the cycle, period, speed and the decay
    of the perturbation (delta2) of each."""

    steps: Count = Field(10, ge=3, le=10000, description="steps of each run [-]")
    perturb: bool = Field(True, description="also run the perturbed start on both engines (delta2; twice the cost) [-]")
    perturbation: Real = Field(0.1, gt=0, le=1, description="the perturbed run starts from (1 + perturbation) xi_c [-]")
    settings: tuple[MujocoOptions, ...] = Field(
        (MujocoOptions(),), min_length=1, max_length=100,
        description="MuJoCo settings to compare (each a simulation.mujoco section; a list: the sensitivity or "
                    "convergence table) [-]")
    max_step_time: Real = Field(5.0, gt=0, description="a step lasting longer ends a run as no_touchdown [s]")

    @model_validator(mode="after")
    def _mujoco_installed(self) -> "SoftContactOptions":
        if mujoco_missing():
            raise ValueError(mujoco_missing().replace("engine mujoco", "the soft_contact study"))
        return self
