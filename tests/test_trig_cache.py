"""The right-hand side's sines and cosines from a cache of the last angles (``kernels.biped.
cached_sincos``, D451): within ~2 ulp of the libm's where the angle-sum formulae serve, the libm's
own value where they do not, and a fresh work vector (``new_work``) without a cache, so that a
kernel's results do not depend on what ran before it. The right-hand side built on it is, to
round-off, the closed loop's q'' from the full D and H (``closed_loop``, the libm's sines)."""

from __future__ import annotations

import math

import numpy as np
import pytest


@pytest.fixture(scope="module")
def kernels():
    from arcstudy.sim.compile import load_kernels
    from arcstudy.sim.kernels import biped, layout

    load_kernels()
    return biped, layout


def test_a_cached_sine_and_cosine_are_the_libms_to_two_ulp(kernels):
    biped, layout = kernels
    rng = np.random.default_rng(11)
    worst = 0.0
    for base in np.concatenate([rng.uniform(-4.0, 4.0, 40), [0.0, math.pi, -math.pi / 2]]):
        work = biped.new_work()
        biped.cached_sincos(base, work, 1)  # no cache yet: the libm's, which becomes the cache
        assert work[layout.W_TRIG + 2] == math.sin(base) and work[layout.W_TRIG + 3] == math.cos(base)
        assert work[layout.W_TRIG_BASE + 3] == base
        for d in np.concatenate([rng.uniform(-1, 1, 30) * biped.TRIG_STEP, [biped.TRIG_STEP, -biped.TRIG_STEP]]):
            a = base + d
            biped.cached_sincos(a, work, 1)
            assert work[layout.W_TRIG_BASE + 3] == base  # served by the cache: it stays
            for value, exact in ((work[layout.W_TRIG + 2], math.sin(a)), (work[layout.W_TRIG + 3], math.cos(a))):
                worst = max(worst, abs(value - exact) / math.ulp(1.0))
        far = base + 1.5 * biped.TRIG_STEP
        biped.cached_sincos(far, work, 1)  # too far: the libm's again, and the new cache
        assert work[layout.W_TRIG + 2] == math.sin(far) and work[layout.W_TRIG_BASE + 3] == far
    # absolute, in ulps of 1 (the values are at most 1): the angle-sum formula's rounding
    assert worst <= 2.0


def test_a_fresh_work_vector_has_no_cache(kernels):
    biped, layout = kernels
    work = biped.new_work()
    assert np.all(np.isnan(work[layout.W_TRIG_BASE:layout.W_TRIG_BASE + 9]))
    biped.cached_sincos(0.3, work, 0)
    assert work[layout.W_TRIG] == math.sin(0.3)  # NaN is never within reach: computed


def test_the_cached_right_hand_side_is_the_plants_solution_to_round_off(kernels, gaits):
    """q'' along a path of states (the cache serving each from its neighbours' angles) against
    ``closed_loop``'s (the tracking law on D's last row and H from the generated ``plant_terms``,
    their sines and cosines from the libm), state by state."""
    biped, layout = kernels
    from arcstudy.sim.hybrid import Simulator, cycle_start_state

    g = gaits(0.5)
    sim = Simulator(g.biped, g.path, engine="fast", sample_rate=0.0)
    p, coeffs, kp, kd, settings = sim.integrator.arguments
    q0, dq0 = cycle_start_state(g.biped, g.path, 1.1 * g.map.xi_c)
    x = np.concatenate([q0, dq0])
    work, f, ref = biped.new_work(), np.empty(10), np.empty(10)
    served = 0
    for k in range(200):
        xs = x + k * 1e-3 * np.concatenate([dq0, np.zeros(5)])  # th3 and the legs move by ~1 mrad a state
        bases = work[layout.W_TRIG_BASE:layout.W_TRIG_BASE + 9:3].copy()
        biped.accelerations(xs, p, coeffs, kp, kd, False, work, f)
        served += np.array_equal(bases, work[layout.W_TRIG_BASE:layout.W_TRIG_BASE + 9:3])
        biped.closed_loop(xs, p, coeffs, kp, kd, False, biped.new_work(), ref)
        np.testing.assert_allclose(f, ref, rtol=1e-11, atol=1e-11 * np.abs(ref).max())
    assert served > 150  # the cache served most states


def test_each_trig_flavour_is_its_function_given_the_sines_and_cosines():
    """The generated ``<name>_trig_at`` (``derivation.EMIT_TRIG``) fed the libm's sines and
    cosines of ``TRIG_ANGLES`` gives ``<name>_at``'s outputs (the same expressions; a product's
    factors may be taken in another order, so to round-off)."""
    from arcstudy.model import derivation
    from arcstudy.model.codegen import load_generated
    from arcstudy.model.params import RobotParams

    model, _ = load_generated()
    assert model.TRIG_ANGLES == derivation.TRIG_ANGLES == ("th3", "th1 - th3", "-th1 + th2 + th3")
    rng = np.random.default_rng(5)
    for robot in (RobotParams(radius=0.0), RobotParams(radius=0.7)):
        p = tuple(robot.vector())
        for _ in range(20):
            x = np.concatenate([rng.uniform(0.6, 1.0, 2), np.pi + rng.uniform(-0.7, 0.7, 2),
                                rng.uniform(-0.6, 0.6, 1), rng.normal(0.0, 1.5, 5)])
            th1, th2, th3 = x[2:5]
            angles = [th3, th1 - th3, -th1 + th2 + th3]
            trig = np.array([f(a) for a in angles for f in (math.sin, math.cos)])
            for name in derivation.EMIT_TRIG:
                size = int(np.prod(model.SHAPES[name]))
                want, got = np.empty(size), np.empty(size)
                getattr(model, name + "_at")(x, p, want, 0)
                getattr(model, name + "_trig_at")(x, p, got, 0, trig, 0)
                np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13 * np.abs(want).max(), err_msg=name)
