"""The mean first passage time in the optimize study: a criterion of the foot-radius decision
(``optimize.mfpt``) and an objective (``optimize.objective: mfpt``).

Both use the terrain study's Markov chain (``terrain.cycle_chain``: the step-to-step map of the
full simulation meshed over the pre-impact (xi, h), the fall absorbing), on the roughness
``optimize.mfpt`` states, from the gait's own cycle. Each gait is simulated on ground with its own
friction coefficient: the optimum's is the optimisation's limit; the paper's path keeps the
config's ``gait.friction`` (by default no limit, as its other ``paper_*`` columns: at mu = 0.6 it
has no admissible impact at all).
"""

from __future__ import annotations

import math
import time

from ..common import Gait, PointFailure, prepare
from ..terrain.point import cycle_chain

#: An MFPT above this is "never falls" (the chain's own cut-off for a singular I - Q) [steps].
MFPT_CAP = 1e12


def mfpt_columns(g: Gait | None, options, prefix: str = "") -> tuple[dict, str]:
    """``{prefix}mfpt``, ``{prefix}lambda2`` (and ``mfpt_seconds`` for the optimum) of one gait.

    Parameters
    ----------
    g : Gait or None
        The designed gait (None: nothing to measure, NaNs).
    options : OptimizeOptions
        Its ``mfpt`` section is set.
    prefix : str
        ``""`` for the optimum, ``"paper_"`` for the paper's path.

    Returns
    -------
    columns : dict
    reason : str
        Why the MFPT is NaN ("" when it is not).
    """
    t0 = time.perf_counter()
    out = {f"{prefix}mfpt": math.nan, f"{prefix}lambda2": math.nan}
    reason = ""
    if g is None:
        reason = "no gait"
    else:
        try:
            chain = cycle_chain(g, options.mfpt.terrain(options.engine), options.mfpt.height_std)
        except PointFailure as f:
            reason = f"{f.status}: {f.reason}"
        else:
            out.update({f"{prefix}mfpt": min(chain.mfpt, MFPT_CAP), f"{prefix}lambda2": chain.lambda2})
    if not prefix:
        out["mfpt_seconds"] = time.perf_counter() - t0
    return out, reason


def mfpt_objective(robot, options):
    """``(gait, xi_pre) -> -log MFPT`` of the design's own cycle, for ``GaitProblem``.

    A design that has no cycle, or whose cycle falls on level ground, walks one step: MFPT = 1,
    objective 0, the worst there is (an MFPT counts the falling step, so it is >= 1). The meshes
    are not cached: the solver visits each design once.
    """
    terrain = options.mfpt.terrain(options.engine).model_copy(update={"cache_mesh": False})
    std = options.mfpt.height_std

    def objective(gait, xi_pre: float) -> float:
        try:
            chain = cycle_chain(prepare(robot, gait), terrain, std)
        except PointFailure:
            return 0.0
        return -math.log(min(max(chain.mfpt, 1.0), MFPT_CAP))

    return objective
