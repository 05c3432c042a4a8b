"""Step-to-step control: the path of each step chosen at the impact that starts it.

A ``StepController`` is what a ``sim.hybrid.Simulator`` asks, at the start of a run and after each
impact, for the path of the next step. It re-times the path from the actual post-impact state
(``control.retiming``) and, with an ``EventLaw``, first chooses one design parameter of that path
(the next step's torso angle at impact, its middle torso angle, …) from what it measures:

- ``deadbeat``: the parameter whose re-timed path the analytic map says ends the step at xi_c.
  Because the re-timed path starts on the measured state, the zero dynamics predict the step
  exactly (``xi- = delta_ss^2 xi+ + V`` of that path, with the measured post-impact xi+, which the
  impact gives from the measured pre-impact xi); with ``preview`` the law also knows the height g
  the step lands on and aims at the step after: it predicts the touchdown on g, the impact there
  and the next step (with the designed parameter), and asks that one to end at xi_c.
- ``linear``: ``p = p_c - gain (F_xi dxi + F_g g) / F_p``, the deadbeat law linearised at the
  cycle (``gain`` 1: its linearisation, closed-loop multiplier (1 - gain) delta2 in xi).

The parameter is clipped to ``bounds``; a clipped value is logged as ``saturated``. The controller
holds no state between steps but its log (one entry per step), so a run is a function of its start
and its ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .poincare import zero_dynamics
from ..model.biped import Biped
from ..model.params import GaitParams
from ..control.reference import ReferencePath, design_reference, state_on_path
from ..control.retiming import StepEnd, retime, step_end

#: Parameters the event law may set: those of the gait that move only the middle condition (the
#: impact that ends the step is the designed one), then those that move the final conditions.
MIDDLE_PARAMETERS = ("torso_mid", "torso_mid_ratio", "stance_extension", "swing_retraction")
#: The final slopes dh/dth3 of the outputs (h1, torso, l1, l2), in ``gait.final_slopes``' order.
FINAL_SLOPES = ("final_slope_h1", "final_slope_torso", "final_slope_l1", "final_slope_l2")
FINAL_PARAMETERS = ("torso_angle", "step_angle", *FINAL_SLOPES)
PARAMETERS = MIDDLE_PARAMETERS + FINAL_PARAMETERS
#: Units of the parameters.
UNITS = {"torso_mid": "rad", "torso_mid_ratio": "-", "stance_extension": "m", "swing_retraction": "m",
         "torso_angle": "rad", "step_angle": "rad", "final_slope_h1": "rad/rad", "final_slope_torso": "rad/rad",
         "final_slope_l1": "m/rad", "final_slope_l2": "m/rad"}
#: Chebyshev nodes of the controller's zero dynamics (24 reach ~1e-12 relative on these paths).
CONTROL_NODES = 24
#: Relative residual |xi_pred - xi_c| / xi_c at which the deadbeat iteration stops [-].
DEADBEAT_TOLERANCE = 1e-9


@dataclass(frozen=True)
class EventLaw:
    """One path parameter chosen at each impact.

    Attributes
    ----------
    parameter : str or tuple of str
        One of ``PARAMETERS``, or several (the update is then the minimum-norm one, each parameter's
        change measured in its feasible half-width: ``StepController``).
    law : {"deadbeat", "linear"}
    gain : float
        Linear law: the fraction of the linearised deadbeat correction [-].
    preview : bool
        Whether the law knows the height of the ground the step lands on.
    bounds : (float, float), or one pair per parameter
        Values the parameter may take [its unit].
    xi_target : float
        The pre-impact xi the law aims at [(kg m^2/s)^2].
    """

    parameter: str
    law: str = "deadbeat"
    gain: float = 1.0
    preview: bool = False
    bounds: tuple = (-math.inf, math.inf)
    xi_target: float = math.nan

    @property
    def names(self) -> tuple:
        """The parameters, as a tuple (one name for a single parameter)."""
        return (self.parameter,) if isinstance(self.parameter, str) else tuple(self.parameter)


def parameter_value(gait: GaitParams, path: ReferencePath, name: str) -> float:
    """The designed value of a controller parameter [its unit]."""
    if name == "torso_mid":
        return float(path.conditions["h_m"][1])
    if name in FINAL_SLOPES:
        return float(gait.final_slopes[FINAL_SLOPES.index(name)])
    return float(getattr(gait, name))


def xi_of(biped: Biped, q, dq) -> float:
    """xi = sigma^2 / 2 about the stance contact point [(kg m^2/s)^2]."""
    return 0.5 * float(biped.momentum_row(q) @ dq) ** 2


@dataclass
class StepController:
    """The path of each step, from the state just after the impact that starts it.

    Parameters
    ----------
    biped : Biped
    gait : GaitParams
        The designed (calibrated) gait.
    path : ReferencePath
        Its designed path.
    law : EventLaw or None
        None: the re-timed path of the designed gait at every step.
    friction : float
        Coulomb coefficient of the impacts the preview predicts [-].
    """

    biped: Biped
    gait: GaitParams
    path: ReferencePath
    law: EventLaw | None = None
    friction: float = math.inf
    log: list = field(default_factory=list)
    #: Give a run's first step the designed path (``start``).
    hold_first: bool = False

    @property
    def height_blind(self) -> bool:
        """Its choices do not depend on the height ahead (no event law, or one without preview):
        a terrain mesh can scan the next step's start (``terrain.mesh.scan_available``)."""
        return self.law is None or not self.law.preview

    def __post_init__(self):
        self.nominal_end = step_end(self.path, self.gait.extra_coefficients)
        self._ends: dict = {}
        if self.law is not None:
            unknown = [name for name in self.law.names if name not in PARAMETERS]
            if unknown:
                raise ValueError(f"unknown controller parameter {unknown[0]!r}; expected one of "
                                 f"{', '.join(PARAMETERS)}")
            #: One parameter: a float (the value itself); several: a tuple of floats.
            self.many = len(self.law.names) > 1
            values = tuple(parameter_value(self.gait, self.path, name) for name in self.law.names)
            self.nominal_value = values if self.many else values[0]
            self._ends[self.nominal_value] = self.nominal_end
            self._slope = self._gradient = None
            self.sensitivity = self._sensitivity() if self.law.law == "linear" else None

    # --- the parameter -> the step's end -------------------------------------------------------
    def end(self, value) -> StepEnd:
        """The final and middle conditions with the parameter at ``value`` (a tuple with several
        parameters; cached per value)."""
        found = self._ends.get(value)
        if found is not None:
            return found
        if self.many:
            found = self._end_of_many(tuple(float(v) for v in value))
            if len(self._ends) > 64:
                self._ends.clear()
                self._ends[self.nominal_value] = self.nominal_end
            self._ends[value] = found
            return found
        name = self.law.parameter
        if name in MIDDLE_PARAMETERS:
            h_m = np.array(self.nominal_end.h_m, float)
            L = self.biped.robot.leg_length
            if name == "torso_mid":
                h_m[1] = value
            elif name == "torso_mid_ratio":
                h_m[1] = value * self.gait.torso_angle
            elif name == "stance_extension":
                h_m[2] = L + value
            else:
                h_m[3] = L - value
            found = step_end(self.path, self.gait.extra_coefficients, h_m=h_m)
        else:
            gait = self._final_gait({name: value})
            found = step_end(design_reference(self.biped, gait), gait.extra_coefficients)
        if len(self._ends) > 64:
            self._ends.clear()
            self._ends[self.nominal_value] = self.nominal_end
        self._ends[value] = found
        return found

    def _final_gait(self, values: dict) -> GaitParams:
        """The gait with final-condition parameters set (``values``: name -> value)."""
        changes = {name: v for name, v in values.items() if name not in FINAL_SLOPES}
        if any(name in FINAL_SLOPES for name in values):
            slopes = list(self.gait.final_slopes)
            for name, v in values.items():
                if name in FINAL_SLOPES:
                    slopes[FINAL_SLOPES.index(name)] = v
            changes["final_slopes"] = tuple(slopes)
        return self.gait.replace(**changes)

    def _end_of_many(self, values: tuple) -> StepEnd:
        """The step's end with several parameters set: the final ones re-design the path (its
        impact), then the middle ones replace that path's middle values."""
        named = dict(zip(self.law.names, values))
        final = {n: v for n, v in named.items() if n in FINAL_PARAMETERS}
        gait, path = self.gait, self.path
        if final:
            gait = self._final_gait(final)
            path = design_reference(self.biped, gait)
        middle = {n: v for n, v in named.items() if n in MIDDLE_PARAMETERS}
        if not middle:
            return step_end(path, gait.extra_coefficients)
        h_m = np.array(path.conditions["h_m"], float)
        L = self.biped.robot.leg_length
        for name, v in middle.items():
            if name == "torso_mid":
                h_m[1] = v
            elif name == "torso_mid_ratio":
                h_m[1] = v * gait.torso_angle
            elif name == "stance_extension":
                h_m[2] = L + v
            else:
                h_m[3] = L - v
        return step_end(path, gait.extra_coefficients, h_m=h_m)

    # --- predictions by the analytic map ----------------------------------------------------------
    def predict(self, end: StepEnd, q, dq) -> float:
        """Pre-impact xi at the end of the step from (q, dq) on level ground, on the re-timed path."""
        path, _ = retime(end, q, dq)
        zd = zero_dynamics(self.biped, path, CONTROL_NODES)
        return float(zd.xi(path.th3_f, xi_of(self.biped, q, dq)))

    def predict_after(self, end: StepEnd, q, dq, height: float) -> float:
        """Pre-impact xi of the step *after* the one from (q, dq), that one landing on ``height`` [m]
        and the next (with the designed parameter) on level ground: NaN when the predicted step
        does not reach its touchdown or its impact is inadmissible."""
        path, _ = retime(end, q, dq)
        th3_td = self._touchdown(path, height)
        if not math.isfinite(th3_td):
            return math.nan
        step = path if th3_td == path.th3_f else _with_end(path, th3_td)
        zd = zero_dynamics(self.biped, step, CONTROL_NODES)
        xi_td = float(zd.xi(th3_td, xi_of(self.biped, q, dq)))
        if not xi_td > 0:
            return math.nan
        q_pre, dq_pre = state_on_path(self.biped, step, th3_td, xi_td)
        impact = self.biped.impact(q_pre, dq_pre, friction=self.friction)
        if not impact.admissible:
            return math.nan
        return self.predict(self.nominal_end, impact.q, impact.dq)

    def _touchdown(self, path: ReferencePath, height: float) -> float:
        """th3 where the swing foot's lowest point comes down to ``height`` on the path [rad]: the
        first downward crossing from the middle of the step on, bracketed on a grid and narrowed on
        finer grids (vectorised), then interpolated linearly; NaN if there is none."""
        if height == 0.0:
            return path.th3_f
        gen, p = self.biped.gen, self.biped.p

        def clearance(th3):
            return np.asarray(gen.swing_foot_vec(path.q(th3), p)[1], float) - height

        # from the middle of the step forward: the foot is above every level there and comes down
        a, b = path.conditions.get("th3_m", 0.0), path.th3_f - 0.6 * (path.th3_i - path.th3_f)
        for points in (41, 17, 17, 17):
            grid = np.linspace(a, b, points)
            values = clearance(grid)
            if values[0] <= 0:
                return math.nan
            down = np.nonzero(values <= 0)[0]
            if not down.size:
                return math.nan
            k = int(down[0])
            a, b, fa, fb = grid[k - 1], grid[k], values[k - 1], values[k]
        return float(a + (b - a) * fa / (fa - fb))

    def _residual(self, value: float, q, dq, height: float) -> float:
        end = self.end(value)
        if self.law.preview:
            return self.predict_after(end, q, dq, height) - self.law.xi_target
        return self.predict(end, q, dq) - self.law.xi_target

    def _sensitivity(self) -> dict:
        """dF/dp, dF/dxi+, dF/dg of the law's prediction at the cycle (central differences)."""
        from ..sim.hybrid import cycle_start_state  # the cycle's post-impact state

        pm_xi = self.law.xi_target
        q, dq = cycle_start_state(self.biped, self.path, pm_xi)
        p0 = self.nominal_value
        if self.many:
            out = {"p": self._gradient_at(np.array(p0), q, dq, 0.0, central=True)}
        else:
            dp = 1e-4 * max(1.0, abs(p0))
            out = {"p": (self._residual(p0 + dp, q, dq, 0.0) - self._residual(p0 - dp, q, dq, 0.0)) / (2 * dp)}
        e = 1e-4
        qa, dqa = cycle_start_state(self.biped, self.path, pm_xi, xi_scale=1 + e)
        qb, dqb = cycle_start_state(self.biped, self.path, pm_xi, xi_scale=1 - e)
        xi_plus = xi_of(self.biped, q, dq)
        out["xi"] = ((self._residual(p0, qa, dqa, 0.0) - self._residual(p0, qb, dqb, 0.0))
                     / (2 * e * xi_plus))
        out["g"] = 0.0
        if self.law.preview:
            dg = 1e-4
            out["g"] = (self._residual(p0, q, dq, dg) - self._residual(p0, q, dq, -dg)) / (2 * dg)
        return out

    # --- the law -------------------------------------------------------------------------------------
    def choose(self, q, dq, height: float) -> tuple[float, bool, float]:
        """(parameter value, saturated, predicted residual) for the step from (q, dq) landing on
        ``height`` (used only with preview)."""
        law = self.law
        if self.many:
            return self._linear_many(q, dq, height) if law.law == "linear" else self._deadbeat_many(q, dq, height)
        lo, hi = law.bounds
        if law.law == "linear":
            s = self.sensitivity
            xi_plus = xi_of(self.biped, q, dq)
            xi_plus_c = self._xi_plus_cycle()
            raw = self.nominal_value - law.gain * (s["xi"] * (xi_plus - xi_plus_c)
                                                   + (s["g"] * height if law.preview else 0.0)) / s["p"]
            value = float(np.clip(raw, lo, hi))
            return value, value != raw, math.nan
        return self._deadbeat(q, dq, height)

    def _xi_plus_cycle(self) -> float:
        cache = self.__dict__.get("_xi_plus_c")
        if cache is None:
            from ..sim.hybrid import cycle_start_state

            q, dq = cycle_start_state(self.biped, self.path, self.law.xi_target)
            cache = self.__dict__["_xi_plus_c"] = xi_of(self.biped, q, dq)
        return cache

    def _deadbeat(self, q, dq, height: float) -> tuple[float, bool, float]:
        """Secant iteration on the residual from the designed value, clipped to the bounds."""
        lo, hi = self.law.bounds
        tol = DEADBEAT_TOLERANCE * self.law.xi_target
        p0 = self.nominal_value
        r0 = self._residual(p0, q, dq, height)
        if not math.isfinite(r0):
            return p0, False, r0
        if abs(r0) <= tol:
            return p0, False, r0
        slope = self._slope
        if slope is None:
            dp = 1e-3 * max(abs(hi - lo) if math.isfinite(hi - lo) else 1.0, 1e-6)
            r1 = self._residual(p0 + dp, q, dq, height)
            slope = (r1 - r0) / dp
        best = (abs(r0), p0, r0)
        p, r = p0, r0
        for _ in range(12):
            if not (math.isfinite(slope) and slope != 0.0):
                break
            p_new = float(np.clip(p - r / slope, lo, hi))
            if p_new == p:
                break
            r_new = self._residual(p_new, q, dq, height)
            if not math.isfinite(r_new):
                p_new = 0.5 * (p + p_new)
                r_new = self._residual(p_new, q, dq, height)
                if not math.isfinite(r_new):
                    break
            slope = (r_new - r) / (p_new - p) if p_new != p else slope
            p, r = p_new, r_new
            if abs(r) < best[0]:
                best = (abs(r), p, r)
            if abs(r) <= tol:
                break
        if math.isfinite(slope) and slope != 0.0 and self._slope is None:
            self._slope = slope  # the residual is nearly linear: later steps start with this slope
        _, p, r = best
        saturated = (p in (lo, hi)) and abs(r) > tol
        return p, saturated, r

    # --- several parameters: the minimum-norm update ------------------------------------------------
    def _box(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(low, high, half-widths) of the parameters' bounds; a half-width is the scale a change is
        measured in (1 where a bound is infinite)."""
        bounds = np.array(self.law.bounds, float).reshape(len(self.law.names), 2)
        lo, hi = bounds[:, 0], bounds[:, 1]
        width = np.where(np.isfinite(hi - lo), 0.5 * (hi - lo), 1.0)
        return lo, hi, width

    def _gradient_at(self, p: np.ndarray, q, dq, height: float, central: bool = False) -> np.ndarray:
        """d residual / d p_k by finite differences of each parameter [(kg m^2/s)^2 per unit]."""
        _, _, width = self._box()
        out = np.zeros(p.size)
        base = None if central else self._residual(tuple(p), q, dq, height)
        for k in range(p.size):
            step = 1e-4 * max(1.0, abs(p[k])) if central else 1e-3 * max(width[k], 1e-6)
            up = p.copy()
            up[k] += step
            if central:
                down = p.copy()
                down[k] -= step
                out[k] = (self._residual(tuple(up), q, dq, height) - self._residual(tuple(down), q, dq, height)) / (2 * step)
            else:
                out[k] = (self._residual(tuple(up), q, dq, height) - base) / step
        return out

    def _linear_many(self, q, dq, height: float) -> tuple[tuple, bool, float]:
        """The linear law with several parameters: the minimum-norm (in the half-widths) change that
        cancels the linearised residual, times ``gain``, clipped to the bounds."""
        s = self.sensitivity
        lo, hi, width = self._box()
        g = np.asarray(s["p"], float)
        direction = width ** 2 * g
        residual = s["xi"] * (xi_of(self.biped, q, dq) - self._xi_plus_cycle()) + (
            s["g"] * height if self.law.preview else 0.0)
        raw = np.array(self.nominal_value) - self.law.gain * residual * direction / float(g @ direction)
        value = np.clip(raw, lo, hi)
        return tuple(float(v) for v in value), bool(np.any(value != raw)), math.nan

    def _deadbeat_many(self, q, dq, height: float) -> tuple[tuple, bool, float]:
        """Deadbeat with several parameters (one equation, xi_pred = xi_c, in n unknowns): the
        minimum-norm change, each parameter's measured in its half-width w_k. The change is sought
        along w^2 grad r (the minimum-norm solution of the residual linearised at the designed
        value; the gradient is measured once and kept, as the one-parameter secant keeps its slope)
        by a secant iteration in the step along it; a parameter that reaches its bound is held
        there and the rest go on from that point (at most n rounds)."""
        lo, hi, width = self._box()
        tol = DEADBEAT_TOLERANCE * self.law.xi_target
        p = np.array(self.nominal_value, float)
        r = self._residual(tuple(p), q, dq, height)
        if not math.isfinite(r) or abs(r) <= tol:
            return tuple(float(v) for v in p), False, r
        if self._gradient is None:
            gradient = self._gradient_at(p, q, dq, height)
            if np.all(np.isfinite(gradient)):
                self._gradient = gradient
        else:
            gradient = self._gradient
        free = width > 0
        best = (abs(r), p.copy(), r)
        for _ in range(len(p)):
            direction = np.where(free, width ** 2 * gradient, 0.0)
            slope = float(gradient @ direction)  # d r / d t along p + t direction
            if not (math.isfinite(slope) and slope != 0.0):
                break
            base, t, r_t = p.copy(), 0.0, r
            for _ in range(12):
                t_new = t - r_t / slope
                p_new = np.clip(base + t_new * direction, lo, hi)
                r_new = self._residual(tuple(p_new), q, dq, height)
                if not math.isfinite(r_new):
                    t_new = 0.5 * (t + t_new)
                    p_new = np.clip(base + t_new * direction, lo, hi)
                    r_new = self._residual(tuple(p_new), q, dq, height)
                    if not math.isfinite(r_new):
                        break
                slope = (r_new - r_t) / (t_new - t) if t_new != t else slope
                t, r_t, p = t_new, r_new, p_new
                if abs(r_t) < best[0]:
                    best = (abs(r_t), p.copy(), r_t)
                if abs(r_t) <= tol or not (math.isfinite(slope) and slope != 0.0):
                    break
            r = r_t
            held = free & ((p <= lo) | (p >= hi))
            if abs(r) <= tol or not held.any() or not (free & ~held).any():
                break
            free = free & ~held
        _, p, r = best
        saturated = bool(np.any((p <= lo) | (p >= hi))) and abs(r) > tol
        return tuple(float(v) for v in p), saturated, r

    # --- the simulator's interface ----------------------------------------------------------------
    def start(self, q, dq, height: float = 0.0) -> ReferencePath:
        """The path of a run's first step from its start state (the log is cleared); the designed
        path while ``hold_first`` is set (a Markov mesh's states: the pre-impact (xi, h) a walk's
        steps end in, whatever their xi)."""
        self.log = []
        if self.hold_first:
            self.log.append({"retimed": False, "parameter": math.nan, "saturated": False,
                             "xi_predicted": math.nan})
            return self.path
        return self._next(q, dq, height)

    def after_impact(self, q, dq, height: float = 0.0, xi_pre: float = math.nan, landed: float = 0.0) -> ReferencePath:
        """The path of the step that starts at the post-impact state (q, dq) and lands on ``height``
        (``xi_pre`` and ``landed``, the pre-impact xi and the level of the impact, are for
        controllers that read them: this one reads the post-impact state)."""
        return self._next(q, dq, height)

    def _next(self, q, dq, height: float) -> ReferencePath:
        entry = {"retimed": False, "parameter": math.nan, "saturated": False, "xi_predicted": math.nan}
        end = self.nominal_end
        if self.law is not None:
            value, saturated, residual = self.choose(q, dq, height)
            end = self.end(value)
            # the tables' parameter column holds the first parameter; every value is in ``parameters``
            entry.update(parameter=value[0] if self.many else value, parameters=value, saturated=bool(saturated),
                         xi_predicted=self.law.xi_target + residual if math.isfinite(residual) else math.nan)
        path, retimed = retime(end, q, dq)
        entry["retimed"] = retimed
        self.log.append(entry)
        return path


def _with_end(path: ReferencePath, th3_f: float) -> ReferencePath:
    """The same polynomial with its step ending at ``th3_f`` (for the zero dynamics up to there)."""
    from dataclasses import replace

    return replace(path, th3_f=float(th3_f))
