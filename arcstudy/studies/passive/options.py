"""The ``passive:`` config section: the study's options model (``arcstudy schema`` documents it)."""

from __future__ import annotations

from typing import ClassVar

from pydantic import Field, create_model

from ...model.passive import PASSIVE
from ..options import Count, Real, StudyOptions


def _declared_field(param):
    """(annotation, pydantic Field) of a declared parameter: its default, bounds, description [unit]."""
    return Real, Field(param.default, description=f"{param.description} [{param.unit}]", **param.bounds())


#: The walker's parameters as config fields, from their one declaration (``model.passive.PASSIVE``).
_PassiveWalker = create_model("_PassiveWalker", __base__=StudyOptions, __module__=__name__,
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
