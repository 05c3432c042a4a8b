"""Table 1 (the robot's physical parameters): read from the manifest alone, so a folder of any
study kind whose config lists ``table01`` in ``reproduces:`` gets it."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from ...model.params import ROBOT, RobotParams
from ..findings import join_words
from ..manifest import robot_of
from ..robots import COMPARED
from ..registry import FigureSet

FIGURES = FigureSet(None)

#: The robot parameters Table 1's rows show by link; any other declared one gets a row of its own.
LINK_ROWS = ("torso_mass", "torso_inertia", "torso_com", "thigh_mass", "thigh_inertia", "thigh_com",
             "shank_mass", "shank_inertia", "shank_com", "leg_length", "gravity")


# --------------------------------------------------------------------------------------------------
# Tables 1 and 2

@FIGURES.paper_figure(
    "table01",
    title="Table 1 — Physical parameters used",
    shows="The robot of this result directory, from its resolved config (every value can be changed there).",
    paper=("m_s = 1 kg, I_s = 0.05 kg m², s = 0.4 m; m_f = 1 kg, f = 0.2 m (I_f illegible); m_T = 15 kg, "
           "S = 0.1 m (I_T illegible); leg length 0.8 m at impact."),
)
def table01_parameters(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> pd.DataFrame:
    """Table 1: link masses, inertias, CoM positions (and from where), leg length and g."""
    robot = robot_of(manifest)
    rows = [
        ("torso", robot.torso_mass, robot.torso_inertia, robot.torso_com, "hip, up the torso (S)"),
        ("thigh (each leg)", robot.thigh_mass, robot.thigh_inertia, robot.thigh_com, "hip, down the leg (f)"),
        ("shank + foot (each leg)", robot.shank_mass, robot.shank_inertia, robot.shank_com,
         "leg tip, up the leg (s)"),
        ("whole robot (M)", robot.total_mass, np.nan, np.nan, ""),
        (f"leg length at impact l = {robot.leg_length:.3g} m", np.nan, np.nan, np.nan, "hip to leg tip"),
        (f"gravity g = {robot.gravity:.3g} m s⁻²", np.nan, np.nan, np.nan, ""),
    ]
    rows += [(f"{param.description} = {getattr(robot, param.attr):.3g} {param.unit}", np.nan, np.nan, np.nan, "")
             for param in ROBOT if param.attr in COMPARED and param.attr not in LINK_ROWS]
    return pd.DataFrame(rows, columns=["link", "mass [kg]", "inertia [kg m²]", "CoM position [m]",
                                       "CoM measured from"])


@FIGURES.caption("table01")
def table01_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """Which values differ from the paper's legible Table 1 entries and the readings of docs/model.md §1."""
    robot = robot_of(manifest)
    default = RobotParams()
    order = sorted(COMPARED, key=lambda name: name in ("leg_length", "gravity"))  # the table's: links first
    changed = [name for name in order if not np.isclose(getattr(robot, name), getattr(default, name))]
    text = f"Total mass M = {robot.total_mass:.3g} kg."
    if changed:
        text += " Changed from the paper's values: " + join_words(
            [f"{n.replace('_', ' ')} = {getattr(robot, n):.3g} (paper {getattr(default, n):.3g})" for n in changed]) + "."
    else:
        text += (" All values are the paper's; I_f = 0.01 and I_T = 0.3 kg m² are readings where Table 1 "
                 "is illegible.")
    return text
