"""What each result folder's section is called and where it goes: the report reads as questions.

A reader first wants the paper reproduced (its tables and figures in the paper's order), then the
questions the paper leaves open, each once: which foot radius to choose, how each walks on rough
ground, what arc feet do for a passive walker; then anything else the report was given. A section
is titled by the question its figures answer, with the paper's figure numbers where it has them;
two folders that answer one question (the radius choice under other limits or for another robot)
are told apart by what differs, so no two sections share a title.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from .robots import COMPARED, is_paper_robot, robot_values
from .manifest import options_of, reproduces_of, sweep_of

#: The parts of the report, in reading order.
PARTS = ("The paper reproduced", "Which foot radius?", "Rough ground", "Passive walking", "Other result folders")

#: A paper figure's (or table's) question, by the first key a folder's config reproduces, in the
#: paper's order.
PAPER_QUESTIONS = {
    "table01": "Which robot is simulated?",
    "table02": "Which torso angle gives every foot radius the paper's cycle?",
    "fig03": "What does a step of the full model look like?",
    "fig04": "What does a step of the full model look like?",
    "fig05": "Where does the centre of mass go over a step, and does it ever take off?",
    "fig06": "Where does the centre of mass go over a step, and does it ever take off?",
    "fig07": "How do the map's terms build up over a step?",
    "fig08": "How does the foot radius move the stability edge, at each step angle?",
    "fig09": "Is the cycle stable below the leg length, neutral at it, unstable above?",
    "fig10": "Do larger feet widen the basin of attraction?",
    "fig11": "Does the full model converge as the map predicts, more slowly as R grows?",
    "fig12": "Do larger feet walk on less energy?",
}
#: A study's question (its part, its question) when its folder reproduces no paper figure.
STUDY_QUESTIONS = {
    "floquet": (0, "Is the map's δ² the full model's slow multiplier?"),
    "soft_contact": (0, "Does the same gait walk alike on a soft-contact engine (MuJoCo)?"),
    "optimize": (1, "Which foot radius, once the gait is optimised?"),
    "step_height": (2, "How high a step up or down does each foot radius survive?"),
    "terrain": (2, "Which foot radius walks longest on random ground?"),
    "terrain_controlled": (2, "Does the foot still matter under feedback?"),
    "terrain_disturbed": (2, "How much pushing, model error and sensor noise does each foot radius take?"),
    "passive": (3, "What do arc feet do for a passive walker on a slope?"),
}
_PAPER_ORDER = tuple(PAPER_QUESTIONS)


@dataclass(frozen=True)
class Placement:
    """Where a section goes and what it is called."""

    part: int
    order: tuple
    title: str


def _paper_label(keys: Sequence[str]) -> str:
    """``["fig03", "fig04"]`` -> ``"Figs 3–4"``; ``["table02"]`` -> ``"Table 2"``."""
    figs = [int(k[3:]) for k in keys if k.startswith("fig")]
    tabs = [int(k[5:]) for k in keys if k.startswith("table")]
    labels = []
    for word, numbers in (("Fig.", figs), ("Table", tabs)):
        if not numbers:
            continue
        if len(numbers) == 1:
            labels.append(f"{word} {numbers[0]}")
        else:
            plural = "Figs" if word == "Fig." else "Tables"
            consecutive = numbers == list(range(numbers[0], numbers[0] + len(numbers)))
            labels.append(f"{plural} {numbers[0]}–{numbers[-1]}" if consecutive
                          else f"{plural} {', '.join(map(str, numbers))}")
    return ", ".join(labels)


def _sweep_words(manifest: Mapping) -> str:
    sweep = sweep_of(manifest)
    names = [re.sub(r"[._]", " ", str(key)).replace("radius", "foot radius") for key in sweep]
    if not names:
        return "one point"
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def _robot_words(manifest: Mapping) -> str:
    """``"the paper's robot"`` or what differs from it (``"torso mass 25 kg"``)."""
    if is_paper_robot(manifest):
        return "the paper's robot"
    origin = (manifest.get("composed_from") or {}).get("robot")
    if isinstance(origin, Mapping) and origin.get("name"):
        return f"robot {origin['name']}"
    from ..model.params import RobotParams

    default = RobotParams()
    units = {"mass": "kg", "inertia": "kg m²", "com": "m", "length": "m", "gravity": "m s⁻²"}
    changed = [f"{name.replace('_', ' ')} {value:.3g} {units.get(name.split('_')[-1], '')}".rstrip()
               for name, value in robot_values(manifest).items()
               if name in COMPARED and abs(value - getattr(default, name)) > 1e-12 * max(1.0, abs(value))]
    return ", ".join(changed) or "another robot"


def _optimize_words(manifest: Mapping) -> str:
    """What distinguishes one radius choice from another: robot, friction, δ² bound, clearance."""
    parts = [_robot_words(manifest)]
    options = options_of(manifest)
    friction = getattr(options, "friction", None)
    parts.append("no slip (μ = ∞)" if friction is None or friction == float("inf") else f"μ = {friction:g}")
    delta2 = getattr(options, "delta2_max", None)
    if isinstance(delta2, (int, float)):
        parts.append(f"δ² ≤ {delta2:g}")
    clearance = getattr(options, "clearance", None)
    if isinstance(clearance, (int, float)):
        parts.append(f"{clearance * 1e3:g} mm clearance")
    return ", ".join(parts)


def _disturbed(options) -> bool:
    """Whether a terrain study's options ask for disturbances besides the ground (push_std,
    mass_std, sensor_std, torque_limit)."""
    push = getattr(options, "push_std", 0.0)
    pushes = push if isinstance(push, (list, tuple)) else [push]
    return (any(p for p in pushes) or bool(getattr(options, "mass_std", 0.0))
            or bool(getattr(options, "sensor_std", 0.0)) or getattr(options, "torque_limit", None) is not None)


def placement(manifest: Mapping) -> Placement:
    """The part, the order within it and the question-title of a result folder's section."""
    name = str(manifest.get("name", ""))
    study = str(manifest.get("study", ""))
    if study == "terrain" and getattr(options_of(manifest), "control", None):
        study = "terrain_controlled"  # the controllers compared: its own question
    elif study == "terrain" and _disturbed(options_of(manifest)):
        study = "terrain_disturbed"  # pushes, a plant unlike the model, noise, saturation: its own question
    keys = [k for k in reproduces_of(manifest) if k in PAPER_QUESTIONS]
    if keys:
        question = PAPER_QUESTIONS[keys[0]]
        return Placement(0, (_PAPER_ORDER.index(keys[0]), name), f"{question} ({_paper_label(keys)})")
    if study in STUDY_QUESTIONS:
        part, question = STUDY_QUESTIONS[study]
        order = (len(_PAPER_ORDER) + list(STUDY_QUESTIONS).index(study), name)
        if study == "optimize":
            return Placement(part, order, f"{question} ({_optimize_words(manifest)})")
        if not is_paper_robot(manifest):
            question = f"{question} ({_robot_words(manifest)})"
        return Placement(part, order, question)
    if study == "stability":
        return Placement(len(PARTS) - 1, (0, name), f"How stable is the cycle across {_sweep_words(manifest)}? ({name})")
    return Placement(len(PARTS) - 1, (1, name), f"{name} ({study or 'unknown'} study)")


def unique_titles(titles: Sequence[str], names: Sequence[str]) -> list[str]:
    """Titles with any that repeat told apart by their folder's name."""
    seen = {t: titles.count(t) for t in titles}
    return [f"{t} — {n}" if seen[t] > 1 else t for t, n in zip(titles, names)]
