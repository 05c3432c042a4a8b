"""How a simulated step can end: the one vocabulary of both engines.

``OUTCOMES`` is the single table of names and integer codes. The compiled kernels do not spell
the codes themselves: they import ``OUTCOME_<NAME>`` (each ``CODES[name]``) from here and return
them; Python turns them back into names with ``OUTCOMES[code]``. ``touchdown`` is the normal end of a step; every other name ends the run
and becomes its ``status``. The reasons in words are made here too, from the state where the step
ended, so both engines say the same thing.
"""

from __future__ import annotations

import math

#: Outcome names, indexed by their integer code.
OUTCOMES = (
    "touchdown",            # the swing foot came down to the level it lands on
    "rocked_back",          # th3' reversed: the step is not completed
    "lift_off",             # the stance foot's normal force reached zero
    "slip",                 # the ground reaction left the friction cone (finite friction only)
    "trip",                 # the swing foot strikes the ground ahead: below the level it lands on at th3 = 0
    "no_touchdown",         # none within max_step_time, |th3| past pi/2, or the foot turning upward
    "impact_inadmissible",  # the impact needs an impulse the contact cannot give (D5)
    "integration_failed",   # the model broke down (a state, step or error that is not a number, the
                            # step size underflowed or every try rejected): not a fall
    "scuff",                # the swing foot grazed the ground under or behind it deeper than allowed
    "fell_forward",         # lift-off or |th3| past pi/2 with the stance leg past the cycle's end
    "dig",                  # after a drop, the foot leaving the upper tread went into it before its edge
    "off_edge",             # the stance foot rolled past the upper tread's edge before the impact
)
CODES = {name: code for code, name in enumerate(OUTCOMES)}
#: The run's status when every step ended in touchdown and an admissible impact.
OK = "ok"

#: The codes by name, for the compiled kernels (``arcstudy.sim.kernels``), which return them.
OUTCOME_TOUCHDOWN = CODES["touchdown"]
OUTCOME_ROCKED_BACK = CODES["rocked_back"]
OUTCOME_LIFT_OFF = CODES["lift_off"]
OUTCOME_SLIP = CODES["slip"]
OUTCOME_TRIP = CODES["trip"]
OUTCOME_NO_TOUCHDOWN = CODES["no_touchdown"]
OUTCOME_IMPACT_INADMISSIBLE = CODES["impact_inadmissible"]
OUTCOME_INTEGRATION_FAILED = CODES["integration_failed"]
OUTCOME_SCUFF = CODES["scuff"]
OUTCOME_FELL_FORWARD = CODES["fell_forward"]
OUTCOME_DIG = CODES["dig"]
OUTCOME_OFF_EDGE = CODES["off_edge"]

#: |th3| past which a step without touchdown is given up as ``no_touchdown`` [rad].
TH3_LIMIT = 0.5 * math.pi


#: Reasons of a step that fails at its first instant, just after the impact (or at the run's start):
#: a limit no crossing test sees, because it never held in the step (D330).
START_REASONS = {
    "lift_off": "the vertical ground reaction is below zero at the step's start, just after the impact: "
                "the stance foot lifts off at once",
    "slip": "the ground reaction is outside the friction cone at the step's start, just after the impact: "
            "the stance foot slips at once",
    "rocked_back": "th3' > 0 at the step's start (th3 = {th3:.4f} rad), just after the impact: the robot "
                   "rolls back at once",
    "no_touchdown": "|th3| is past pi/2 at the step's start (th3 = {th3:.4f} rad)",
}


def start_margins(q, dq, reaction, friction: float) -> dict:
    """The limits a step must start inside (D330), in the order the start check tries them: outcome
    -> margin, each below zero failing the step at its first instant. R_y [N], mu R_y - |R_x| [N]
    (only with finite friction), -th3' [rad/s] and TH3_LIMIT - |th3| [rad] at the state (q, q') with
    its closed-loop ground reaction (R_x, R_y). The compiled kernels' START_CHECKS test the same."""
    rx, ry = float(reaction[0]), float(reaction[1])
    margins = {"lift_off": ry}
    if math.isfinite(friction):
        margins["slip"] = friction * ry - abs(rx)
    margins["rocked_back"] = -float(dq[4])
    margins["no_touchdown"] = TH3_LIMIT - abs(float(q[4]))
    return margins


def reason(outcome: str, x_end, duration: float, max_step_time: float, swing_height: float,
           levels) -> str:
    """Why a step ended without touchdown, in words.

    Parameters
    ----------
    outcome : str
        A name of ``OUTCOMES`` other than ``touchdown``.
    x_end : array_like (10,)
        The state where the step ended (step frame).
    duration : float
        How long the step lasted [s].
    max_step_time : float
        The simulator's time budget per step [s].
    swing_height : float
        The swing foot's lowest point at ``x_end`` above the stance ground [m].
    levels : GroundLevels
        The step's ground.
    """
    th3 = float(x_end[4])
    if duration == 0.0 and outcome in START_REASONS:
        # a limit that already failed at the step's first instant (the integrators' start checks)
        return START_REASONS[outcome].format(th3=th3)
    if outcome == "rocked_back":
        return f"th3' reversed at th3 = {th3:.4f} rad: the step is not completed"
    if outcome == "lift_off":
        return "the vertical ground reaction fell to zero: the stance foot lifts off"
    if outcome == "slip":
        return "the ground reaction left the friction cone: the stance foot slips"
    if outcome == "trip":
        return (f"at th3 = 0 the swing foot is {levels.landing - swing_height:.3g} m below the level it "
                f"is about to land on ({levels.landing:+.3g} m)")
    if outcome == "no_touchdown":
        # the events put th3 on the limit to ~1e-12; the step's end time is t0 + max_step_time,
        # whose difference with t0 is max_step_time only to round-off
        if abs(th3) >= TH3_LIMIT * (1.0 - 1e-9):
            return "|th3| passed pi/2 without touchdown"
        if duration >= max_step_time * (1.0 - 1e-6):
            return f"no touchdown within max_step_time = {max_step_time:g} s"
        return (f"the swing foot turned upward {swing_height - levels.landing:.3g} m above the level "
                f"it is about to land on ({levels.landing:+.3g} m)")
    if outcome == "integration_failed":
        if not all(math.isfinite(float(v)) for v in x_end):
            return not_finite_reason(x_end)
        return ("the integration failed: the step size fell below the spacing of numbers, the error "
                "estimate was not a number, or too many tries in a row were rejected")
    raise ValueError(f"no reason for outcome {outcome!r}")


def scuff_reason(clearance: float, duration: float, tolerance: float) -> str:
    """The reason of a ``scuff`` found after the step: the foot went below the ground under it."""
    return (f"the swing foot grazed the ground {-clearance:.2e} m deep for {duration * 1e3:.3g} ms "
            f"(scuff_tolerance {tolerance:.2g} m)")


def fell_forward(outcome: str, th3: float, th3_f: float, duration: float, max_step_time: float) -> bool:
    """Whether a step that ended without touchdown is a fall forward: the stance leg already past
    the angle at which the cycle's step ends (th3 < th3_f) with the swing foot in the air, when the
    normal force vanished, |th3| passed pi/2, or the swing foot turned upward above the level it
    was to land on (after a drop deeper than the leg reaches): the robot topples over its stance
    foot. A lift-off before th3_f comes from speed (the CoM's vertical acceleration) and stays
    ``lift_off``; a step that ran out of ``max_step_time`` stays ``no_touchdown``."""
    if not th3 < th3_f:
        return False
    return outcome == "lift_off" or (outcome == "no_touchdown" and duration < max_step_time * (1.0 - 1e-6))


def not_finite_reason(x) -> str:
    """The reason of an ``integration_failed`` at a state with NaN or infinite components."""
    names = ("l1", "l2", "th1", "th2", "th3", "dl1", "dl2", "dth1", "dth2", "dth3")
    bad = [name for name, v in zip(names, x) if not math.isfinite(float(v))]
    return f"the integration failed: the state is not finite ({', '.join(bad)})"


def fell_forward_reason(cause: str, th3: float, th3_f: float) -> str:
    """The reason of a ``fell_forward``: what ended the step (``reason``'s words), and why it is a fall."""
    return (f"{cause}, with the stance leg past the step's end (th3 = {th3:.4f} < th3_f = {th3_f:.4f} rad) "
            "and the swing foot in the air: the robot falls forward")
