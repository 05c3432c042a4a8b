"""The tables of the ``soft_contact`` study (the same gait on MuJoCo's plant), declared once.

Imports nothing of the physics, so ``arcstudy --help`` and ``validate`` stay fast.
"""

from __future__ import annotations

from ...declare import Column, Table
from ..tables import XI

_POINT = (
    Column("radius", "float64", "m", "foot radius R"),
    Column("step_angle", "float64", "rad", "angle between the legs at impact"),
    Column("torso_angle", "float64", "rad", "absolute torso angle at impact (calibrated)"),
    Column("leg_length", "float64", "m", "leg length at impact"),
)
_SETTING = (
    Column("setting", "int64", "-", "index of the MuJoCo setting in soft_contact.settings"),
    Column("timestep", "float64", "s", "MuJoCo's physics time step"),
    Column("solref_time", "float64", "s", "contact time constant (solref[0])"),
    Column("solref_damping", "float64", "-", "contact damping ratio (solref[1])"),
    Column("solimp_d0", "float64", "-", "contact impedance at zero penetration (solimp[0])"),
    Column("friction", "float64", "-", "Coulomb coefficient of the feet in MuJoCo"),
)
_REASON = Column("reason", "string", "-", "why the status is not ok, in words")

SOFT_CONTACT = Table("soft_contact", "The same gait on MuJoCo's soft-contact plant and on the rigid model, per "
                     "point and MuJoCo setting", (
    *_POINT, *_SETTING,
    Column("steps_per_run", "int64", "-", "steps of each run (nominal and perturbed)"),
    Column("mujoco_steps", "int64", "-", "steps the nominal MuJoCo run completed"),
    Column("xi_c", "float64", XI, "pre-impact xi of the map's cycle"),
    Column("xi_rigid", "float64", XI, "mean pre-impact xi of the rigid simulation's nominal run"),
    Column("xi_mujoco", "float64", XI, "mean pre-impact xi of MuJoCo's nominal run"),
    Column("xi_cycle_mujoco", "float64", XI, "MuJoCo's cycle: fixed point of the affine fit xi_k+1 = a xi_k + b "
                                             "over both runs (NaN for a > 0.97: too far an extrapolation)"),
    Column("xi_diff", "float64", "-", "xi_mujoco / xi_rigid - 1"),
    Column("period_map", "float64", "s", "step duration on the map's cycle"),
    Column("period_rigid", "float64", "s", "mean step duration, rigid simulation"),
    Column("period_mujoco", "float64", "s", "mean step duration, MuJoCo"),
    Column("period_diff", "float64", "-", "period_mujoco / period_rigid - 1"),
    Column("speed_map", "float64", "m s^-1", "average speed on the map's cycle"),
    Column("speed_rigid", "float64", "m s^-1", "average speed, rigid simulation (origin advance over time)"),
    Column("speed_mujoco", "float64", "m s^-1", "average speed, MuJoCo (origin advance over time)"),
    Column("delta2_map", "float64", "-", "slope of the analytic Poincaré map"),
    Column("delta2_rigid", "float64", "-", "decay per step of the perturbation, rigid simulation"),
    Column("delta2_mujoco", "float64", "-", "decay per step of the perturbation, MuJoCo"),
    Column("double_support", "float64", "s", "mean time both feet touch after a touchdown, MuJoCo (0 in the "
                                             "rigid model)"),
    Column("slip", "float64", "m", "largest slip of the stance foot from rolling within a step, MuJoCo"),
    Column("penetration", "float64", "m", "deepest penetration of the stance foot, MuJoCo"),
    Column("max_friction_ratio", "float64", "-", "largest |R_x / R_y| of the stance foot in single support, MuJoCo"),
    Column("rigid_status", "string", "-", "how the rigid simulation's nominal run ended"),
    _REASON,
))

SOFT_CONTACT_STEPS = Table("soft_contact_steps", "One step of a run of the soft_contact study", (
    *_POINT,
    Column("setting", "int64", "-", "index of the MuJoCo setting"),
    Column("engine", "string", "-", "rigid (the tool's simulation) or mujoco"),
    Column("start", "string", "-", "nominal (from the map's cycle) or perturbed (xi scaled by 1 + perturbation)"),
    Column("step", "int64", "-", "step number, from 0"),
    Column("xi_pre", "float64", XI, "pre-impact xi at the end of the step"),
    Column("duration", "float64", "s", "duration of the step"),
    Column("x_origin", "float64", "m", "world x of the step's origin"),
    Column("double_support", "float64", "s", "time both feet touch at the step's start (MuJoCo; 0 rigid)"),
    Column("slip", "float64", "m", "largest slip of the stance foot from rolling (MuJoCo; 0 rigid)"),
    Column("step_status", "string", "-", "ok, or how this step ended"),
))

TABLES = (SOFT_CONTACT, SOFT_CONTACT_STEPS)
