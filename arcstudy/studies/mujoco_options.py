"""Config models of MuJoCo's plant: ``simulation.mujoco`` (with ``simulation: {engine: mujoco}``) and
the ``soft_contact:`` study's section. Strict like every options model (``extra="forbid"``, typed,
ranged, described with units); ``arcstudy schema`` documents them."""

from __future__ import annotations

import importlib.util
import math
from typing import Annotated, Literal

from pydantic import AllowInfNan, BaseModel, ConfigDict, Field, Strict, model_validator

Real = Annotated[float, Strict(), AllowInfNan(False)]
Count = Annotated[int, Strict()]

SimulationEngine = Literal["fast", "mujoco"]
SIMULATION_ENGINE_HELP = ("simulator: 'fast' (numba-compiled DOP853, events refined on the step size; the tests "
                          "check it against an independent scipy engine, to ~1e-12), or 'mujoco' (the same "
                          "controller on MuJoCo's soft-contact plant, settings in simulation.mujoco; needs "
                          "pip install 'arcstudy[mujoco]') [-]")


def mujoco_missing() -> str | None:
    """Why the mujoco engine cannot run here, or None."""
    if importlib.util.find_spec("mujoco") is None:
        return "engine mujoco needs the mujoco package: pip install 'arcstudy[mujoco]'"
    return None


class MujocoOptions(BaseModel):
    """MuJoCo's plant: contact, integration and control settings."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    timestep: Real = Field(1e-4, gt=0, le=0.01, description="MuJoCo's physics time step [s]")
    solref: tuple[Real, Real] = Field(
        (0.002, 1.0), description="contact time constant [s] and damping ratio [-] (MuJoCo's solref; its "
                                  "default is [0.02, 1]); the time constant must be at least 2 timesteps")
    solimp: tuple[Real, Real, Real, Real, Real] = Field(
        (0.9, 0.95, 0.001, 0.5, 2.0), description="contact impedance d0, d_width [-], width [m], midpoint, "
                                                  "power [-] (MuJoCo's solimp and its default)")
    friction: Real | None = Field(
        None, gt=0, description="Coulomb coefficient of the feet on the ground; null = gait.friction, or 1.0 "
                                "when that is null (no limit) [-]")
    cone: Literal["elliptic", "pyramidal"] = Field("elliptic", description="friction cone (elliptic is Coulomb's) [-]")
    integrator: Literal["Euler", "implicitfast", "RK4"] = Field("Euler", description="MuJoCo's integrator [-]")
    control_rate: Real = Field(1000.0, gt=0, le=1e6, description="controller ticks per second; the torques are held "
                                                                 "between ticks; a whole number of timesteps [Hz]")
    slip_tolerance: Real = Field(0.01, gt=0, le=1.0, description="slip of the stance foot from rolling, within one "
                                                                 "step, that ends a run as slip [m]")

    @model_validator(mode="after")
    def _consistent(self) -> "MujocoOptions":
        ticks = 1.0 / (self.control_rate * self.timestep)
        if ticks < 1.0 - 1e-9 or abs(ticks - round(ticks)) > 1e-6 * ticks:
            raise ValueError(f"control_rate: 1 / (control_rate x timestep) = {ticks:.6g} must be a whole number "
                             f">= 1 (control_rate {self.control_rate:g} Hz, timestep {self.timestep:g} s)")
        if self.solref[0] <= 0 or self.solref[1] <= 0:
            raise ValueError(f"solref: expected a positive time constant and damping ratio, got {list(self.solref)}")
        if self.solref[0] < 2.0 * self.timestep * (1 - 1e-12):
            raise ValueError(f"solref: the time constant {self.solref[0]:g} s is below 2 timesteps "
                             f"({2 * self.timestep:g} s): MuJoCo would clamp it; lower timestep")
        d0, dwidth, width, mid, power = self.solimp
        if not (0 < d0 < 1 and 0 < dwidth < 1 and width > 0 and 0 < mid < 1 and power >= 1):
            raise ValueError(f"solimp: expected 0 < d0, d_width < 1, width > 0, 0 < midpoint < 1, power >= 1, "
                             f"got {list(self.solimp)}")
        return self

    def contact(self, gait_friction: float = math.inf):
        """The export's ``MujocoContact`` of these settings."""
        from ..export.mjcf import MujocoContact

        friction = self.friction
        if friction is None:
            friction = gait_friction if math.isfinite(gait_friction) else 1.0
        return MujocoContact(timestep=self.timestep, solref=tuple(self.solref), solimp=tuple(self.solimp),
                             friction=float(friction), cone=self.cone, integrator=self.integrator)
