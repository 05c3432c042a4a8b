"""The profile study (Fig 7): delta_ss, V, I_sigma and xi over one step."""

from __future__ import annotations

from ..spec import study
from .tables import PROFILE
from .options import ProfileOptions

SPEC = study("profile", ProfileOptions, [PROFILE], "delta_ss, V, I_sigma and xi over one step (Fig 7).",
             reproduces=("fig07",))
