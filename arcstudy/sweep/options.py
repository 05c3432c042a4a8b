"""The config sections of the studies that take options (``calibration:``, ``simulation:``, …).

Each model is strict (``extra="forbid"``), every field typed, ranged and described with its unit;
``arcstudy schema`` documents them from here.
"""

from __future__ import annotations

from typing import Annotated, ClassVar, Literal

from pydantic import AllowInfNan, BaseModel, ConfigDict, Field, Strict

Real = Annotated[float, Strict(), AllowInfNan(False)]
Count = Annotated[int, Strict()]

#: The paper's common cyclic xi for Table 2 and Figs 8-12 [(kg m^2/s)^2].
PAPER_XI_C = 16.27


Engine = Literal["fast", "reference"]
ENGINE_HELP = ("simulator: 'fast' (numba-compiled DOP853, events refined on the step size) or "
               "'reference' (scipy solve_ivp DOP853); they agree to ~1e-12 [-]")


class _Options(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class _Calibrated(_Options):
    calibrate_xi: Real | None = Field(
        PAPER_XI_C, gt=0,
        description="choose the torso angle at impact so that the cycle's xi_c equals this "
                    "(as the paper does for Figs 8-12); null keeps gait.torso_angle [(kg m^2/s)^2]")


class CalibrationOptions(_Options):
    """``calibration:`` section (Table 2)."""

    xi_c: Real = Field(PAPER_XI_C, gt=0, description="target pre-impact xi of the cycle [(kg m^2/s)^2]")
    search: tuple[Real, Real] = Field((-0.3, 0.3), description="torso angles searched, [low, high] [rad]")


class ProfileOptions(_Calibrated):
    """``profile:`` section (Fig 7)."""

    points: Count = Field(61, ge=3, le=5001, description="th3 samples over the step [-]")


class EnergyOptions(_Calibrated):
    """``energy:`` section (Fig 12)."""

    points: Count = Field(4001, ge=101, le=100001, description="th3 samples for the work integrals [-]")


class ComOptions(_Calibrated):
    """``com:`` section (Figs 5-6)."""

    points: Count = Field(61, ge=3, le=5001, description="th3 samples of the CoM path [-]")
    xi: Real = Field(PAPER_XI_C, gt=0, description="pre-impact xi at which the impact velocities are taken [(kg m^2/s)^2]")


class BasinOptions(_Calibrated):
    """``basin:`` section (Fig 10)."""

    grid: Count = Field(40, ge=2, le=10000, description="initial pre-impact xi values iterated with the map [-]")
    max_steps: Count = Field(300, ge=1, le=100000, description="map iterations per initial xi [-]")
    check: bool = Field(True, description="re-check both sides of each edge with the full simulation")
    check_margin: Real = Field(0.02, gt=0, lt=0.5, description="relative distance from an edge of the checked points [-]")
    engine: Engine = Field("fast", description=ENGINE_HELP)


class _Simulated(_Calibrated):
    engine: Engine = Field("fast", description=ENGINE_HELP)
    omega: Real = Field(50.0, gt=0, description="critically damped PD bandwidth: Kp = omega^2, Kd = 2 omega [rad/s]")
    kp: tuple[Real, Real, Real, Real] | None = Field(None, description="Kp for (h1, h2, l1, l2), overrides omega [s^-2]")
    kd: tuple[Real, Real, Real, Real] | None = Field(None, description="Kd for (h1, h2, l1, l2), overrides omega [s^-1]")


class SimulationOptions(_Simulated):
    """``simulation:`` section (Figs 3, 4, 11)."""

    steps: Count = Field(20, ge=1, le=100000, description="steps to simulate [-]")
    xi_pre: Real | None = Field(None, gt=0, description="pre-impact xi before the first step; default: the cycle's xi_c [(kg m^2/s)^2]")
    xi_scale: Real = Field(1.0, gt=0, description="multiplies the starting xi (a speed perturbation) [-]")
    h_error: tuple[Real, Real, Real, Real] = Field((0.0, 0.0, 0.0, 0.0), description="initial error added to h = (h1, h2, l1, l2) [rad, rad, m, m]")
    dh_error: tuple[Real, Real, Real, Real] = Field((0.0, 0.0, 0.0, 0.0), description="initial error added to h' [rad/s, rad/s, m/s, m/s]")
    rtol: Real = Field(1e-10, gt=0, lt=1e-3, description="relative tolerance of the integration [-]")
    atol: Real = Field(1e-10, gt=0, lt=1e-3, description="absolute tolerance of the integration [-]")
    sample_rate: Real = Field(100.0, ge=0, le=1e5, description="trajectory samples per simulated second; 0 records none [Hz]")
    max_step_time: Real = Field(10.0, gt=0, description="a step lasting longer ends the run as no_touchdown [s]")
    ground: tuple[Annotated[Real, Field(ge=-0.5, le=0.5)], ...] = Field(
        (), max_length=100000,
        description="height of the level each step lands on, relative to its stance foot's ground, one per "
                    "step, each within +-0.5 (> 0 a step up; steps after the list are level) [m]")


class FloquetOptions(_Simulated):
    """``floquet:`` section."""

    eps: Real = Field(1e-6, gt=0, lt=1e-2, description="relative central-difference step of the Jacobian [-]")
    rtol: Real = Field(1e-12, gt=0, lt=1e-6, description="integration tolerance (relative and absolute) [-]")


class PassiveOptions(_Options):
    """``passive:`` section (the passive compass-gait walker with arc feet; ``robot.radius`` is its
    foot radius and ``robot.gravity`` its g; the biped's other robot and gait keys do not apply)."""

    #: Fields a sweep may name (``sweep: {slope: [0.01, 0.002]}``), as ``slope`` or ``passive.slope``;
    #: not ``leg_length``, whose bare name is the robot's (``robot.leg_length``) in a sweep.
    SWEEPABLE: ClassVar[tuple[str, ...]] = ("slope", "hip_mass", "leg_mass", "leg_com", "leg_inertia")

    slope: Real = Field(0.01, gt=0, lt=0.5, description="slope angle gamma, downhill positive [rad]")
    hip_mass: Real = Field(10.0, gt=0, description="point mass at the hip [kg]")
    leg_mass: Real = Field(5.0, gt=0, description="mass of each leg [kg]")
    leg_com: Real = Field(0.5, ge=0, description="distance hip -> leg CoM, down the leg [m]")
    leg_inertia: Real = Field(0.0, ge=0, description="each leg's inertia about its CoM [kg m^2]")
    leg_length: Real = Field(1.0, gt=0, description="hip to the bottom of the foot, l [m]")
    basin: bool = Field(True, description="also find the basin in the scaled initial stance rate (costs ~100 steps per edge) [-]")
    basin_steps: Count = Field(50, ge=1, le=10000, description="steps a start must survive, ending closer to the gait, to be in the basin [-]")
