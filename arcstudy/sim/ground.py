"""The ground of one step: the level the swing foot leaves and the level it lands on.

Step k lands on flat ground ``h_k`` above its stance foot's ground (> 0 a step up). The frame moves
with the stance foot, so a level changes only the touchdown test, the trip tests and what is
recorded (docs/decisions.md D30, D31).
"""

from __future__ import annotations

from dataclasses import dataclass

#: Fraction of the step's th3 range done before the touchdown test is switched on (D14).
GUARD_FRACTION = 0.3


@dataclass(frozen=True)
class GroundLevels:
    """The ground of one step, relative to its stance foot's ground [m].

    The swing foot leaves level ``takeoff`` (minus the previous step's height) and lands on level
    ``landing``. Up to th3 = 0 (the swing foot passing the stance leg, where the next level begins)
    it travels over the lower of the level it left and the stance level: after a step down the foot
    leaves the upper level over its edge, after a step up it comes from below.
    """

    takeoff: float = 0.0
    landing: float = 0.0

    @property
    def behind(self) -> float:
        """Height of the ground under the swing foot while th3 > 0 [m]."""
        return min(self.takeoff, 0.0)

    @property
    def trip_checked(self) -> bool:
        """Landing above the ground the foot travels over: touchdown is armed at th3 = 0 at the
        earliest, and the foot must be above the landing level there (else ``trip``)."""
        return self.landing > self.behind

    def th3_arm(self, path) -> float:
        """th3 at which the touchdown test is switched on [rad]."""
        guard = path.th3_i - GUARD_FRACTION * (path.th3_i - path.th3_f)
        return min(guard, 0.0) if self.trip_checked else guard

    def under(self, th3: float) -> float:
        """Height of the ground under the swing foot at th3 [m]."""
        return self.behind if th3 > 0.0 else self.landing


FLAT = GroundLevels()


def ground_levels(ground, k: int, previous: GroundLevels) -> GroundLevels:
    """The levels of step k: it lands on ``ground[k]`` (0 past the list) and leaves the level the
    previous step landed on (seen from the new stance foot: minus that step's height)."""
    landing = float(ground[k]) if ground is not None and k < len(ground) else 0.0
    takeoff = -previous.landing if k > 0 else 0.0
    if landing == 0.0 and takeoff == 0.0:
        return FLAT
    return GroundLevels(takeoff, landing)
