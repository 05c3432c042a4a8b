"""The impact's one rule (``model.impact_rule``) and the three routes that apply it: ``Biped.impact``
(Python, LAPACK), the stability batch's ``no_slip_impacts`` (numpy over a batch, friction = inf) and the
fast engine's compiled impact (``sim.fast.compiled_impact``, numba, Gaussian elimination).

The routes solve their KKT systems each in their own way, so they agree on the mode pair, the
consistent pairs and the verdict exactly and on the numbers to round-off (relative to the velocity
and impulse scales of the pre-impact state), on random states and friction coefficients and where
the rule decides by a hair: the stick/slip boundary of the landing foot's cone, mu -> inf, and a
trailing foot whose held normal impulse changes sign (it stays or lifts). The physics of the
chosen impact is checked as physics: no energy is created and the contact constraints of each
foot's mode hold.
"""

import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import brentq

from arcstudy.control.reference import configuration
from arcstudy.model import impact_rule as rule
from arcstudy.model.biped import Biped
from arcstudy.model.codegen import load_generated
from arcstudy.model.params import RobotParams
from arcstudy.sim.fast import compiled_impact
from arcstudy.studies.stability.batch import no_slip_impacts

#: Round-off between the routes' solves, relative to the velocity and impulse scales (measured
#: <= 6e-14 between LAPACK and the kernel's elimination; the batch stacks LAPACK's solves).
ROUND_OFF = 1e-12
S, SL, L = rule.MODE_STICK, rule.MODE_SLIDE, rule.MODE_LIFT


def _state(rng):
    step, torso = rng.uniform(0.06, 0.5), rng.uniform(-0.2, 0.2)
    q = configuration(np.array([step, torso, 0.8, 0.8]), -step / 2)
    dq = np.array([*rng.uniform(-3, 3, 4), rng.uniform(-3, -0.05)])
    return q, dq


def _scales(biped, q, dq):
    """(largest |q'e|, largest |De q'e|) of the pre-impact state: the velocity and impulse scales."""
    qe, dqe = biped.extended_state(q, dq)
    return max(np.max(np.abs(dqe)), 1.0), max(np.max(np.abs(biped.mass_matrix_ext(qe) @ dqe)), 1.0)


def _batch(bipeds, states):
    gen, _ = load_generated()
    P = np.array([b.p for b in bipeds]).T
    q = np.array([s[0] for s in states])
    dq = np.array([s[1] for s in states])
    return no_slip_impacts(gen, P, q, dq)


def assert_same_impact(got, ref, biped, q, dq, listed=True):
    """The same impact: mode pair, verdict and reason, and (``listed``) every consistent pair
    listed; velocities and impulses to round-off."""
    assert (got.modes, got.case, got.failure, got.admissible, got.reason) == \
           (ref.modes, ref.case, ref.failure, ref.admissible, ref.reason)
    if listed:
        assert got.consistent == ref.consistent
    scale_v, scale_i = _scales(biped, q, dq)
    np.testing.assert_allclose(got.dqe_plus, ref.dqe_plus, rtol=0, atol=ROUND_OFF * scale_v)
    np.testing.assert_allclose(got.impulses, ref.impulses, rtol=0, atol=ROUND_OFF * scale_i)


def assert_physical(imp, biped, q, dq, mus):
    """No energy created; each foot's contact constraint of its mode holds (to round-off at the
    velocity scale): a held foot's contact point stops, a sliding one stops vertically and its
    tangential impulse is on the cone, a lifting one has no impulse and moves up."""
    scale_v, scale_i = _scales(biped, q, dq)
    assert imp.kinetic_after <= imp.kinetic_before * (1 + 1e-12) + 1e-12
    for leg, mode, mu in ((1, imp.modes[0], mus[0]), (0, imp.modes[1], mus[1])):
        v, (ix, iy) = imp.contact_velocities[leg], imp.impulses[leg]
        if mode == "stick":
            np.testing.assert_allclose(v, 0.0, rtol=0, atol=1e-10 * scale_v)
        elif mode == "slide":
            assert abs(v[1]) <= 1e-10 * scale_v
            assert ix == pytest.approx(-np.sign(v[0]) * mu * iy, abs=1e-10 * scale_i)
        else:
            assert ix == 0.0 and iy == 0.0 and v[1] > 0.0


# --- the rule itself ---------------------------------------------------------------------------
def test_mode_attempts_follow_the_orders_of_preference():
    at_inf = [tuple(row) for row in rule.mode_attempts(math.inf, math.inf, rule.ALL_MODES)]
    assert at_inf == [(S, 0, S, 0), (S, 0, L, 0), (L, 0, S, 0), (L, 0, L, 0)]  # no foot slides without a finite mu
    finite = [tuple(row) for row in rule.mode_attempts(0.6, 0.6, rule.ALL_MODES)]
    assert len(finite) == len(set(finite)) == rule.MAX_MODE_PAIRS
    assert finite[:4] == [(S, 0, S, 0), (S, 0, L, 0), (S, 0, SL, 1), (S, 0, SL, -1)]
    assert [m for m, *_ in finite] == sorted((m for m, *_ in finite), key=rule.LANDING_ORDER.index)
    held = rule.landing_mask(("stick",))
    assert {row[0] for row in rule.mode_attempts(0.6, 0.6, held)} == {S}
    assert rule.landing_friction(0.6, held) == math.inf and rule.landing_friction(0.6, rule.ALL_MODES) == 0.6


def test_the_rule_gives_the_same_verdicts_on_arrays_as_on_scalars():
    """What the batch calls on arrays (the consistency test, the tolerances, the fallback) is the
    scalar rule element by element, at and around the tolerances' edges."""
    rng = np.random.default_rng(3)
    n = 4000
    tol_v, tol_i = rule.mode_tolerances(rng.uniform(0, 5, n), rng.uniform(0, 50, n))
    edge = rng.choice([-1.0, 0.0, 1.0], n)
    ix, vx = rng.normal(size=n), rng.normal(size=n)
    iy = np.where(rng.random(n) < 0.5, edge * tol_i, rng.normal(size=n))
    verdicts = np.zeros((3, 2), int)
    vy = np.where(rng.random(n) < 0.5, edge * tol_v, rng.normal(size=n))
    for mode in (S, SL, L):
        for direction in ((1.0, -1.0) if mode == SL else (0.0,)):
            for mu in (0.0, 0.6, math.inf):
                arrays = rule.mode_consistent(mode, direction, ix, iy, vx, vy, mu, tol_v, tol_i)
                scalars = [bool(rule.mode_consistent(mode, direction, *args, mu, tv, ti))
                           for *args, tv, ti in zip(ix, iy, vx, vy, tol_v, tol_i)]
                assert arrays.tolist() == scalars
                verdicts[mode] += np.bincount(scalars, minlength=2)
    assert np.all(verdicts > 0)  # both verdicts of each mode occur
    assert rule.fallback_trailing_mode(iy).tolist() == [rule.fallback_trailing_mode(float(y)) for y in iy]
    assert rule.mode_tolerances(0.0, 0.0) == (rule.IMPACT_TOLERANCE * rule.IMPACT_SCALE_FLOOR,) * 2


def test_numba_compiles_the_rule_functions_as_they_are():
    """The kernels compile these function objects: compiled, they decide as in Python."""
    numba = pytest.importorskip("numba")
    consistent = numba.njit(rule.mode_consistent)
    attempts = numba.njit(rule.mode_attempts)
    fallback = numba.njit(rule.fallback_trailing_mode)
    failure = numba.njit(rule.failure)
    rng = np.random.default_rng(5)
    for _ in range(300):
        args = (*rng.normal(size=4) * rng.choice([1e-12, 1.0]), rng.choice([0.0, 0.5, math.inf]), 1e-10, 1e-10)
        for mode in (S, SL, L):
            for direction in (1.0, -1.0):
                assert consistent(mode, direction, *args) == rule.mode_consistent(mode, direction, *args)
    for mus in ((math.inf, math.inf), (0.6, math.inf), (math.inf, 0.0), (0.2, 0.3)):
        for mask in (rule.ALL_MODES, rule.landing_mask(("stick",))):
            np.testing.assert_array_equal(attempts(*mus, mask), rule.mode_attempts(*mus, mask))
    assert [fallback(y) for y in (-1.0, 0.0, 1.0)] == [L, S, S]
    assert [failure(f, m) for f in (False, True) for m in (S, SL, L)] == \
           [rule.failure(f, m) for f in (False, True) for m in (S, SL, L)]


def test_the_analytic_map_and_the_reference_engine_do_not_import_numba():
    code = ("import sys; import arcstudy.model.biped, arcstudy.model.impact_rule, arcstudy.sim.scipy_integrator, "
            "arcstudy.studies.stability.batch; assert 'numba' not in sys.modules, 'numba imported'")
    subprocess.run([sys.executable, "-c", code], check=True)


# --- the three routes ------------------------------------------------------------------------------
@pytest.mark.slow
def test_the_three_routes_agree_on_random_states_and_friction():
    rng = np.random.default_rng(11)
    bipeds, states, at_inf, chosen = [], [], [], set()
    for _ in range(400):
        biped = Biped(RobotParams(radius=rng.uniform(0.0, 1.2)))
        q, dq = _state(rng)
        mus = tuple(math.inf if rng.random() < 0.3 else rng.uniform(0.0, 2.0) for _ in range(2))
        ref = biped.impact(q, dq, friction=mus)
        got = compiled_impact(biped, q, dq, mus)
        assert_same_impact(got, ref, biped, q, dq)
        if ref.consistent:
            assert_physical(got, biped, q, dq, mus)
            assert_physical(ref, biped, q, dq, mus)
            chosen.add(ref.modes)
        bipeds.append(biped)
        states.append((q, dq))
        at_inf.append(biped.impact(q, dq))
    assert {("stick", "stick"), ("slide", "stick"), ("stick", "slide"), ("stick", "lift")} <= chosen
    batch = _batch(bipeds, states)
    for k, (ref, biped, (q, dq)) in enumerate(zip(at_inf, bipeds, states)):
        assert (batch["impact_modes"][k], batch["impact_solutions"][k], batch["case"][k],
                batch["admissible"][k], batch["reason"][k]) == \
               ("/".join(ref.modes), len(ref.consistent), ref.case, ref.admissible, ref.reason)
        scale_v, scale_i = _scales(biped, q, dq)
        np.testing.assert_allclose(batch["impulses"][k], ref.impulses, rtol=0, atol=ROUND_OFF * scale_i)
        np.testing.assert_allclose(batch["dq"][k], ref.dq, rtol=0, atol=ROUND_OFF * scale_v)
    assert len(set(batch["impact_modes"])) >= 2 and not all(batch["admissible"])


def _held_impulses(biped, q, dq):
    """Both feet held: the impulses [[Ix1, Iy1], [Ix2, Iy2]] that stop both contact points, from
    De (q'e+ - q'e-) = J^T I and J q'e+ = 0 (the Schur complement, not the rule's KKT solve) [N s]."""
    qe, dqe = biped.extended_state(q, dq)
    De = biped.mass_matrix_ext(qe)
    J = np.vstack(biped.contact_jacobians_ext(qe))
    impulses = np.linalg.solve(J @ np.linalg.solve(De, J.T), -J @ dqe)
    return impulses.reshape(2, 2)


def _held_landing_state(rng):
    """A random state whose held impact holds both feet (both_stay) with a landing ratio in (0.05, 1.5)."""
    while True:
        biped = Biped(RobotParams(radius=rng.uniform(0.0, 1.2)))
        q, dq = _state(rng)
        imp = biped.impact(q, dq)
        if imp.case == "both_stay" and 0.05 < imp.friction_landing < 1.5 and 0.05 < imp.friction_trailing < 1.5:
            return biped, q, dq, imp


def test_stick_and_slip_either_side_of_the_cone_s_edge():
    """mu where the held foot's |Ix| exceeds mu Iy by 10 tolerances (``mode_tolerances``' tol_i, at
    the impulse scale): it is not held (the landing foot slides, the step is a slip; the trailing
    foot lifts where released it moves up, which the rule prefers, else it slides); by a tenth of
    one: still held. The compiled impact decides the same each time, and every impact is physical."""
    rng = np.random.default_rng(2)
    trailing = set()
    for _ in range(12):
        biped, q, dq, held = _held_landing_state(rng)
        _, tol_i = rule.mode_tolerances(*_scales(biped, q, dq))
        for leg in (1, 0):  # landing, trailing
            ix, iy = held.impulses[leg]
            for margin, is_held in ((10.0, False), (0.1, True)):
                mu = (abs(ix) - margin * tol_i) / iy
                mus = (mu, math.inf) if leg == 1 else (math.inf, mu)
                ref = biped.impact(q, dq, friction=mus)
                mode = ref.modes[0] if leg == 1 else ref.modes[1]
                if is_held:
                    assert ref.modes == ("stick", "stick")
                elif leg == 1:
                    assert mode == "slide" and ref.failure == "slip" and not ref.admissible
                else:
                    assert mode in ("lift", "slide") and ref.admissible
                    trailing.add(mode)
                assert_same_impact(compiled_impact(biped, q, dq, mus), ref, biped, q, dq)
                assert_physical(ref, biped, q, dq, mus)
    assert "slide" in trailing


def test_large_friction_tends_to_the_no_slip_impact_in_every_route():
    """mu -> inf: a finite but huge coefficient gives the no-slip impact's modes and impulses where
    that impact is admissible, in every route. Where it is not, mu = inf is no limit: a huge finite
    mu may find a foot sliding with a vanishing normal impulse and a finite tangential one (the
    trailing foot's slide makes some impacts admissible that have no consistent pair at mu = inf;
    the landing foot's slide names a bounce ``slip``), which mu = inf does not try. There the
    routes still agree with each other."""
    rng = np.random.default_rng(4)
    admissible = 0
    for _ in range(40):
        biped = Biped(RobotParams(radius=rng.uniform(0.0, 1.2)))
        q, dq = _state(rng)
        ref = biped.impact(q, dq)
        huge = biped.impact(q, dq, friction=1e9)
        # mu = 1e9 times a vanishing impulse's round-off can tip a pair other than the one chosen
        # (a held trailing foot's cone when the landing foot lifts): the pairs listed may differ
        assert_same_impact(compiled_impact(biped, q, dq, 1e9), huge, biped, q, dq, listed=False)
        assert_same_impact(compiled_impact(biped, q, dq), ref, biped, q, dq)
        if ref.admissible:
            admissible += 1
            assert huge.modes == ref.modes and huge.admissible
            _, scale_i = _scales(biped, q, dq)
            np.testing.assert_allclose(huge.impulses, ref.impulses, rtol=0, atol=1e-9 * scale_i)
    assert 0 < admissible < 40


def test_a_trailing_foot_that_stays_or_lifts_is_decided_alike_by_every_route():
    """Along a line of pre-impact rates the held trailing foot's normal impulse changes sign: on
    one side it stays (both_stay), on the other it lifts (lift_off); near the crossing, within the
    rule's tolerance, both pairs are consistent. The three routes agree at every point of the line."""
    rng = np.random.default_rng(8)
    found = tries = 0
    while found < 4:
        tries += 1
        assert tries < 500, "no line crosses from both_stay to lift_off"
        biped = Biped(RobotParams(radius=rng.uniform(0.0, 1.2)))
        q, dq0 = _state(rng)
        direction = rng.normal(size=5)
        direction[4] = 0.0

        def held_iy1(s, biped=biped, q=q, dq0=dq0, direction=direction):
            return _held_impulses(biped, q, dq0 + s * direction)[0, 1]

        a, b = held_iy1(-2.0), held_iy1(2.0)
        if a * b >= 0:
            continue
        s0 = brentq(held_iy1, -2.0, 2.0, xtol=1e-14)
        offsets = s0 + np.array([-1e-3, -1e-9, 0.0, 1e-9, 1e-3])
        states = [(q, dq0 + s * direction) for s in offsets]
        refs = [biped.impact(*st) for st in states]
        if {refs[0].case, refs[-1].case} != {"both_stay", "lift_off"}:
            continue  # the landing foot bounces off there: no trailing foot to decide about
        found += 1
        batch = _batch([biped] * len(states), states)
        for k, (ref, st) in enumerate(zip(refs, states)):
            assert_same_impact(compiled_impact(biped, *st), ref, biped, *st)
            assert (batch["case"][k], batch["impact_solutions"][k]) == (ref.case, len(ref.consistent))
            if ref.consistent:
                assert_physical(ref, biped, *st, (math.inf, math.inf))
