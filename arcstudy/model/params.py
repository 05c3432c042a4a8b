"""Physical parameters of the biped and of the gait, declared once.

Each parameter is one ``Param`` in ``ROBOT`` or ``GAIT``: its attribute (``torso_mass``), its config
key (``torso.mass``), unit, bounds, default and description. The dataclasses ``RobotParams`` and
``GaitParams`` the physics reads are generated from these tuples, and so are the config sections
(``arcstudy.sweep.config``), the sweepable keys, ``docs/config.md`` and the report's axis labels.
Adding a parameter is one ``Param`` here plus the physics that uses it.

Every default is the paper's (Table 1 and its reading, ``docs/model.md`` §1); SI units throughout.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import asdict, field, make_dataclass
from typing import Any

import numpy as np

from ..declare import Param

#: Slopes dh_d/dth3 of the four outputs just before impact, read off the paper's eq. 59 at th3 = -0.12
#: (interlink angle, torso angle, stance leg length, swing leg length) [rad/rad, rad/rad, m/rad, m/rad].
PAPER_FINAL_SLOPES = (-1.959028, -1.024e-5, 0.2013856, -0.476356)

#: The machine: five links, two identical legs ending in circular-arc feet. Config section ``robot:``.
ROBOT: tuple[Param, ...] = (
    Param("radius", "radius", "m", 0.5, "foot radius R; 0 is a point foot", ge=0, symbol=r"foot radius $R$"),
    Param("leg_length", "leg_length", "m", 0.8,
          "leg length, hip to leg tip, at impact (a datum of the reference path, kept here because "
          "the stability edge is tied to it)", gt=0, symbol=r"leg length at impact $l$"),
    Param("gravity", "gravity", "m s^-2", 9.81, "gravitational acceleration g", gt=0),
    Param("torso.mass", "torso_mass", "kg", 15.0, "torso mass m_T", gt=0),
    Param("torso.inertia", "torso_inertia", "kg m^2", 0.3, "torso inertia about its own CoM I_T", ge=0),
    Param("torso.com", "torso_com", "m", 0.1, "distance hip -> torso CoM, up the torso, S", ge=0),
    Param("thigh.mass", "thigh_mass", "kg", 1.0, "thigh mass m_f", gt=0),
    Param("thigh.inertia", "thigh_inertia", "kg m^2", 0.01, "thigh inertia about its own CoM I_f", ge=0),
    Param("thigh.com", "thigh_com", "m", 0.2, "distance hip -> thigh CoM, down the leg, f", ge=0),
    Param("shank.mass", "shank_mass", "kg", 1.0, "shank + foot mass m_s", gt=0),
    Param("shank.inertia", "shank_inertia", "kg m^2", 0.05, "shank inertia about its own CoM I_s", ge=0),
    Param("shank.com", "shank_com", "m", 0.4, "distance leg tip -> shank CoM, up the leg, s", ge=0),
)

#: Sub-sections of ``robot:`` (the first part of a dotted key) and what each holds.
ROBOT_GROUPS: dict[str, str] = {
    "torso": "torso link (one rigid link above the hip)",
    "thigh": "thigh link (each leg; both legs are identical)",
    "shank": "shank + foot link (each leg; both legs are identical)",
}

#: The reference path's design data (``docs/model.md`` §3) and the contact model. Section ``gait:``.
GAIT: tuple[Param, ...] = (
    Param("step_angle", "step_angle", "rad", 0.24,
          "angle between the legs at impact, h1; the step runs from th3 = +step_angle/2 to -step_angle/2",
          gt=0, lt=math.pi, symbol=r"step angle $h_1(\theta_{3f})$"),
    Param("torso_angle", "torso_angle", "rad", -0.018, "absolute torso angle at impact; negative leans forward",
          gt=-math.pi / 2, lt=math.pi / 2, symbol="torso angle at impact"),
    Param("final_slopes", "final_slopes", "rad/rad, rad/rad, m/rad, m/rad", PAPER_FINAL_SLOPES,
          "dh_d/dth3 just before impact for (h1, h2, l1, l2)", sweepable=False),
    Param("stance_extension", "stance_extension", "m", 0.01,
          "stance leg length at th3 = 0 minus leg length at impact", gt=-1, lt=1),
    Param("swing_retraction", "swing_retraction", "m", 0.02,
          "leg length at impact minus swing leg length at th3 = 0", gt=-1, lt=1),
    Param("torso_mid_ratio", "torso_mid_ratio", "-", 1.1, "torso angle at th3 = 0 over torso angle at impact"),
    Param("extra_coefficients", "extra_coefficients", "rad, rad, m, m", (),
          "higher-degree terms of the path: 4 lists (h1, torso, l1, l2) of n <= 4 coefficients (degree "
          "4 + n), of terms that keep the impact and th3 = 0 conditions (control.reference.extra_terms); "
          "[] = the paper's quartic", sweepable=False),
    Param("friction", "friction", "-", math.inf,
          "Coulomb friction coefficient at the feet; null (default) = no limit, the paper's no-slip "
          "assumption: the friction each gait needs is reported instead", gt=0, nullable=True),
)

#: The four controlled outputs of the path, in order: (name in column names, unit, what it is).
PATH_OUTPUTS = (("h1", "rad", "interlink angle"), ("torso", "rad", "absolute torso angle"),
                ("l1", "m", "stance leg length"), ("l2", "m", "swing leg length"))

#: Highest polynomial degree of the reference path (``extra_coefficients`` of length <= 4): there
#: its monomial coefficients still evaluate to ~1e-14 per unit coefficient (docs/decisions.md D100).
MAX_PATH_DEGREE = 8


def extra_coefficients_problem(value: Any) -> str | None:
    """Why ``value`` is not a valid ``extra_coefficients`` (4 equal-length lists of finite numbers,
    at most ``MAX_PATH_DEGREE - 4`` each, or empty), or None."""
    try:
        rows = [list(row) for row in value]
    except TypeError:
        return "expected a list of 4 lists of numbers (h1, torso, l1, l2), or []"
    if not rows:
        return None
    if len(rows) != 4:
        return f"expected 4 lists (h1, torso, l1, l2) or [], not {len(rows)}"
    lengths = [len(row) for row in rows]
    if len(set(lengths)) != 1:
        return f"expected 4 lists of equal length (n = degree - 4), not of lengths {lengths}"
    if lengths[0] > MAX_PATH_DEGREE - 4:
        return (f"expected at most {MAX_PATH_DEGREE - 4} coefficients per output (path degree <= "
                f"{MAX_PATH_DEGREE}), not {lengths[0]}")
    if not all(isinstance(c, numbers.Real) and not isinstance(c, bool) and math.isfinite(c)
               for row in rows for c in row):
        return "expected finite numbers"
    return None


def _gait_post_init(self) -> None:
    """``extra_coefficients`` as a tuple of 4 tuples of floats (or ()), checked."""
    extra = self.extra_coefficients
    problem = extra_coefficients_problem(extra)
    if problem is not None:
        raise ValueError(f"gait.extra_coefficients: {problem}")
    rows = tuple(tuple(float(c) for c in row) for row in extra)
    # four empty lists are the quartic too: one value, so equal gaits compare (and hash) equal
    object.__setattr__(self, "extra_coefficients", rows if rows and rows[0] else ())


def _path_degree(self) -> int:
    """Polynomial degree of the reference path [-] (4: the paper's quartic)."""
    return 4 + (len(self.extra_coefficients[0]) if self.extra_coefficients else 0)


#: Order of the physical parameters in the compiled functions (leg_length is not a dynamic parameter).
MODEL_PARAMETERS = (
    "radius",
    "torso_mass", "torso_inertia", "torso_com",
    "thigh_mass", "thigh_inertia", "thigh_com",
    "shank_mass", "shank_inertia", "shank_com",
    "gravity",
)


def _docstring(summary: str, params: tuple[Param, ...]) -> str:
    lines = [summary, "", "Generated from its declaration (``arcstudy.model.params``).", "",
             "Parameters", "----------"]
    for p in params:
        kind = "tuple" if isinstance(p.default, tuple) else "float"
        lines += [f"{p.attr} : {kind}", f"    {p.description} [{p.unit}]; config key ``{p.key}``."]
    return "\n".join(lines)


def _replace(self, **changes):
    return type(self)(**{**asdict(self), **changes})


def _declared_dataclass(name: str, params: tuple[Param, ...], summary: str, namespace: dict) -> type:
    """A frozen dataclass with one field per ``Param`` (its attribute and default), in order."""
    fields = [(p.attr, tuple if isinstance(p.default, tuple) else float, field(default=p.default))
              for p in params]
    cls = make_dataclass(name, fields, frozen=True, namespace={"replace": _replace, **namespace})
    cls.__module__ = __name__  # pickles by reference, like a class written here
    cls.__doc__ = _docstring(summary, params)
    return cls


def _total_mass(self) -> float:
    """M [kg]."""
    return self.torso_mass + 2.0 * (self.thigh_mass + self.shank_mass)


def _vector(self) -> np.ndarray:
    """The parameter vector the compiled model functions take (order of ``MODEL_PARAMETERS``)."""
    return np.array([getattr(self, name) for name in MODEL_PARAMETERS], dtype=float)


RobotParams = _declared_dataclass(
    "RobotParams", ROBOT, "The machine: five links, two identical legs ending in circular-arc feet.",
    {"total_mass": property(_total_mass), "vector": _vector})

GaitParams = _declared_dataclass(
    "GaitParams", GAIT, "The reference path's design data and the contact model.",
    {"__post_init__": _gait_post_init, "degree": property(_path_degree)})


def params_from_sections(params: tuple[Param, ...], section: Mapping[str, Any] | None, cls: type,
                         **overrides: Any):
    """A parameter object from a nested config section (``{"torso": {"mass": 15.0}, ...}``).

    Keys the section lacks keep their defaults, ``null`` of a nullable parameter is its default
    (``friction: null`` = no limit), and ``overrides`` (by attribute) win.
    """
    values: dict[str, Any] = {}
    for p in params:
        node: Any = section or {}
        for part in p.key.split("."):
            node = node.get(part) if isinstance(node, Mapping) else None
        if node is not None:
            values[p.attr] = tuple(node) if isinstance(p.default, tuple) else node
    return cls(**{**values, **overrides})


def robot_from_config(section: Mapping[str, Any] | None, **overrides: Any):
    """``RobotParams`` from a resolved ``robot:`` section (missing keys keep their defaults)."""
    return params_from_sections(ROBOT, section, RobotParams, **overrides)


def gait_from_config(section: Mapping[str, Any] | None, **overrides: Any):
    """``GaitParams`` from a resolved ``gait:`` section (missing keys keep their defaults)."""
    return params_from_sections(GAIT, section, GaitParams, **overrides)
