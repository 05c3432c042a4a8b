"""The generic DOP853 kernels (``sim.kernels.dop853``) on textbook problems with exact solutions,
run through the compiled integrator the biped's single-support phase uses (``integrator``):
event times, the state at an event, and the dense output.

The problems' kernels use the engine's ``kernel`` decorator, so they cache in the directory keyed
by the engine's sources (a change of ``dop853`` recompiles them), and the entry points Python calls
are module-level kernels over ``integrator``'s closures (whose own cache entries are per process).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from arcstudy.sim.compile import dop853_arrays
from arcstudy.sim.kernels.dop853 import STEP_BOUND, STEP_EVENT, integrator
from arcstudy.sim.kernels.jit import kernel

OMEGA = 2.0      # [rad/s]
GRAVITY = 9.81   # [m/s^2]


@kernel
def oscillator(t, y, args, f):
    """x'' = -omega^2 x, y = [x, x']; args = (omega^2,)."""
    f[0] = y[1]
    f[1] = -args[0] * y[0]


@kernel
def ball(t, y, args, f):
    """A ball in flight, y = [height, vertical velocity]; args = (g,)."""
    f[0] = y[1]
    f[1] = -args[0]


@kernel
def height_crossings(k, phase, t, y, f, args, g):
    """Event 0: y[0] (downward crossings, phase 0), event 1: y[0] (upward, phase 1); the event of
    the other phase is held at +1 (off)."""
    g[0] = y[0] if phase == 0 else 1.0
    g[1] = y[0] if phase == 1 else 1.0
    return g[k]


@kernel
def no_derivative(k):
    return False


DIRECTIONS = np.array([-1.0, 1.0])

_OSCILLATOR = integrator(oscillator, height_crossings, no_derivative, 2)
_oscillator_integrate = _OSCILLATOR.integrate
_oscillator_dense_coefficients = _OSCILLATOR.dense_coefficients
_oscillator_dense_value = _OSCILLATOR.dense_value
_oscillator_dense_rolling = _OSCILLATOR.dense_rolling
_ball_integrate = integrator(ball, height_crossings, no_derivative, 2).integrate


@kernel
def solve_oscillator(y0, t0, t_bound, phase, directions, rtol, atol, A, B, C, E3, E5, args):
    return _oscillator_integrate(y0, t0, t_bound, phase, directions, rtol, atol, A, B, C, E3, E5, args)


@kernel
def solve_ball(y0, t0, t_bound, phase, directions, rtol, atol, A, B, C, E3, E5, args):
    return _ball_integrate(y0, t0, t_bound, phase, directions, rtol, atol, A, B, C, E3, E5, args)


@kernel
def oscillator_dense(node_t, node_y, node_f, n, ts, out):
    """The dense output of the nodes at the sorted times ts into out (len(ts), 2)."""
    z = np.empty(12)
    coef = np.empty((12, 2))
    seg = 0
    for j in range(ts.shape[0]):
        while seg < n - 2 and node_t[seg + 1] < ts[j]:
            seg += 1
        terms = _oscillator_dense_coefficients(node_t, node_y, node_f, n, seg, z, coef)
        _oscillator_dense_value(z, coef, terms, ts[j], out[j])


@kernel
def rolling_against_direct(node_t, node_y, node_f, n, segments, direct_y):
    """For each segment of ``segments`` in turn (a forward walk), the Newton coefficients of the
    rolling table (``dense_rolling``, on the nodes ``node_y``) and of the window computed afresh
    (``dense_coefficients``, on ``direct_y``): the number of segments whose terms, nodes or
    coefficients differ in any bit."""
    z, coef = np.empty(12), np.empty((12, 2))
    z_ref, coef_ref = np.empty(12), np.empty((12, 2))
    table = np.empty((12, 12, 2))
    first = -1
    differ = 0
    for seg in segments:
        terms, first = _oscillator_dense_rolling(node_t, node_y, node_f, n, seg, z, coef, table, first)
        terms_ref = _oscillator_dense_coefficients(node_t, direct_y, node_f, n, seg, z_ref, coef_ref)
        same = terms == terms_ref
        for r in range(terms_ref):
            same = same and z[r] == z_ref[r] and coef[r, 0] == coef_ref[r, 0] and coef[r, 1] == coef_ref[r, 1]
        differ += 0 if same else 1
    return differ


@pytest.fixture(scope="module")
def tableau():
    return dop853_arrays()


def test_an_oscillator_crosses_zero_at_multiples_of_pi_over_omega(tableau):
    """x = sin(omega t): the zero crossings, alternately downward and upward, at k pi / omega, each
    found as a genuine step of the integrator (x at the event ~0, x' = +-omega: energy kept)."""
    y, t, phase = np.array([0.0, OMEGA]), 0.0, 0
    times = []
    for k in range(1, 9):
        status, event, n, node_t, node_y, _, nfev = solve_oscillator(
            y, t, 100.0, phase, DIRECTIONS, 1e-10, 1e-12, *tableau, (OMEGA ** 2,))
        assert status == STEP_EVENT and event == phase and nfev > 0
        t, y = node_t[n - 1], node_y[n - 1].copy()
        times.append(t)
        assert abs(y[0]) <= 1e-11
        assert y[1] == pytest.approx(OMEGA * (-1.0) ** k, rel=1e-9)
        phase = 1 - phase
    np.testing.assert_allclose(times, np.arange(1, 9) * math.pi / OMEGA, rtol=0.0, atol=1e-9)


def test_the_dense_output_follows_the_exact_solution(tableau):
    """Between its accepted steps the degree-11 Hermite interpolant of the nodes is the exact
    solution sin(omega t), omega cos(omega t) to the integration's tolerance, and at the nodes the
    nodes themselves."""
    t_bound = 0.99 * math.pi / OMEGA  # before the first event
    status, event, n, node_t, node_y, node_f, _ = solve_oscillator(
        np.array([0.0, OMEGA]), 0.0, t_bound, 0, DIRECTIONS, 1e-10, 1e-12, *tableau, (OMEGA ** 2,))
    assert status == STEP_BOUND and event == -1 and n >= 8 and node_t[n - 1] == t_bound
    ts = np.linspace(0.0, t_bound, 401)
    out = np.empty((ts.size, 2))
    oscillator_dense(node_t, node_y, node_f, n, ts, out)
    np.testing.assert_allclose(out[:, 0], np.sin(OMEGA * ts), rtol=0.0, atol=1e-8)
    np.testing.assert_allclose(out[:, 1], OMEGA * np.cos(OMEGA * ts), rtol=0.0, atol=OMEGA * 1e-8)
    at_nodes = np.empty((n, 2))
    oscillator_dense(node_t, node_y, node_f, n, node_t[:n].copy(), at_nodes)
    np.testing.assert_allclose(at_nodes, node_y[:n], rtol=1e-13, atol=1e-15)


def test_a_bouncing_ball_lands_when_its_flights_say(tableau):
    """Dropped from 1 m with a restitution of 0.8: the first impact at t1 = sqrt(2 h / g), each
    flight after it 2 e^k t1 long; the impact speed falls by e each bounce."""
    restitution, h0 = 0.8, 1.0
    t1 = math.sqrt(2.0 * h0 / GRAVITY)
    expected = t1 + 2.0 * t1 * np.cumsum([0.0] + [restitution ** k for k in range(1, 6)])
    y, t = np.array([h0, 0.0]), 0.0
    times, speeds = [], []
    for _ in expected:
        status, event, n, node_t, node_y, _, _ = solve_ball(y, t, 100.0, 0, DIRECTIONS, 1e-10, 1e-12, *tableau,
                                                            (GRAVITY,))
        assert status == STEP_EVENT and event == 0
        t, y = node_t[n - 1], node_y[n - 1].copy()
        times.append(t)
        speeds.append(-y[1])
        y[1] = -restitution * y[1]  # the impact: the velocity reversed, scaled by e
    np.testing.assert_allclose(times, expected, rtol=0.0, atol=1e-10)
    np.testing.assert_allclose(speeds, GRAVITY * t1 * restitution ** np.arange(len(expected)), rtol=1e-10)


@pytest.mark.parametrize("walk", ["every segment", "strides of 1 to 7", "repeats"])
def test_the_rolling_divided_differences_are_the_windows_own_bitwise(tableau, walk):
    """The samplers walk the segments forward and keep the divided differences between windows
    (``dense_rolling``): a window moved by k nodes computes only its new rows. Every coefficient
    must be the one the window's own triangle gives (``dense_coefficients``), bit for bit, whether
    the walk moves one node at a time, jumps past a whole window, or stays."""
    t_bound = 0.99 * math.pi / OMEGA  # a tight tolerance for ~30 nodes: windows that move many times
    _, _, n, node_t, node_y, node_f, _ = solve_oscillator(
        np.array([0.0, OMEGA]), 0.0, t_bound, 0, DIRECTIONS, 1e-13, 1e-15, *tableau, (OMEGA ** 2,))
    assert n >= 20
    if walk == "every segment":
        segments = np.arange(n - 1)
    elif walk == "strides of 1 to 7":
        segments = np.cumsum(np.resize(np.arange(1, 8), n))
        segments = segments[segments < n - 1]
    else:
        segments = np.repeat(np.arange(0, n - 1, 3), 2)
    segments = segments.astype(np.int64)
    assert rolling_against_direct(node_t, node_y, node_f, n, segments, node_y) == 0
    # the comparison sees a change in the last bit of one node's value
    nudged = node_y.copy()
    nudged[n // 2, 0] = np.nextafter(nudged[n // 2, 0], np.inf)
    assert rolling_against_direct(node_t, node_y, node_f, n, segments, nudged) > 0
