"""A smooth, fast mean first passage time: the step-to-step map on random ground from the analytic
zero dynamics and the impact map, integrated over Gaussian landing heights on a fixed grid.

The terrain study's chain (``analysis.markov`` over ``studies.terrain_mesh``) meshes the full
simulation's step map; it is accurate but costs ~0.7 s per gait and is piecewise constant in the
gait's parameters (its fall boundaries are bisected). Inside an optimiser the MFPT must be cheap
and smooth. This surrogate makes the same chain from the model's own pieces, under the chain's own
assumption (the state is on the path at every touchdown: the tracking errors an impact causes die
out within the step):

- **Touchdown.** A step landing on ground ``g`` above its stance foot ends where the path's swing
  foot comes down to ``g``: th3_td(g) on the descending branch of the swing-foot height y(th3)
  (the path's polynomial continued past th3_f for a step down). A step up must clear the landing
  level where the touchdown test is armed (th3 = 0, ``sim.ground``): g > y(0) is a trip, a fall,
  whatever the state (exactly the simulator's rule).
- **Impact.** At q(th3_td), with the path's velocity: the impact map (``Biped.impact``, the gait's
  friction) gives the post-impact state; its angular momentum about the new contact point
  sigma+ (``momentum_row``) and its stance angle th3_new. Both are linear in the pre-impact rate,
  so xi_start = D(g) xi_pre with D(g) = (sigma+ / sigma-)^2; at g = 0 it is the map's delta_sigma^2
  and th3_new = th3_i. An impact that finds no admissible mode is a fall.
- **Stance.** From (th3_new, xi_start) the zero dynamics dxi/dth3 = K1 + 2 K2 xi (``docs/model.md``
  §5) on a fine th3 grid spanning every touchdown, in closed form: xi(t) = exp(2 (G(t) - G(t0)))
  xi0 + exp(2 G(t)) (W(t) - W(t0)), G = int K2, W = int K1 exp(-2 G). The step rocks back (a
  fall) when xi reaches 0 before th3_td: xi_start below exp(2 G(t0)) max_t (W(t0) - W(t)).
- **Stance limits.** Along the zero dynamics every limit of the stance foot (R_y >= 0; with finite
  friction |R_x| <= mu R_y; R = a + b xi on the path, eq. 60) is affine in the start xi at each
  th3: with xi >= 0 they bound the start from below and above (``start_bounds``). After an
  off-nominal impact the state is off the path: the outputs' errors decay by the closed loop's
  exact e'' + Kd e' + Kp e = 0, and their accelerations move the reaction by P e''(t) (P from the
  mass matrix and the CoM Jacobian at the post-impact state). Over the transient the reaction is
  the path's plus that (``transient_reaction``); a margin that is below zero anywhere in it, just
  after the impact included, is a lift-off or a slip, as the simulator sees it (``transient_margins``):
  the failure modes Monte Carlo finds along the stance, most of them within 0.1 s of a step up.
- **Chain.** States (xi_pre, h): the pre-impact xi and the height about to be landed on, on a grid
  that follows the ridge (h on +-4 sigma cut to the landable heights; at each height xi on the ridge, the pre-impact xi of one
  step from the cycle down or up to h, +- XI_SPAN xi_c: the state's xi is mostly set by the height
  it lands on, and a grid fixed in xi smeared it across the rock-back edge and clamped it at the
  grid's ends, D430). The next height's probability is shared between the height nodes by hat
  functions (``analysis.markov``'s rule), cut at the trip height; the next xi by quadratic B-spline
  weights in xi. A state at height node j stands for the heights its hat function gathers,
  weighted by the normal density: everything of its step (impact, start xi, the stance's bounds,
  the transient, the next xi) is evaluated on TRANSIENT_REFINE heights per height cell, and each
  (fine height interval, xi cell) rectangle counts by the share of its area that survives, with
  the exact probability of that interval under the hat (``_hat_weights``). MFPT = (I - Q)^-1 1
  from (xi_c, 0).

Every piece is a smooth function of the gait's parameters, and so is the grid (the ridge, the
landable range: it moves with the gait, D430), so the MFPT is continuous in them and
differentiable but where 4 sigma equals the trip or lowest landing height, and it costs a few
milliseconds. What it leaves out (tested against the landed chain and Monte Carlo, D143, D240,
D401): the transient's effect on xi beyond first order in the errors (``start_xi``), on the
reaction through th3(t), scuffing at mid-swing.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
from scipy.interpolate import CubicSpline, PPoly
from scipy import sparse
from scipy.sparse.linalg import spsolve
from scipy.special import ndtr

from ..control.reference import H_0, H_Q, Q_H, Q_TH3, ReferencePath
from ..control.tracking import Gains
from ..model import impact_batch as batch
from ..model.biped import Biped
from .cycle import ground_reaction_coefficients
from .poincare import path_quantities

#: th3 samples of the zero dynamics over the extended step [-].
GRID_POINTS = 121
#: The extended step reaches past th3_f by this fraction of the step angle (a step down lands later)
#: and past th3_i by as much (after a step down the new stance leg starts further back) [-].
EXTENSION = 0.6
#: State heights on +-HEIGHT_SIGMAS standard deviations [-].
HEIGHT_SIGMAS = 4.0
#: Defaults of the grid: xi nodes (around xi_c) and height nodes (odd: 0 is one) [-].
XI_NODES, HEIGHT_NODES = 17, 9
#: Samples of the stance over which the crest (where xi is lowest) is found [-].
CREST_POINTS = 41
#: Chebyshev heights over the height grid whose impacts bound the range that can be landed on and
#: give the friction ratio the landing needs (smooth in the height: a polynomial through them finds
#: where it reaches mu). Every other landing piece is evaluated at each height the chain uses (D400) [-].
IMPACT_NODES = 9
#: The tracking transient after an impact is followed over this many 1 / omega (omega = sqrt(Kp),
#: the slowest output; its error is then below 0.3 % of the impact's) on this many samples [-].
TRANSIENT_TIME, TRANSIENT_POINTS = 8.0, 21
#: A state's landing (its impact, start xi, stance bounds, transient and next xi) is evaluated on
#: this many landing heights per height cell of the chain (D430) [-].
TRANSIENT_REFINE = 4
#: Newton steps of the touchdown's th3 from the sampled branch (quadratic: to round-off) [-].
TOUCHDOWN_NEWTON = 5
#: Numbers per landing height of ``StepModel.landing`` [-].
LANDING_PIECES = 51
#: Half-width of the xi grid about the ridge (the pre-impact xi of one step from the cycle to each
#: height), relative to xi_c [-]. Off the ridge xi moves only by what an earlier landing off the
#: level leaves (a few % of xi_c at 2 sigma); the grid reaches past the level's rock-back edge at R = 0
#: (-0.1 xi_c at these gaits' 8-20 mm; 0.12 and 0.25 give the same MFPT on a fine grid, D430);
#: the mass the ends clamp is reported (``edge_mass``).
XI_SPAN = 0.1
#: Results a step model keeps (``StepModel.memo``): a landings array and a pair of bounds per roughness [-].
MEMOS = 4


@dataclass(frozen=True)
class SurrogateResult:
    """The surrogate chain of one gait on one roughness.

    Attributes
    ----------
    mfpt : float
        Expected steps to a fall from the cycle (xi_c, level), the falling step counted [steps].
    fall_per_step : float
        Probability that the cycle's next step falls [-].
    trip_height : float
        Swing-foot height at th3 = 0: a landing above it trips [m].
    edge_mass : float
        Fraction of the one-step-ahead xi mass that the xi grid clamps at its ends [-].
    """

    mfpt: float
    fall_per_step: float
    trip_height: float
    edge_mass: float


class StepModel:
    """The analytic step-to-step map of one designed gait on ground of any height."""

    def __init__(self, biped: Biped, path: ReferencePath, friction: float = math.inf, gains: Gains | None = None):
        gains = Gains() if gains is None else gains  # the tracking law's default gains
        self.biped, self.path, self.friction = biped, path, friction
        self.kp, self.kd = np.asarray(gains.kp, float), np.asarray(gains.kd, float)
        self.momentum = True  # the transient's momentum in the start xi (start_xi)
        self._memos: OrderedDict = OrderedDict()  # ``memo``
        step = path.th3_i - path.th3_f
        t = np.linspace(path.th3_i + EXTENSION * step, path.th3_f - EXTENSION * step, GRID_POINTS)  # descending
        q = path.q(t)
        gen, p = biped.gen, biped.p
        along = path_quantities(biped, path, t)  # the analytic map's own K1, K2 (eq. of poincare_map)
        ascending = t[::-1]
        height = np.asarray(gen.swing_foot_vec(q, p)[1], float)[::-1]   # ascending th3
        # every profile along the step in one spline (one solve for all its columns; each column is
        # the cubic spline of that profile alone): K1, K2, I_sigma, x_G, dy_G/dth3, the foot's height
        names = ("K1", "K2", "I_sigma", "x_G", "dy_G")
        profiles = CubicSpline(ascending, np.stack([along[k][::-1] for k in names] + [height], axis=1))

        def column(*index):
            return PPoly.construct_fast(profiles.c[..., list(index) if len(index) > 1 else index[0]], profiles.x)

        G = column(1).antiderivative()
        G0 = G(path.th3_i)
        self._I = column(2)
        self._K = column(0, 1)  # the zero dynamics' K1, K2
        # W's integrand and the path's reaction coefficients in a second spline
        integrand = along["K1"][::-1] * np.exp(-2.0 * (G(ascending) - G0))
        reaction = self._reaction_coefficients(along, ascending, column(3, 2, 4))       # (N, 2, 2)
        second = CubicSpline(ascending, np.concatenate([integrand[:, None], reaction.reshape(-1, 4)], axis=1))
        W = PPoly.construct_fast(second.c[..., 0], second.x).antiderivative()
        W_i = W(path.th3_i)
        # G and W in one piecewise polynomial (the same knots), both from 0 at th3_i
        self._GW = PPoly.construct_fast(np.stack([G.c, W.c], axis=-1), G.x)
        self._GW.c[-1] -= np.array([G0, W_i])
        self._G = lambda x: self._GW(x)[..., 0]
        self._W = lambda x: self._GW(x)[..., 1]
        self._reaction = PPoly.construct_fast(second.c[..., 1:].reshape(second.c.shape[:2] + (2, 2)), second.x)
        # G, W and the reaction's (a, b) of R_x, R_y in one piecewise polynomial (the same knots; the
        # cubic's leading coefficient 0, which adds exactly nothing): one lookup where all are needed
        cubic = second.c[..., 1:]
        self._GWR = PPoly.construct_fast(np.concatenate(
            [self._GW.c, np.concatenate([np.zeros((1,) + cubic.shape[1:]), cubic])], axis=-1), G.x)
        #: (constraints, 2): each limit's weights on (R_x, R_y): R_y, mu R_y - R_x, mu R_y + R_x >= 0
        self._load = np.array([[0.0, 1.0]] + ([[-1.0, friction], [1.0, friction]] if math.isfinite(friction) else []))
        # the stance foot's limits along the extended step as alpha(th3) + beta(th3) xi >= 0: R_y >= 0
        # (lift-off) and, with finite friction, mu R_y -+ R_x >= 0 (slip): (..., c, 2) alpha, beta
        self._stance = lambda th3: np.matmul(self._load, self._reaction(th3))
        self._height = column(5)
        self.trip_height = float(self._height(0.0))
        # the descending branch: from the highest point before th3 = 0 down to the lowest point past
        # th3_f (beyond it the continued polynomial turns up again: a deeper step is never reached)
        past = ascending <= path.th3_f
        low = int(np.argmin(np.where(past, height, np.inf)))
        top = int(np.argmax(np.where((ascending <= 0.0) & (np.arange(ascending.size) >= low), height, -np.inf)))
        h_branch, t_branch = height[low:top + 1], ascending[low:top + 1]
        keep = np.concatenate([[True], np.diff(h_branch) > 0])  # strictly increasing for the inverse
        h_branch, t_branch = h_branch[keep], t_branch[keep]
        # the foot's height as a spline in th3 (smooth in the gait on the fixed grid), inverted by
        # Newton's method from the samples (an inverse spline through them is not: which samples
        # the branch keeps changes with the gait, and near the apex two almost equal heights make
        # it swing far off); the lowest landing is the spline's own minimum, not the lowest sample
        t_low = np.asarray(t_branch[0], float)
        for _ in range(TOUCHDOWN_NEWTON):
            curve = self._height(t_low, 2)
            t_low = t_low - self._height(t_low, 1) / np.where(curve > 0, curve, np.inf)
        t_low = float(np.clip(t_low, ascending[max(low - 1, 0)], ascending[min(low + 1, ascending.size - 1)]))
        self.lowest_landing = min(float(self._height(t_low)), float(h_branch[0]))
        if self.lowest_landing < h_branch[0]:  # the branch starts at the minimum (a sample before it is past it)
            after = t_branch > t_low
            h_branch = np.concatenate([[self.lowest_landing], h_branch[after]])
            t_branch = np.concatenate([[t_low], t_branch[after]])
        self._branch = (h_branch, t_branch)

    def _reaction_coefficients(self, along: dict, ascending: np.ndarray, fit: PPoly) -> np.ndarray:
        """The ground reaction on the path, R = a + b xi (eq. 60, ``analysis.cycle.ground_reaction_
        coefficients``), at the ascending samples: (N, 2, 2) [(R_x, R_y), (a, b)]. ``fit`` is the
        spline of x_G, I_sigma and dy_G/dth3: their first and x_G's second derivative."""
        d1, d2 = fit(ascending, 1), fit(ascending, 2)
        prof = SimpleNamespace(I_sigma=along["I_sigma"][::-1], dI_sigma=d1[:, 1], dx_g=d1[:, 0], d2x_g=d2[:, 0],
                               dy_g=along["dy_G"][::-1], d2y_g=d1[:, 2], K1=along["K1"][::-1], K2=along["K2"][::-1])
        (ax, bx), (ay, by) = ground_reaction_coefficients(prof, self.biped.total_mass, self.biped.robot.gravity)
        return np.stack([np.stack([ax, bx], -1), np.stack([ay, by], -1)], 1)

    def memo(self, key: tuple, compute):
        """``compute()`` (an array or a tuple of arrays, made read-only), kept for ``key``: what the
        chain needs of the gait alone (its landings, the stance's bounds) is the same for another
        cycle xi on the same roughness (a finite-difference step in xi_pre). The last MEMOS keys."""
        if key in self._memos:
            self._memos.move_to_end(key)
            return self._memos[key]
        value = compute()
        for a in (value if isinstance(value, tuple) else (value,)):
            a.flags.writeable = False
        self._memos[key] = value
        while len(self._memos) > MEMOS:
            self._memos.popitem(last=False)
        return value

    # --- pieces --------------------------------------------------------------------------------
    def touchdown(self, g):
        """th3 where the swing foot comes down to ground ``g`` [m] (array) [rad]."""
        h_branch, t_branch = self._branch
        g = np.asarray(g, float)
        t = np.interp(g, h_branch, t_branch)
        # each step stays inside the samples' interval that holds g: next to the lowest point the
        # slope is near 0 and an unguarded step would land anywhere on the branch
        k = np.clip(np.searchsorted(h_branch, g) - 1, 0, h_branch.size - 2)
        below, above = t_branch[k], t_branch[k + 1]
        knots, c = self._height.x, self._height.c  # the spline's own pieces: one lookup per step
        for _ in range(TOUCHDOWN_NEWTON):  # the branch rises with th3 (ascending): slope > 0
            i = np.clip(np.searchsorted(knots, t) - 1, 0, knots.size - 2)
            d = t - knots[i]
            value = ((c[0, i] * d + c[1, i]) * d + c[2, i]) * d + c[3, i]
            slope = (3.0 * c[0, i] * d + 2.0 * c[1, i]) * d + c[2, i]
            t = np.clip(t - (value - g) / np.where(slope > 0, slope, np.inf), below, above)
        # at (or below) the lowest landing: its own th3, exactly (Newton has no slope there)
        return np.where(g <= self.lowest_landing, t_branch[0], t)

    def impact(self, g: float) -> tuple[float, float, bool, float]:
        """(D, th3_new, admissible, friction ratio needed at the landing foot) of the held impact
        landing on ``g``: xi_start = D xi_pre."""
        return self.landing(g)[:4]

    def landing(self, g: float) -> tuple:
        """``impact``'s four numbers, then what the tracking transient after it needs
        (``transient_margins``), all at a unit rate th3' = -1 before the impact: the output errors e0
        (4,) and their rates de0 (4,) just after it, the post-impact th3', the reaction's gain on
        the outputs' accelerations P (2, 4) [N per m/s^2 or rad/s^2], the pre-impact rate per
        sqrt(2 xi_pre), 1 / |sigma-| at the unit rate, sigma+ at that rate per |sigma-| [-],
        the momentum's gain on the outputs' errors, -M g dx_G/de (4,) [N per m or rad], the start
        reaction (3, 2) (``start_reaction``), and at the post-impact configuration what
        ``start_xi`` needs of the transient (``transient_terms``: 18 numbers)."""
        t = float(self.touchdown(g))
        q = self.path.q(t)
        dq = -self.path.dq_dth3(t)  # th3' = -1 (the impact is linear in the rate)
        try:
            imp = self.biped.impact(q, dq, friction=self.friction, landing=("stick",))
        except (TypeError, ValueError, np.linalg.LinAlgError):  # no mode pair solves: not admissible
            return (math.nan, math.nan, False, math.nan) + (math.nan,) * (LANDING_PIECES - 4)
        if not imp.admissible:
            return (math.nan, math.nan, False, math.nan) + (math.nan,) * (LANDING_PIECES - 4)
        sigma_minus = -float(self._I(t))
        qp, dqp = np.asarray(imp.q, float), np.asarray(imp.dq, float)
        sigma_plus = float(self.biped.momentum_row(qp) @ dqp)
        slope = self.path.h(float(qp[4]), 1)
        e0 = H_Q @ qp + H_0 - self.path.h(float(qp[4]))  # the tracking controller's errors (control.tracking)
        de0 = H_Q @ dqp - slope * dqp[4]
        J = self.biped.com_jacobian(qp)
        P = self.reaction_gain(qp, J, slope)
        # the momentum the transient adds: d sigma / dt = -M g x_G + ..., x_G moved by J_x Q_H e(t)
        k_sigma = -self.biped.total_mass * self.biped.robot.gravity * (J[0] @ Q_H)
        start = self.start_reaction(qp, dqp)
        inertia = self.transient_terms(qp[None, :], slope[None, :])[0]
        return ((sigma_plus / sigma_minus) ** 2, float(qp[4]), bool(imp.admissible), float(imp.friction_landing),
                *e0, *de0, float(dqp[4]), *P.ravel(), 1.0 / abs(sigma_minus), sigma_plus / abs(sigma_minus),
                *k_sigma, *start.ravel(), *inertia)

    def transient_terms(self, q, slope, S=None, J=None) -> np.ndarray:
        """At configurations q (K, 5) off the path, with the path's slopes dh/dth3 (K, 4) there, what
        the transient's first-order effect on the momentum needs (``start_xi``): the inertia about
        the contact point I = S(q) c (S the momentum row, c = Q_H dh/dth3 + Q_TH3, so sigma = I th3'
        + S Q_H e'), dI/de (4,), S Q_H (4,), and of the CoM's vertical velocity J_y q' (the rolling
        contact's term): J_y Q_H (4,), d(J_y c)/de (4,) and J_y c: (K, 18) [kg m^2, m]. The
        derivatives along the outputs by complex steps through the generated S and J (analytic:
        sines, cosines and products), exact to round-off. ``S`` and ``J`` at q when the caller has them."""
        c = slope @ Q_H.T + Q_TH3
        S = batch.momentum_rows(self.biped, q) if S is None else S
        J = batch.com_jacobians(self.biped, q) if J is None else J
        step = 1e-20
        # the four output directions' complex steps in one batch (4, K, 5): one call per function
        along = (q[None] + 1j * step * Q_H.T[:, None, :]).reshape(-1, q.shape[1])
        k = q.shape[0]
        dI = np.sum(batch.momentum_rows(self.biped, along).imag.reshape(4, k, -1) * c, axis=2).T / step
        dJc = np.sum(batch.com_jacobians(self.biped, along)[:, 1].imag.reshape(4, k, -1) * c, axis=2).T / step
        return np.concatenate([np.sum(S * c, axis=1)[:, None], dI, S @ Q_H, J[:, 1] @ Q_H, dJc,
                               np.sum(J[:, 1] * c, axis=1)[:, None]], axis=1)

    def landings(self, g, touchdown=None) -> np.ndarray:
        """``landing``'s numbers at many landing heights ``g`` (K,) [m] at once: (K, LANDING_PIECES),
        NaN rows (admissible 0) where the held impact finds no admissible mode. The same physics
        as ``landing`` height by height (equal to round-off), vectorised: the batched impact map
        (``model.impact_batch``) and the generated functions over the batch, so that the chain can
        have every landing piece exactly at every height it uses."""
        g = np.atleast_1d(np.asarray(g, float))
        biped, path, k = self.biped, self.path, g.size
        t = np.asarray(self.touchdown(g) if touchdown is None else touchdown, float).reshape(k)
        q, dq = path.q(t).T, -path.dq_dth3(t).T  # th3' = -1 (the impact is linear in the rate)
        imp = batch.impacts(biped, q, dq, friction=self.friction, landing=("stick",))
        sigma_minus = -self._I(t)
        qp, dqp = imp["q"], imp["dq"]
        S = batch.momentum_rows(biped, qp)
        sigma_plus = np.sum(S * dqp, axis=1)
        th3 = qp[:, 4]
        slope = path.h(th3, 1).T                                                        # (K, 4)
        e0 = qp @ H_Q.T + H_0 - path.h(th3).T     # the tracking controller's errors (control.tracking)
        de0 = dqp @ H_Q.T - slope * dqp[:, 4:5]
        J = batch.com_jacobians(biped, qp)                                              # (K, 2, 5)
        D = batch.mass_matrices(biped, qp)
        P = self.reaction_gains(D, J, slope)                                            # (K, 2, 4)
        k_sigma = -biped.total_mass * biped.robot.gravity * (J[:, 0] @ Q_H)
        start = self.start_reactions(qp, dqp, D, slope)                                 # (K, 3, 2)
        out = np.concatenate([((sigma_plus / sigma_minus) ** 2)[:, None], th3[:, None],
                              imp["admissible"][:, None].astype(float), imp["friction_landing"][:, None],
                              e0, de0, dqp[:, 4:5], P.reshape(k, 8), (1.0 / np.abs(sigma_minus))[:, None],
                              (sigma_plus / np.abs(sigma_minus))[:, None], k_sigma, start.reshape(k, 6),
                              self.transient_terms(qp, slope, S, J)], axis=1)
        out[~imp["admissible"]] = np.nan
        out[~imp["admissible"], 2] = 0.0
        return out

    def reaction_gains(self, D, J, slope) -> np.ndarray:
        """``reaction_gain`` for a batch: mass matrices D (K, 5, 5), CoM Jacobians J (K, 2, 5) and
        the path's slopes dh/dth3 (K, 4) at the states -> (K, 2, 4)."""
        c = slope @ Q_H.T + Q_TH3                                                       # (K, 5)
        D5 = D[:, 4, :]
        Jc = np.einsum("kij,kj->ki", J, c)
        return self.biped.total_mass * (J @ Q_H - Jc[:, :, None] * (D5 @ Q_H)[:, None, :]
                                        / np.sum(D5 * c, axis=1)[:, None, None])

    def start_reactions(self, q, dq_unit, D, slope) -> np.ndarray:
        """``start_reaction`` for a batch of post-impact states q, dq_unit (K, 5), their mass
        matrices D (K, 5, 5) and path slopes (K, 4): (K, 3, 2) [N, N s, N s^2]."""
        path = self.path
        th3 = q[:, 4]
        curve = path.h(th3, 2).T
        e = q @ H_Q.T + H_0 - path.h(th3).T
        c = slope @ Q_H.T + Q_TH3
        D5 = D[:, 4, :]
        D5c = np.sum(D5 * c, axis=1)
        # the three rates in one batch (3, K, ...): one call per generated function
        dq = np.array([0.0, 1.0, 2.0])[:, None, None] * dq_unit[None]
        w = dq[..., 4:5]
        de = dq @ H_Q.T - slope * w
        qv = (curve * w * w - self.kp * e - self.kd * de) @ Q_H.T
        k = q.shape[0]
        q3, dq3 = np.broadcast_to(q, dq.shape).reshape(3 * k, -1), dq.reshape(3 * k, -1)
        H = batch.biases(self.biped, q3, dq3).reshape(3, k, -1)
        ddq = c * (-(np.sum(D5 * qv, axis=2) + H[..., 4]) / D5c)[..., None] + qv
        f0, f1, f2 = batch.ground_reactions(self.biped, q3, dq3, ddq.reshape(3 * k, -1)).reshape(3, k, -1)
        return np.stack([f0, 0.5 * (4.0 * f1 - f2 - 3.0 * f0), 0.5 * (f2 - 2.0 * f1 + f0)], axis=1)

    def start_reaction(self, q, dq_unit) -> np.ndarray:
        """The closed loop's ground reaction just after the impact, at the post-impact state (q,
        r dq_unit), as R0 + R1 r + R2 r^2 in the rate r: (3, 2) [N, N s, N s^2].

        The tracking law's q'' at a state (``control.tracking``: outputs' accelerations h'' th3'^2
        - Kp e - Kd e', th3'' from the unactuated row) and R = M (J q'' + J' q' + (0, g)) (eq. 60)
        are a quadratic in the rate: e is fixed, e' and J' q' scale with r and r^2, H with r^2 plus
        gravity. Three rates give it exactly: the reaction the simulator checks at the step's
        first instant (D330), which the path's reaction plus P e''(0) only approximates."""
        biped, path = self.biped, self.path
        q = np.asarray(q, float)
        th3 = float(q[4])
        D = biped.mass_matrix(q)
        slope, curve = path.h(th3, 1), path.h(th3, 2)
        e = H_Q @ q + H_0 - path.h(th3)
        c = Q_H @ slope + Q_TH3
        values = []
        for r in (0.0, 1.0, 2.0):
            dq = r * np.asarray(dq_unit, float)
            w = dq[4]
            de = H_Q @ dq - slope * w
            qv = Q_H @ (curve * w * w - self.kp * e - self.kd * de)
            H = biped.bias(q, dq)
            ddq = c * (-(D[4] @ qv + H[4]) / (D[4] @ c)) + qv
            values.append(biped.ground_reaction(q, dq, ddq))
        f0, f1, f2 = values
        return np.array([f0, 0.5 * (4.0 * f1 - f2 - 3.0 * f0), 0.5 * (f2 - 2.0 * f1 + f0)])

    def reaction_gain(self, q, J=None, slope=None) -> np.ndarray:
        """d(R_x, R_y) / d(e'') at q: the ground reaction's response to the outputs' accelerations
        e'' (the tracking's -Kp e - Kd e'), through q'' = c th3'' + Q_H e'' with th3'' from the
        unactuated row, D_5 q'' + H_5 = 0 (``control.tracking``) [N / (m/s^2 or rad/s^2)]."""
        D = self.biped.mass_matrix(q)
        c = Q_H @ (self.path.h(float(q[4]), 1) if slope is None else slope) + Q_TH3
        J = self.biped.com_jacobian(q) if J is None else J
        return self.biped.total_mass * (J @ Q_H - np.outer(J @ c, D[4] @ Q_H) / (D[4] @ c))

    def output_accelerations(self, e0, de0, t):
        """e''(t) of the closed loop's outputs from (e0, de0) at t = 0: e'' + Kd e' + Kp e = 0 per
        output, exactly (computed torque), broadcasting e0, de0 (..., 4) against t (T,) -> (..., T, 4)."""
        e0, de0 = np.asarray(e0, float)[..., None, :], np.asarray(de0, float)[..., None, :]
        t = np.asarray(t, float)[:, None]
        disc = self.kd * self.kd - 4.0 * self.kp
        if np.allclose(disc, 0.0, atol=1e-9 * np.max(self.kd) ** 2):  # critically damped: (e0 + b t) e^{-w t}
            w = 0.5 * self.kd
            b = de0 + w * e0
            return np.exp(-w * t) * (w * w * e0 - 2.0 * w * b + w * w * b * t)
        root = np.sqrt(disc.astype(complex))
        r1, r2 = 0.5 * (-self.kd + root), 0.5 * (-self.kd - root)
        c2 = (de0 - r1 * e0) / (r2 - r1)
        c1 = e0 - c2
        return np.real(r1 * r1 * c1 * np.exp(r1 * t) + r2 * r2 * c2 * np.exp(r2 * t))

    def start_xi(self, pieces: np.ndarray, xi_pre: np.ndarray, transient: bool = True) -> np.ndarray:
        """xi where the stance starts, per landing (rows of ``pieces``) and pre-impact xi: (n_h, n_e).

        The impact gives sigma+ = sqrt(D) sigma-. With ``transient``, what the decay of the outputs'
        errors e(t) does to the momentum, to first order in them, with the coefficients of the
        post-impact state (the transient is short), counted at th3+ (D400):

        - gravity's moment arm: x_G moves by dx_G/de e(t), which adds -M g dx_G/de . int e dt
          (int_0^inf e dt = (e0' + Kd e0) / Kp exactly, from e'' + Kd e' + Kp e = 0);
        - the time per th3: sigma = I(q) th3' + S Q_H e', so while e' decays (and I(q) differs by
          dI/de e) th3 moves at another rate for the same sigma, and the path's torque tau =
          d sigma/dt = (K1 + 2 K2 xi) / I acts for another time per th3: at a given th3 this adds
          tau (dI/de . int e dt) / I - tau S Q_H e0 / sigma+;
        - the rolling contact (R > 0): the contact point moves at -R th3', so d sigma/dt has
          + M R th3' y_G' besides gravity's moment; y_G' = J_y (c th3' + Q_H e') moves with e',
          with e (d(J_y c)/de) and with th3' (above): -M R th3'+ J_y Q_H e0 + M R th3'+^2
          d(J_y c)/de . int e dt + 2 M R th3'+ (J_y c) (S Q_H e0 - th3'+ dI/de . int e dt) / I.

        Against the full simulation's stance after landings of -16 to +15 mm (its xi well after the
        transient, taken back along the zero dynamics to th3+) the moment arm alone gives 17-28 %
        of the transient's effect at R = 0 and 0.5; all three 108-119 % at R = 0 and 109-114 % at
        R = 0.5 (test) [(kg m^2/s)^2]."""
        D = pieces[:, 0]
        xi_pre = np.atleast_2d(xi_pre)  # (n_e,): the same for every landing; (n_h, n_e): one row each
        if not transient:
            return D[:, None] * xi_pre
        e0, de0u, inv_sigma, unit_plus, k_sigma = (pieces[:, 4:8], pieces[:, 8:12], pieces[:, 21], pieces[:, 22],
                                                   pieces[:, 23:27])
        inertia, dI, SQ = pieces[:, 33], pieces[:, 34:38], pieces[:, 38:42]
        JyQ, dJc, Jyc = pieces[:, 42:46], pieces[:, 46:50], pieces[:, 50]
        root = np.sqrt(2.0 * np.maximum(xi_pre, 0.0))
        rate = root * inv_sigma[:, None]                                                  # th3' before [rad/s]
        area = (de0u[:, None, :] * rate[..., None] + self.kd * e0[:, None, :]) / self.kp    # (n_h, n_e, 4)
        sigma0 = unit_plus[:, None] * root                                                # sigma+ [kg m^2/s]
        K1, K2 = np.moveaxis(self._K(pieces[:, 1]), -1, 0)                                # at th3+
        torque = (K1[:, None] + K2[:, None] * sigma0 * sigma0) / inertia[:, None]          # the path's d sigma/dt
        with np.errstate(divide="ignore", invalid="ignore"):
            timing = np.where(sigma0 != 0.0, -torque * (SQ * e0).sum(-1)[:, None]
                              / np.where(sigma0 != 0.0, sigma0, 1.0), 0.0)
        w = pieces[:, 12][:, None] * rate                                                 # th3'+ [rad/s]
        dI_area = (area * dI[:, None, :]).sum(axis=-1)
        MR = self.biped.total_mass * self.biped.robot.radius
        rolling = MR * (-w * (JyQ * e0).sum(-1)[:, None] + w * w * (area * dJc[:, None, :]).sum(axis=-1)
                        + 2.0 * w * (Jyc / inertia)[:, None] * ((SQ * e0).sum(-1)[:, None] - w * dI_area))
        sigma = (sigma0 + (area * k_sigma[:, None, :]).sum(axis=-1) + torque * dI_area / inertia[:, None]
                 + timing + rolling)
        return 0.5 * sigma * sigma

    def transient_reaction(self, pieces: np.ndarray, xi_pre: np.ndarray, t: np.ndarray, start=None) -> np.ndarray:
        """The stance foot's ground reaction (R_x, R_y) at the times ``t`` (T,) after the impact,
        per landing and pre-impact xi: (n_h, n_e, T, 2) [N].

        ``pieces`` (n_h, LANDING_PIECES) are ``landing``'s numbers at each landing height, ``xi_pre``
        (n_e,) the pre-impact xi [(kg m^2/s)^2], ``start`` their ``start_xi`` (computed when None).
        The reaction is the path's, R = a + b xi at
        th3(t) ~ th3+ + th3'+ t (eq. 60), plus P e''(t): the outputs' exact closed-loop accelerations
        (``output_accelerations``) from the impact's errors e0 and e0' (the latter proportional to
        the rate), through the reaction's gain P. Left out: the errors' own, smaller, effect on
        the CoM's velocity terms and on th3(t)."""
        j = pieces
        e0, de0u, w0u = j[:, 4:8], j[:, 8:12], j[:, 12]
        P, inv_sigma = j[:, 13:21].reshape(-1, 2, 4), j[:, 21]
        th3_new = j[:, 1]
        rate = np.sqrt(2.0 * np.maximum(np.atleast_2d(xi_pre), 0.0)) * inv_sigma[:, None]  # (n_h, n_e)
        edd = self.output_accelerations(e0[:, None, :], de0u[:, None, :] * rate[..., None], t)  # (n_h, n_e, T, 4)
        th3 = th3_new[:, None, None] + (w0u[:, None] * rate)[..., None] * t               # (n_h, n_e, T)
        along = self._GWR(th3)                                                            # (n_h, n_e, T, 6)
        start = self.start_xi(pieces, xi_pre, self.momentum) if start is None else start
        xi = self._propagate(self._GW(th3_new[:, None, None]), start[..., None], along[..., :2])
        ab = along[..., 2:].reshape(along.shape[:-1] + (2, 2))                            # (n_h, n_e, T, 2, 2)
        reaction = ab[..., 0] + ab[..., 1] * xi[..., None] + np.matmul(edd, np.swapaxes(P, 1, 2)[:, None])
        # at t = 0 the reaction is known exactly (``start_reaction``, quadratic in the post-impact
        # rate); the approximation's error there, from the errors' own effect on the velocity terms,
        # fades as the errors do: critically damped at the slowest output's omega = sqrt(Kp)
        rate_plus = rate[..., None]                                                        # (n_h, n_e, 1)
        R0, R1, R2 = (j[:, 27 + 2 * k:29 + 2 * k][:, None, :] for k in range(3))          # (n_h, 1, 2)
        exact = R0 + R1 * rate_plus + R2 * rate_plus * rate_plus                           # (n_h, n_e, 2)
        omega = float(np.min(np.sqrt(self.kp)))
        fade = (1.0 + omega * np.asarray(t, float)) * np.exp(-omega * np.asarray(t, float))  # (T,)
        return reaction + (exact - reaction[:, :, 0, :])[:, :, None, :] * fade[:, None]

    def transient_margins(self, pieces: np.ndarray, xi_pre: np.ndarray, start=None) -> np.ndarray:
        """How far the stance foot's limits stay from failing while the tracking transient after
        an off-nominal impact dies out (``transient_reaction``, over TRANSIENT_TIME / omega, omega
        = sqrt(Kp) of the slowest output), per landing and pre-impact xi: (n_h, n_e); <= 0 is a
        lift-off or a slip [N].

        A margin counts by its lowest value over the transient, the instant just after the impact
        included: the simulator ends a step whose margin is below zero at its start as it ends one
        whose margin crosses zero later (D330).
        """
        t = np.linspace(0.0, TRANSIENT_TIME / float(np.min(np.sqrt(self.kp))), TRANSIENT_POINTS)
        margin = self.transient_reaction(pieces, xi_pre, t, start) @ self._load.T                # (n_h, n_e, T, c)
        lowest = -_crest(-np.moveaxis(margin, 2, -1))                                      # (n_h, n_e, c)
        return np.min(lowest, axis=-1)

    def propagate(self, t0, xi0, t):
        """xi at th3 = t from xi0 at th3 = t0 along the zero dynamics (broadcasting)."""
        return self._propagate(self._GW(t0), xi0, self._GW(t))

    @staticmethod
    def _propagate(GW0, xi0, GWt):
        """``propagate`` from (G, W) at the start and at the ends, (..., 2) each."""
        (G0, W0), (Gt, Wt) = np.moveaxis(GW0, -1, 0), np.moveaxis(GWt, -1, 0)
        with np.errstate(over="ignore", invalid="ignore"):  # far outside the step: a fall anyway
            return np.exp(2.0 * (Gt - G0)) * xi0 + np.exp(2.0 * Gt) * (Wt - W0)

    def critical_start(self, t0: np.ndarray, t_end: np.ndarray) -> np.ndarray:
        """Smallest xi at th3 = t0 that reaches th3 = t_end without xi reaching 0 (broadcasting
        arrays of starts and ends) [(kg m^2/s)^2]."""
        return self.start_bounds(t0, t_end, stance=False)[0]

    def start_bounds(self, t0, t_end, stance: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """The xi at th3 = t0 from which the stance reaches th3 = t_end: (lowest, highest)
        (broadcasting arrays of starts and ends) [(kg m^2/s)^2].

        Along the zero dynamics xi(t) = A(t) xi0 + B(t), so every limit alpha + beta xi(t) >= 0 is
        affine in the start xi0 at each th3: a lower bound where its slope is positive, an upper
        one where it is negative. The lowest start is the largest lower bound over the step of xi
        >= 0 (rocking back) and, with ``stance``, of the stance foot's limits (``_stance_
        constraints``: lift-off, slip); the highest the smallest upper bound (inf: none). Each
        extreme over the step's samples is refined by the parabola through the best sample and its
        neighbours, so that it moves smoothly with the gait."""
        t0, t_end = np.broadcast_arrays(np.asarray(t0, float), np.asarray(t_end, float))
        u = np.linspace(0.0, 1.0, CREST_POINTS)
        t = t_end[..., None] + (t0 - t_end)[..., None] * u
        start, along = self._GW(t0)[..., None, :], self._GW(t)
        G0, W0, Gt, Wt = start[..., 0], start[..., 1], along[..., 0], along[..., 1]
        with np.errstate(over="ignore", invalid="ignore"):
            A = np.exp(2.0 * (Gt - G0))                      # d xi(t) / d xi0
            B = np.exp(2.0 * Gt) * (Wt - W0)
            lower = _crest(-B / A)                         # xi(t) >= 0
            upper = np.full(t0.shape, np.inf)
            if stance:  # on every other sample: the path's reaction varies slowly along the step
                coeffs = self._stance(t[..., ::2])          # (..., CREST_POINTS // 2 + 1, c, 2)
                alpha, beta = coeffs[..., 0], coeffs[..., 1]
                slope = beta * A[..., ::2, None]
                offset = alpha + beta * B[..., ::2, None]
                bound = -offset / np.where(slope != 0.0, slope, 1.0)
                # every limit's lower and upper crests in one call (constraint-major), as the loop
                # over them was: the crest is per sample row, so the values are the same bit for bit
                n_c = alpha.shape[-1]
                crests = _crest(np.moveaxis(np.concatenate([np.where(slope > 0, bound, -np.inf),
                                                            np.where(slope < 0, -bound, -np.inf)], axis=-1), -1, 0))
                lower = np.maximum(lower, np.max(crests[:n_c], axis=0))
                upper = np.minimum(upper, np.min(-crests[n_c:], axis=0))
        return np.maximum(lower, 0.0), upper


#: The last few gaits' step models (``step_model``): what depends only on the gait, not on the roughness.
_MODELS: OrderedDict = OrderedDict()
MODEL_CACHE = 8


def clear_models() -> None:
    """Forget every kept step model (and what each keeps, ``StepModel.memo``): the next call of a
    gait builds its model again, as for a design never seen (the benchmarks time that)."""
    _MODELS.clear()


def step_model(biped: Biped, path: ReferencePath, friction: float = math.inf) -> StepModel:
    """The ``StepModel`` of a gait (default gains), reused while the gait is the same: the same robot
    parameters, path coefficients and impact angles, and friction, compared by value (a front's
    rows, or one gait on several roughnesses, build it once). A fresh model on a miss."""
    key = (np.asarray(biped.p, float).tobytes(), float(biped.total_mass), float(biped.robot.gravity),
           float(biped.robot.radius), np.asarray(path.coeffs, float).tobytes(), float(path.th3_i),
           float(path.th3_f), float(friction))
    model = _MODELS.pop(key, None)
    if model is None or model.biped is not biped:
        model = StepModel(biped, path, friction)
    _MODELS[key] = model
    while len(_MODELS) > MODEL_CACHE:
        _MODELS.popitem(last=False)
    return model


def _crest(values: np.ndarray) -> np.ndarray:
    """The largest value along the last axis of the C1 cubic through the samples (Hermite with
    central-difference slopes, one-sided at the ends: Catmull-Rom) (-inf samples: no bound there).

    The interpolant is fixed by the samples, so its maximum, found in closed form on the
    intervals next to the best sample, moves continuously with them, and smoothly while it is an
    interior maximum or an end sample. (A parabola through the best sample and its neighbours
    would jump when the best sample changes: its vertex is not the next one's.) An interval next
    to a -inf sample counts by its finite end only. Only the two intervals next to the best
    sample are searched: further off, a steep neighbour's slope (a bound near its singularity)
    can make the cubic overshoot where the samples have no crest."""
    y = np.asarray(values, float)
    n = y.shape[-1]
    if n < 3:
        return np.max(y, axis=-1)
    # one flat array per quantity (a row each): numpy's loops then run over the rows, not over
    # a trailing axis of two intervals
    flat = np.ascontiguousarray(y).reshape(-1)
    raw = np.argmax(y.reshape(-1, n), axis=-1)
    base = np.arange(raw.size) * n
    best = flat[base + raw]  # the max (a NaN where one is: argmax finds it first)
    k = np.clip(raw, 1, n - 2)
    # the samples k-2 .. k+2 (clipped at the ends): the values at k-1, k, k+1 and their slopes,
    # central differences, one-sided at the ends (k-1 can be the first sample, k+1 the last)
    y_2, y_1, y0, y1, y2 = (flat[base + np.clip(k + d, 0, n - 1)] for d in (-2, -1, 0, 1, 2))
    with np.errstate(invalid="ignore", divide="ignore"):
        s_1 = np.where(k == 1, y0 - y_1, 0.5 * (y0 - y_2))
        s0 = 0.5 * (y1 - y_1)
        s1 = np.where(k == n - 2, y1 - y0, 0.5 * (y2 - y0))
        out = best
        # the intervals [k-1, k] and [k, k+1]; at an end sample (k clipped off it) only the one
        # that touches it
        for p0, p1, m0, m1, touches in ((y_1, y0, s_1, s0, raw <= k), (y0, y1, s0, s1, raw >= k)):
            usable = touches & np.isfinite(p0) & np.isfinite(p1) & np.isfinite(m0) & np.isfinite(m1)
            p0, p1, m0, m1 = (np.where(usable, v, 0.0) for v in (p0, p1, m0, m1))
            # h'(s) = qa s^2 + qb s + qc on s in [0, 1]
            qa, qb, qc = 6.0 * (p0 - p1) + 3.0 * (m0 + m1), 6.0 * (p1 - p0) - 4.0 * m0 - 2.0 * m1, m0
            root = np.sqrt(np.maximum(qb * qb - 4.0 * qa * qc, 0.0))
            q = -0.5 * (qb + np.where(qb >= 0, root, -root))
            for sv in (q / qa, qc / q):
                ok = usable & (sv > 0.0) & (sv < 1.0)
                sv = np.where(ok, sv, 0.0)
                h = p0 + sv * (m0 + sv * (3.0 * (p1 - p0) - 2.0 * m0 - m1 + sv * (2.0 * (p0 - p1) + m0 + m1)))
                out = np.maximum(out, np.where(ok, h, -np.inf))
    return out.reshape(y.shape[:-1])


def _transient_heights(heights: np.ndarray) -> np.ndarray:
    """The landing heights the transient is evaluated on: TRANSIENT_REFINE per height cell, the
    nodes among them (every TRANSIENT_REFINE-th) [m]."""
    steps = np.arange(TRANSIENT_REFINE) / TRANSIENT_REFINE
    inner = heights[:-1, None] + np.diff(heights)[:, None] * steps[None, :]
    return np.concatenate([inner.ravel(), heights[-1:]])


def _hat_weights(fine: np.ndarray, heights: np.ndarray, std: float, bottom: float, top: float) -> np.ndarray:
    """Per height node j and interval of the finer heights ``fine`` (``_transient_heights``: the
    nodes among them), the probability that a landing height node j stands for lies in that
    interval: the integral of its hat function times the normal density over the interval (cut to
    the window (bottom, top): outside it the landing falls), exactly, normalised per node:
    (n_h, n_f - 1) [-] (``_hat_moments`` summed over the interval's ends)."""
    return _hat_moments(fine, heights, std, bottom, top).sum(axis=-1)


def _hat_moments(fine: np.ndarray, heights: np.ndarray, std: float, bottom: float, top: float) -> np.ndarray:
    """``_hat_weights`` split between each interval's two ends by the linear interpolation weights
    (1 - s, s), s the position in the interval: the integrals of hat x density x (1 - s) and x s,
    exactly (a quadratic in h times the normal density: its moments 0, 1, 2 in closed form),
    normalised per node: (n_h, n_f - 1, 2) [-]. What goes to each end is the mass of a quantity
    interpolated linearly between the ends; their difference is the density's slope across it."""
    x0, x1 = fine[:-1], fine[1:]
    a, b = np.clip(x0, bottom, top), np.clip(x1, bottom, top)                 # (n_f - 1,)
    za, zb = a / std, b / std
    pa, pb = np.exp(-0.5 * za * za) / math.sqrt(2.0 * math.pi), np.exp(-0.5 * zb * zb) / math.sqrt(2.0 * math.pi)
    m0 = ndtr(zb) - ndtr(za)                                                  # int pdf
    m1 = std * (pa - pb)                                                      # int h pdf
    m2 = std * std * (m0 - (zb * pb - za * pa))                               # int h^2 pdf
    gaps = np.diff(heights)
    left, right = np.concatenate([[np.inf], gaps]), np.concatenate([gaps, [np.inf]])   # each hat's half-widths
    mid = 0.5 * (x0 + x1)
    side = np.sign(mid[None, :] - heights[:, None])                           # the hat's slope's sign
    spacing = np.where(side > 0, right[:, None], left[:, None])
    near = np.abs(mid[None, :] - heights[:, None]) < spacing                  # inside the hat's support
    # hat_j(h) = c0 + c1 h on the interval; the ends' weights (x1 - h) / w and (h - x0) / w
    c0, c1 = 1.0 + side * heights[:, None] / spacing, -side / spacing         # (n_h, n_f - 1)
    w = x1 - x0

    def moment(e0, e1):  # int (c0 + c1 h)(e0 + e1 h) pdf dh
        return c0 * e0 * m0 + (c0 * e1 + c1 * e0) * m1 + c1 * e1 * m2

    ends = np.stack([moment(x1 / w, -1.0 / w), moment(-x0 / w, 1.0 / w)], axis=-1)  # (n_h, n_f - 1, 2)
    ends = np.where(near[..., None], np.maximum(ends, 0.0), 0.0)
    total = ends.sum(axis=(1, 2))[:, None, None]
    return ends / np.where(total > 0, total, 1.0)


def _area_positive(values: np.ndarray, kappa=None) -> np.ndarray:
    """Per rectangle between consecutive entries along both last axes, the share of its area where
    the piecewise-linear interpolant of ``values`` (two triangles per rectangle) is > 0:
    (..., n - 1, m - 1). On a triangle with vertex values s0 <= s1 <= s2 it is s2^2 / ((s2 - s0)
    (s2 - s1)) when only s2 is positive and 1 - s0^2 / ((s1 - s0) (s2 - s0)) when only s0 is not;
    C1 in the values (its derivative, the zero line's length inside, vanishes as the line leaves
    through a vertex), so no smoothstep is needed. NaN values count as failing.

    With ``kappa`` (broadcasting against the result) the share is weighted by 1 + kappa (2 s - 1)
    along the first of the two axes (s in [0, 1] across the rectangle; |kappa| <= 1): a density
    that changes across it. A linear weight integrates over each piece as its area times the
    weight at its centroid, so this stays closed-form."""
    v = np.where(np.isfinite(values), values, -1.0)
    a, b, c, d = v[..., :-1, :-1], v[..., 1:, :-1], v[..., :-1, 1:], v[..., 1:, 1:]
    lowest = np.minimum(np.minimum(a, b), np.minimum(c, d))
    highest = np.maximum(np.maximum(a, b), np.maximum(c, d))
    out = (lowest > 0).astype(float)  # wholly positive: 1 (the weight's mean), wholly not: 0
    mixed = np.nonzero((lowest <= 0) & (highest > 0))  # only these need the triangles
    if mixed[0].size == 0:
        return out
    a, b, c, d = a[mixed], b[mixed], c[mixed], d[mixed]
    if kappa is None:
        out[mixed] = 0.5 * (_triangle_positive(a, b, c) + _triangle_positive(d, b, c))
        return out
    k = np.broadcast_to(kappa, out.shape)[mixed]
    # corners' positions along the weighted axis: (a, b, c) at s = 0, 1, 0 and (d, b, c) at 1, 1, 0
    zero, one = np.zeros_like(a), np.ones_like(a)
    out[mixed] = 0.5 * (_triangle_positive(a, b, c, (zero, one, zero), k)
                        + _triangle_positive(d, b, c, (one, one, zero), k))
    return out


def _triangle_positive(x, y, z, position=None, kappa=None) -> np.ndarray:
    """Share of a triangle where the linear interpolant of its corner values x, y, z is > 0; with
    the corners' ``position`` s and ``kappa``, weighted by 1 + kappa (2 s - 1) (``_area_positive``),
    per the triangle's area. The corners are sorted by a three-element network (values and
    positions together)."""
    p = position if position is not None else (x, y, z)  # positions ride along (unused without kappa)
    s0, s1, s2, p0, p1, p2 = x, y, z, *p

    def swap(u, v, pu, pv):
        keep = u <= v
        return np.where(keep, u, v), np.where(keep, v, u), np.where(keep, pu, pv), np.where(keep, pv, pu)

    s0, s1, p0, p1 = swap(s0, s1, p0, p1)
    s1, s2, p1, p2 = swap(s1, s2, p1, p2)
    s0, s1, p0, p1 = swap(s0, s1, p0, p1)
    with np.errstate(invalid="ignore", divide="ignore"):
        one = s2 * s2 / ((s2 - s0) * (s2 - s1))           # only s2 > 0
        gone = s0 * s0 / ((s1 - s0) * (s2 - s0))          # only s0 <= 0: the negative corner's triangle
        if position is None:
            return np.where(s0 > 0, 1.0, np.where(s2 <= 0, 0.0, np.where(s1 <= 0, one, 1.0 - gone)))
        whole = 1.0 + kappa * (2.0 * (p0 + p1 + p2) / 3.0 - 1.0)
        # the positive corner's triangle: s2's corner and the zeros on its two edges; the negative one's
        top = p2 + ((p0 - p2) * s2 / (s2 - s0) + (p1 - p2) * s2 / (s2 - s1)) / 3.0
        low = p0 + ((p1 - p0) * s0 / (s0 - s1) + (p2 - p0) * s0 / (s0 - s2)) / 3.0
        one = one * (1.0 + kappa * (2.0 * top - 1.0))
        two = whole - gone * (1.0 + kappa * (2.0 * low - 1.0))
    return np.where(s0 > 0, whole, np.where(s2 <= 0, 0.0, np.where(s1 <= 0, one, two)))


def _lagrange(nodes: np.ndarray, values: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The polynomial through (nodes, values) at x (Lagrange's form: a handful of nodes)."""
    out = np.zeros_like(np.asarray(x, float))
    for i, (xi_, yi) in enumerate(zip(nodes, values)):
        basis = np.ones_like(out)
        for j, xj in enumerate(nodes):
            if j != i:
                basis *= (x - xj) / (xi_ - xj)
        out += yi * basis
    return out


def _hat_masses(nodes: np.ndarray, std: float, bottom: float, top: float) -> np.ndarray:
    """Probability of a N(0, std^2) height shared between ``nodes`` by hat functions, the heights
    outside (bottom, top) (falls) removed, the tails beyond the end nodes clamped to them."""
    n = nodes.size

    def cdf(x):
        return ndtr(np.asarray(x, float) / std)

    def first(x):  # int_-inf^x h pdf(h) dh
        z = np.asarray(x, float) / std
        return -std * np.exp(-0.5 * z * z) / math.sqrt(2.0 * math.pi)

    w = np.zeros(n)
    if bottom < nodes[0]:
        w[0] += cdf(min(nodes[0], top)) - cdf(bottom)      # below the first node
    if top > nodes[-1]:
        w[-1] += cdf(top) - cdf(max(nodes[-1], bottom))    # above the last node
    for m in range(n - 1):
        a, b = max(nodes[m], bottom), min(nodes[m + 1], top)
        if b <= a:
            continue
        mass, mom = cdf(b) - cdf(a), first(b) - first(a)
        width = nodes[m + 1] - nodes[m]
        w[m] += (nodes[m + 1] * mass - mom) / width
        w[m + 1] += (mom - nodes[m] * mass) / width
    return np.clip(w, 0.0, 1.0)


def _admissible_range(nodes: np.ndarray, ratio: np.ndarray, friction: float, lo: float, hi: float) -> tuple:
    """The interval of landing heights whose impact needs at most ``friction`` (the ratio |Ix| / Iy
    of the landing foot, interpolated through its values at ``nodes``), within [lo, hi]: the one
    around 0, or where level ground slips, the one nearest 0 (D490: the heights that hold need not
    hold level ground; an empty range there was a cliff of MFPT = 1 in the design space). (0, 0)
    when no height holds."""
    if not math.isfinite(friction):
        return lo, hi
    h = np.linspace(lo, hi, 201)
    margin = friction - _lagrange(nodes, ratio, h)
    holds = np.flatnonzero(margin > 0)
    if holds.size == 0:
        return 0.0, 0.0
    k0 = int(holds[np.argmin(np.abs(h[holds]))])
    bottom, top = lo, hi
    for k in range(k0, 0, -1):
        if margin[k - 1] <= 0:
            bottom = h[k] - margin[k] * (h[k] - h[k - 1]) / (margin[k] - margin[k - 1])
            break
    for k in range(k0, h.size - 1):
        if margin[k + 1] <= 0:
            top = h[k] + margin[k] * (h[k + 1] - h[k]) / (margin[k] - margin[k + 1])
            break
    return float(bottom), float(top)


def surrogate_mfpt(biped: Biped, path: ReferencePath, xi_c: float, std: float, friction: float = math.inf,
                   xi_nodes: int = XI_NODES, height_nodes: int = HEIGHT_NODES,
                   model: StepModel | None = None, stance: bool = True) -> SurrogateResult:
    """The surrogate chain's MFPT of a gait's cycle on normal landing heights of deviation ``std`` [m]
    (``_surrogate_mfpt``'s parameters). A design the optimiser tries far from any gait can overflow
    the closed forms: its non-finite margins and masses count as falls, without warnings."""
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        return _surrogate_mfpt(biped, path, xi_c, std, friction, xi_nodes, height_nodes, model, stance)


def _surrogate_mfpt(biped: Biped, path: ReferencePath, xi_c: float, std: float, friction: float = math.inf,
                   xi_nodes: int = XI_NODES, height_nodes: int = HEIGHT_NODES,
                   model: StepModel | None = None, stance: bool = True) -> SurrogateResult:
    """The surrogate chain's MFPT of a gait's cycle on normal landing heights of deviation ``std`` [m].

    Parameters
    ----------
    biped, path : Biped, ReferencePath
        The designed gait.
    xi_c : float
        Its cycle's pre-impact xi [(kg m^2/s)^2].
    std : float
        Standard deviation of the landing heights [m] (> 0).
    friction : float
        Coulomb coefficient at the impacts (inf: none) [-].
    xi_nodes, height_nodes : int
        The chain's grid [-].
    stance : bool
        Whether a step whose stance foot lifts off or slips along the stance falls (``StepModel.
        start_bounds``); False: rocking back only, as before the stance limits were modelled.
    """
    if not std > 0:
        raise ValueError(f"std must be > 0, got {std}")
    m = model if model is not None else step_model(biped, path, friction)
    # heights on +-HEIGHT_SIGMAS sigma, but not past the lowest landing and the trip height, beyond
    # which every landing falls (at sigma = 2 cm 4 sigma is 8 cm, and 6 of 9 nodes lay there): the
    # nodes uniform on each side of 0 (a node)
    half = np.linspace(0.0, 1.0, height_nodes // 2 + 1)
    below = min(HEIGHT_SIGMAS * std, -m.lowest_landing)
    above = min(HEIGHT_SIGMAS * std, m.trip_height)
    if below > 0 and above > 0:
        heights = np.concatenate([-below * half[::-1], above * half[1:]])
    else:  # level ground cannot be landed on: nothing walks (below)
        heights = std * np.linspace(-HEIGHT_SIGMAS, HEIGHT_SIGMAS, height_nodes)
    if xi_nodes % 2 == 0 or height_nodes % 2 == 0:
        raise ValueError("xi_nodes and height_nodes must be odd (xi_c and level ground are nodes)")
    n_xi, n_h = xi_nodes, heights.size
    top = m.trip_height
    lowest = m.lowest_landing
    # the impact at IMPACT_NODES Chebyshev points over the heights that can be landed on (held:
    # whether the landing foot holds is the friction's cut below, a polynomial through them)
    lo, hi = max(lowest, float(heights[0])), min(top, float(heights[-1]))
    if not hi > lo:
        return SurrogateResult(1.0, 1.0, top, 0.0)
    cheb = 0.5 * (lo + hi) + 0.5 * (hi - lo) * np.cos(np.pi * (np.arange(IMPACT_NODES) + 0.5) / IMPACT_NODES)
    # the landing's pieces exactly at every height the chain uses (its nodes, the transient's finer
    # heights; a polynomial through the Chebyshev nodes misses the start reaction, which turns
    # within a few mm, D400), in one batched call with the Chebyshev nodes that bound the range
    fine = _transient_heights(heights)                                            # the nodes among them
    n_c, r = cheb.size, TRANSIENT_REFINE
    landed = np.concatenate([cheb, np.clip(fine, lo, hi)])
    t_every = m.touchdown(landed)  # (elementwise: one call for both)
    t_fine = t_every[n_c:]
    every = m.memo(("landings", landed.tobytes()), lambda: m.landings(landed, touchdown=t_every))
    impacts = every[:n_c]
    if not np.all(impacts[:, 2] > 0):  # a held impact that cannot be solved: its side of the grid falls
        keep = impacts[:, 2] > 0
        if keep.sum() < 2:
            return SurrogateResult(1.0, 1.0, top, 0.0)
        lo, hi = float(cheb[keep].min()), float(cheb[keep].max())
        cheb, impacts = cheb[keep], impacts[keep]
        t_fine = m.touchdown(np.clip(fine, lo, hi))
        every = np.concatenate([impacts, m.landings(np.clip(fine, lo, hi), touchdown=t_fine)])
        n_c = cheb.size
    fine_pieces = every[n_c:]                                                          # (n_f, LANDING_PIECES)
    bottom, top_cut = _admissible_range(cheb, impacts[:, 3], m.friction, min(lo, 0.0), max(hi, 0.0))
    bottom, top_cut = max(bottom, lowest), min(top_cut, top)
    masses = _hat_masses(heights, std, bottom, top_cut)    # P(next height at node m, no fall at landing)
    alive = (heights >= lo - 1e-12) & (heights <= hi + 1e-12) | (masses > 0)
    t_td = t_fine[::r]                                                               # at the nodes
    # the xi grid follows the ridge: the pre-impact xi of a step from the cycle's level landing to
    # each height, shifted so that (xi_c, 0) is a node
    level = fine_pieces[r * (n_h // 2)]
    start_c = m.start_xi(level[None], np.array([xi_c]), m.momentum)[0, 0]
    row_fine = m.propagate(level[1], start_c, t_fine)
    row_fine = row_fine + (xi_c - row_fine[r * (n_h // 2)])
    row = row_fine[::r]
    zeta = XI_SPAN * xi_c * np.linspace(-1.0, 1.0, n_xi)                           # offsets from the ridge
    xi = row[:, None] + zeta[None, :]                                                # (n_h, n_xi)
    # cell edges of the xi nodes: a node stands for its cell
    dz = zeta[1] - zeta[0]
    cuts = np.concatenate([zeta - 0.5 * dz, [zeta[-1] + 0.5 * dz]])
    edges_fine = row_fine[:, None] + cuts                                             # (n_f, n_xi + 1)
    # (f: a height landed on, k: next height) -> the next step from th3_new(f) to t_td[k]. A state at
    # height node j stands for the heights its hat function gathers, weighted by the density: each
    # of the finer heights f has its own impact, start xi and bounds, and its cells' shares are
    # averaged with those weights (at the node alone, a fall boundary between nodes moves the
    # tail's probability by the density's change across a cell, a factor e^2 at 2-3 sigma)
    lowest_start, highest_start = m.memo(("bounds", fine_pieces[:, 1].tobytes(), t_td.tobytes(), stance), lambda: m.start_bounds(
        fine_pieces[:, 1][:, None], t_td[None, :], stance=stance))                    # (n_f, n_h) each
    xi_fine = row_fine[:, None] + zeta[None, :]                                       # (n_f, n_xi)
    # the start xi after each landing from the cells' edges and from their nodes (elementwise: one call)
    starts = m.start_xi(fine_pieces, np.concatenate([edges_fine, xi_fine], axis=1), m.momentum)
    start_edges, start_nodes = starts[:, :n_xi + 1], starts[:, n_xi + 1:]              # (n_f, n_xi + 1), (n_f, n_xi)
    # the share of each (fine interval, xi cell) rectangle where the stance reaches t_td[k]: the
    # area where the piecewise-linear interpolants of both margins (start xi above the lowest start,
    # below the highest) are positive (``_area_positive``; a share per sampled height would make a
    # fall boundary between the finer heights a step of one interval's probability)
    large = 1e3 * xi_c  # an absent upper bound (inf): a margin as good as any
    # per (node j, fine interval) pair: the interval's probability among the heights node j stands
    # for, and how it leans across the interval (the density and the hat change across it: kappa
    # weights the area shares, and the ends' split where the surviving mass goes from)
    moments = _hat_moments(fine, heights, std, bottom, top_cut) * alive[:, None, None]    # (n_h, n_f - 1, 2)
    jj, ff = np.nonzero(moments.sum(axis=-1) > 0)                                    # (node, interval) pairs
    ends = moments[jj, ff]                                                            # (pairs, 2)
    weight = ends.sum(axis=-1)
    kappa = np.clip(3.0 * (ends[:, 1] - ends[:, 0]) / weight, -1.0, 1.0)[:, None, None, None]
    pair = np.stack([ff, ff + 1], axis=1)                                             # (pairs, 2) fine heights
    low_margin = np.moveaxis((start_edges[:, :, None] - lowest_start[:, None, :])[pair], 3, 1)  # (pairs, n_h, 2, n_xi + 1)
    high_margin = np.moveaxis(np.minimum(highest_start[:, None, :] - start_edges[:, :, None], large)[pair], 3, 1)
    share = (_area_positive(low_margin, kappa) * _area_positive(high_margin, kappa))[:, :, 0, :]  # (pairs, n_h, n_xi)
    share = np.swapaxes(share, 1, 2) * ((xi_fine[ff] > 0) & (xi_fine[ff + 1] > 0))[:, :, None]   # (pairs, n_xi, n_h)
    if stance:  # the transient after the impact: the share of each (height, xi) rectangle it survives
        margins = m.transient_margins(fine_pieces, edges_fine, start_edges)           # (n_f, n_xi + 1)
        share = share * _area_positive(margins[pair], kappa[:, 0])[:, 0, :, None]
    # the next pre-impact xi from each finer height: where its mass goes depends on it, not only on
    # whether it survives (after a deep landing the next step starts further back); an interval's
    # surviving mass goes from its two ends in the proportions of ``ends``
    nxt = m.propagate(fine_pieces[:, 1][:, None, None], start_nodes[:, :, None],
                      t_td[None, None, :])                                              # (n_f, n_xi, n_h)
    first, last = xi[:, 0][None, :], xi[:, -1][None, :]
    clamped = float(np.mean((nxt[r * (n_h // 2)] < first) | (nxt[r * (n_h // 2)] > last)))
    # each next xi shared between three xi nodes by quadratic B-spline weights (C1 in xi, so the
    # MFPT has a continuous gradient; hat functions would kink it wherever a next xi crosses a node)
    broken = ~np.isfinite(nxt)  # overflowed closed forms: falls
    nxt = np.where(broken, first[None], nxt)
    share = np.where(np.isfinite(share) & ~broken[ff] & ~broken[ff + 1], share, 0.0)
    u = np.clip((nxt - first[None]) / dz, 0.0, n_xi - 1.0)
    centre = np.clip(np.floor(u + 0.5).astype(int), 0, n_xi - 1)
    f = u + 0.5 - np.floor(u + 0.5)
    spline = ((centre - 1, 0.5 * (1.0 - f) ** 2), (centre, 0.5 * (1.0 + 2.0 * f * (1.0 - f))), (centre + 1, 0.5 * f * f))
    mass = share * masses[None, None, :]                                              # (pairs, n_xi, n_h)
    ii, kk = np.meshgrid(np.arange(n_xi), np.arange(n_h), indexing="ij")
    rows = np.broadcast_to(ii[None] * n_h + jj[:, None, None], mass.shape).ravel()
    rows = np.concatenate([rows] * 6)
    cols = np.concatenate([(np.clip(node[ff + end], 0, n_xi - 1) * n_h + kk[None]).ravel()
                           for end in (0, 1) for node, _ in spline])
    data = np.concatenate([(mass * ends[:, end, None, None] * spline_weight[ff + end]).ravel()
                           for end in (0, 1) for _, spline_weight in spline])
    n = n_xi * n_h
    if n <= 1000:  # duplicates summed first (one bincount; the sparse constructor sorts every one)
        Q = np.bincount(rows * n + cols, weights=data, minlength=n * n).reshape(n, n)
        system, leaving = sparse.csc_matrix(np.eye(n) - Q), Q.sum(axis=1)
    else:  # a fine grid: a dense n x n would not fit
        Q = sparse.csc_matrix((data, (rows, cols)), shape=(n, n))  # duplicates are summed
        system, leaving = sparse.identity(n, format="csc") - Q, np.asarray(Q.sum(axis=1)).ravel()
    steps = spsolve(system, np.ones(n))
    start_weights = np.zeros((n_xi, n_h))
    start_weights[(xi_nodes - 1) // 2, n_h // 2] = 1.0  # xi_c is the middle node
    pi0 = start_weights.ravel()
    mfpt = float(pi0 @ steps)
    fall = float(1.0 - pi0 @ leaving)
    if not math.isfinite(mfpt) and not mfpt == math.inf:  # a singular I - Q: never falls; a NaN: not a gait
        mfpt = 1.0
    return SurrogateResult(mfpt if mfpt > 0 else math.inf, fall, top, clamped)
