"""The bound that spares most accepted steps the contact-dip sampling (``kernels.step.
contact_dips_possible``, ``kernels.biped.com_jerk_bounds``): the CoM's trigonometric form it rests
on is the generated CoM; along the step's interpolant the contact forces never change faster than
it says; and where it proves that an inequality cannot dip, the exact test finds no dip either.

The interpolant is the one ``contact_dips`` samples: ``hermite_accelerations`` between the nodes of
a real single-support phase (and of random steps), the contact forces from the generated CoM
Jacobian and acceleration bias there (``contact_margins``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcstudy.control.tracking import Gains
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.sim.hybrid import Simulator, cycle_start_state
from arcstudy.studies.common import prepare

SOFT = Gains(kp=(400.0,) * 4, kd=(40.0,) * 4)


@pytest.fixture(scope="module")
def kernels():
    from arcstudy.sim.compile import load_kernels
    from arcstudy.sim.kernels import biped, layout, model, step

    load_kernels()
    return biped, layout, model, step


def _phase(g, friction=math.inf, gains=None, ground=None, steps=1, perturb=1.0):
    """The nodes of the last single-support phase of a short run, with its integrator's arguments."""
    sim = Simulator(g.biped, g.path, engine="fast", friction=friction, sample_rate=0.0,
                    **({"gains": gains} if gains else {}))
    q0, dq0 = cycle_start_state(g.biped, g.path, perturb * g.map.xi_c)
    x = np.concatenate([q0, dq0])
    if steps > 1:
        start = sim.run(q0, dq0, steps - 1, record=False, ground=ground)
        x = np.concatenate(start.final_state)
    integ = sim.integrator
    if ground is not None:
        from arcstudy.sim.ground import GroundLevels
        integ._set_levels(GroundLevels(takeoff=-ground[0] if steps == 2 else 0.0, landing=0.0))
    p, coeffs, kp, kd, settings = integ.arguments
    code, n, node_t, node_x, node_f, guard, _ = integ.kernels.integrate_step(
        x, 0.0, 2.0, p, coeffs, kp, kd, settings, *integ.dop)
    return p, settings.copy(), node_t[:n], node_x[:n], node_f[:n], guard, code


@pytest.fixture(scope="module")
def phases(gaits):
    """Single-support phases: the cycle at R = 0, 0.5 and 0.8 (finite friction at 0.5), and the
    step after a drop under soft gains at R = 0.8, whose normal force dips within one accepted
    step (tests/test_contact_events.py)."""
    out = {f"cycle R={r}": _phase(gaits(r), perturb=1.1) for r in (0.0, 0.5, 0.8)}
    out["friction 0.6"] = _phase(gaits(0.5), friction=0.6)
    dip = prepare(RobotParams(radius=0.8), GaitParams(), calibrate_xi=16.27)
    out["dip"] = _phase(dip, gains=SOFT, ground=[-0.0593], steps=2)
    return out


def test_the_com_in_its_trigonometric_form_is_the_generated_com(kernels, gaits):
    biped, layout, model, _ = kernels
    rng = np.random.default_rng(3)
    for radius in (0.0, 0.5, 0.8):
        p = gaits(radius).biped.p
        work = np.empty(layout.W_SIZE)
        for _ in range(50):
            x = np.concatenate([rng.uniform(-1.5, 1.5, 5) + [0.5, 0.5, 0, 0, 0], np.zeros(5)])
            l1, l2, th1, th2, th3 = x[:5]
            model.com_at(x, p, work, 0)
            la, ka, lb, kb, lc = biped.com_lengths(l1, l2, p)
            phi1, phi2 = th1 - th3, th2 - th1 + th3
            x_g = -radius * th3 - la * math.sin(th3) + lb * math.sin(phi2) - lc * math.sin(phi1)
            y_g = radius + la * math.cos(th3) - lb * math.cos(phi2) - lc * math.cos(phi1)
            assert work[0] == pytest.approx(x_g, abs=1e-12)
            assert work[1] == pytest.approx(y_g, abs=1e-12)
            # the lengths are affine in l1 and l2 with the slopes the bound takes
            la2, _, lb2, _, _ = biped.com_lengths(l1 + 0.25, l2 - 0.5, p)
            assert la2 - la == pytest.approx(0.25 * ka, abs=1e-14)
            assert lb2 - lb == pytest.approx(-0.5 * kb, abs=1e-14)


def _forces(biped, layout, step, p, settings, t, y, f, t1, y1, f1, s):
    """(R_x, R_y) [N] at the fraction s of the step on its interpolant."""
    xs, fs, work = np.empty(10), np.empty(10), np.empty(layout.W_SIZE)
    step.hermite_accelerations(t, y, f, t1, y1, f1, t + s * (t1 - t), xs, fs)
    biped.contact_margins(xs, fs, p, settings, work)
    return work[layout.W_R], work[layout.W_R + 1]


def _steps(phase, random_steps, rng):
    """(t, y, f, t1, y1, f1) of a phase's consecutive nodes, then of random steps around them."""
    p, settings, node_t, node_x, node_f, *_ = phase
    for j in range(len(node_t) - 1):
        yield node_t[j], node_x[j], node_f[j], node_t[j + 1], node_x[j + 1], node_f[j + 1]
    for _ in range(random_steps):
        j = rng.integers(len(node_t) - 1)
        h = 10 ** rng.uniform(-4, -1.5)
        y, y1 = node_x[j].copy(), node_x[j].copy()
        y[5:] += rng.normal(0, 3, 5)
        y1[5:] += rng.normal(0, 3, 5)
        y1[:5] += h * 0.5 * (y[5:] + y1[5:])
        f, f1 = np.concatenate([y[5:], rng.normal(0, 40, 5)]), np.concatenate([y1[5:], rng.normal(0, 40, 5)])
        yield 0.0, y, f, h, y1, f1


@pytest.mark.parametrize("name", ["cycle R=0.0", "cycle R=0.5", "cycle R=0.8", "dip"])
def test_the_contact_forces_on_the_interpolant_change_no_faster_than_the_bound(kernels, phases, name):
    biped, layout, _, step = kernels
    p, settings, *_ = phases[name]
    mass = settings[layout.S_MASS]
    rng = np.random.default_rng(7)
    closest = 0.0
    s = np.linspace(0.0, 1.0, 41)
    for t, y, f, t1, y1, f1 in _steps(phases[name], 40, rng):
        h = t1 - t
        bx, by = biped.com_jerk_bounds(y, f, y1, f1, h, p)
        forces = np.array([_forces(biped, layout, step, p, settings, t, y, f, t1, y1, f1, si) for si in s])
        # the largest rate between neighbouring samples against the bound on the rate
        rate = np.abs(np.diff(forces, axis=0)).max(axis=0) / (h * (s[1] - s[0]))
        slack = 1e-9 * (np.abs(forces).max(axis=0) / h + mass * np.array([bx, by]))
        assert np.all(rate <= mass * np.array([bx, by]) + slack), (name, t, rate, mass * bx, mass * by)
        closest = max(closest, rate[1] / (mass * by))
    # the bound is a bound, not a bound by orders of magnitude (its slack: Leibniz's rule term by term)
    assert closest > 0.05


@pytest.mark.parametrize("name", ["cycle R=0.0", "cycle R=0.5", "cycle R=0.8", "friction 0.6", "dip"])
def test_where_the_bound_rules_a_dip_out_the_exact_test_finds_none(kernels, phases, name):
    biped, layout, _, step = kernels
    p, settings, node_t, node_x, node_f, guard, code = phases[name]
    work = np.empty(layout.W_SIZE)
    g_old, g_new = np.empty(layout.N_EVENTS), np.empty(layout.N_EVENTS)
    xs, fs, vals, dips = np.empty(10), np.empty(10), np.empty((2, step.N_DIP + 2)), np.empty(4)
    slip = math.isfinite(settings[layout.S_FRICTION])
    ruled_out = possible = 0
    found = []
    for j in range(len(node_t) - 1):
        phase = 1 if 0 <= guard <= j else 0
        t, y, f, t1, y1, f1 = node_t[j], node_x[j], node_f[j], node_t[j + 1], node_x[j + 1], node_f[j + 1]
        biped.event_values(phase, y, f, p, settings, work, g_old)
        biped.event_values(phase, y1, f1, p, settings, work, g_new)
        lift_open = g_old[layout.EV_LIFT_OFF] > 0 and g_new[layout.EV_LIFT_OFF] > 0
        slip_open = slip and g_old[layout.EV_SLIP] > 0 and g_new[layout.EV_SLIP] > 0
        lift_may, slip_may = step.contact_dips_possible(lift_open, slip_open, t, y, f, t1, y1, f1, g_old, g_new,
                                                        p, settings)
        step.contact_dips(lift_open, slip_open, t, y, f, t1, y1, f1, g_old, g_new, p, settings, work, xs, fs,
                          vals, dips)
        for c, (asked, may) in enumerate([(lift_open, lift_may), (slip_open, slip_may)]):
            if not asked:
                continue
            if dips[2 * c + 1] > 0:
                found.append((j, c))
            if may:
                possible += 1
            else:
                ruled_out += 1
                assert dips[2 * c] == dips[2 * c + 1] == -1.0, (name, j, c, dips)
    # on a walking cycle the bound spares most steps the sampling (the soft-gain drop lifts off
    # within a few steps; the dip itself: tests/test_contact_events.py)
    assert ruled_out > (0.8 if name != "dip" else 0.5) * (ruled_out + possible) > 0
    assert not found
    assert code == (layout.OUTCOME_LIFT_OFF if name == "dip" else layout.OUTCOME_TOUCHDOWN)
