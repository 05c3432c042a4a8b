"""The passive study: the compass-gait walker with arc feet on a slope."""

from __future__ import annotations

from ..spec import study
from .options import PassiveOptions
from .tables import PASSIVE

SPEC = study("passive", PassiveOptions, [PASSIVE],
             "Passive compass gait with arc feet on a slope: gait, speed and totter modes, basin.",
             warm_up="arcstudy.analysis.passive:warm_up")  # its own kernels, not the biped's
