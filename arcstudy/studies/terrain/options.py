"""The ``terrain:`` config section: the study's options model (``arcstudy schema`` documents it)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AfterValidator, AllowInfNan, Field, Strict, model_validator

from ..options import ActuatorOptions, Count, Real, Rough

Roughness = Annotated[float, Strict(), AllowInfNan(False), Field(ge=0, le=0.1)]


def _not_empty(values: tuple) -> tuple:
    if not values:
        raise ValueError("empty list: give at least one value")
    return values


class TerrainOptions(Rough):
    """``terrain:`` section: Monte Carlo walks on random ground, the Markov chain, the GSN."""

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
    mesh_start_scan: Real = Field(
        1e-3, ge=0, le=0.01, description="spacing of the landing heights at which the mesh checks that the step "
                                         "after starts inside its admissible set (normal force, friction cone, "
                                         "th3' just after the impact; no simulation of its own), to find the "
                                         "windows of heights that fall between surviving nodes; 0: no scan [m]")
    cache_mesh: bool = Field(True, description="keep the mesh's one-step simulations in the cache directory "
                                               "($ARCSTUDY_CACHE_DIR/terrain-mesh) and reuse them [-]")
    gsn_eps: Real = Field(1e-3, gt=0, lt=0.05, description="height of the +- single steps of the GSN's central difference [m]")
    gsn_steps: Count = Field(30, ge=1, le=10000, description="steps of the GSN's impulse responses (a geometric tail follows) [-]")
    mc_rtol: Real | None = Field(
        None, gt=0, lt=1e-3, description="integration tolerance (relative and absolute) of the Monte Carlo walks "
                                         "alone (not the mesh's); 1e-4 keeps the MFPT inside its Monte Carlo "
                                         "interval at ~40 % of the cost of 1e-8 (docs/decisions/D231); null: rtol "
                                         "and atol [-]")
    record: bool = Field(False, description="also keep every step of every walk (landing height, pre-impact xi, "
                                            "duration) in the table terrain_steps; off, a walk leaves one row [-]")
    push_std: Annotated[float, Strict(), AllowInfNan(False), Field(ge=0, le=50)] | Annotated[
        tuple[Annotated[float, Strict(), AllowInfNan(False), Field(ge=0, le=50)], ...], AfterValidator(_not_empty)] = Field(
        0.0, description="standard deviation of a horizontal impulse at the hip at the start of each step (just "
                         "after the impact; the trailing foot, still at the ground, takes the ground's "
                         "normal impulse where the push would drive it in), normal, drawn per step; a list "
                         "gives one row per value and height_std [N s]")
    push_mesh_xi: Count = Field(25, ge=3, le=200, description="xi nodes of the meshes of the chain under pushes (push_std > 0); "
                                                           "they span xi from the basin's lower edge where the "
                                                           "pushes' xi spread reaches it [-]")
    push_nodes: Count = Field(5, ge=1, le=21, description="Gauss-Hermite nodes of the push in the Markov chain "
                                                          "(one mesh of the step map per node) [-]")
    mass_std: Real = Field(0.0, ge=0, lt=0.5, description="relative standard deviation of the plant's torso, "
                                                          "thigh and shank masses (and inertias with them), "
                                                          "drawn per walk; the controller keeps the nominal "
                                                          "model; no Markov chain [-]")
    sensor_std: Real = Field(0.0, ge=0, lt=1.0, description="standard deviation of an offset on the measured th3 "
                                                            "[rad] and on each measured rate [m/s, rad/s], drawn "
                                                            "per step and held through it; no Markov chain")
    torque_limit: Annotated[Real, Field(gt=0)] | tuple[Annotated[Real, Field(gt=0)], Annotated[Real, Field(gt=0)]] | None = Field(
        None, description="saturation of the plant's actuators: one limit for all, or [knees N, hips N m]; "
                          "null: none (needs engine: fast and no control:)")

    @model_validator(mode="after")
    def _disturbances_need_the_compiled_loop(self) -> "TerrainOptions":
        pushes = self.push_std if isinstance(self.push_std, tuple) else (self.push_std,)
        if max(pushes) > 0 and self.control is not None:
            raise ValueError("push_std needs the designed path: it is not combined with a control: section")
        compiled = self.mass_std > 0 or self.sensor_std > 0 or self.torque_limit is not None
        if compiled and (self.engine != "fast" or self.control is not None):
            raise ValueError("mass_std, sensor_std and torque_limit need engine: fast and no control: section "
                             "(the compiled step loop)")
        return self

    def actuator_model(self):
        """The motors of the walks' electrical measure (with a ``control:`` section): the
        ``ActuatorOptions`` defaults (the section has no ``actuators`` field, so its hash, and every
        terrain table without control, is unchanged)."""
        return ActuatorOptions().to_model()
