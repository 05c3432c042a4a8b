"""The compiled engine (``sim.fast``) against the reference simulator, the analytic map and the
Floquet multipliers; each named failure. No timing assertions (speed is measured by ``arcstudy.bench``).

The first test of a fresh cache directory compiles the kernels (about 20 s); numba's on-disk cache
serves every later process.
"""

from pathlib import Path

import numpy as np
import pytest

from arcstudy.sim.hybrid import TRAJECTORY_COLUMNS, Simulator, cycle_start_state, simulator_class

FastSimulator = simulator_class("fast")
#: The perturbed start of tests/test_simulation.py: off the path in all four outputs.
H_ERROR = [0.0, 2e-3, -1e-3, -2e-3]
DH_ERROR = [0.0, 0.02, 0.0, 0.0]


def perturbed_start(g):
    return cycle_start_state(g.biped, g.path, 1.1 * g.map.xi_c, h_error=H_ERROR, dh_error=DH_ERROR)


@pytest.mark.parametrize("radius", [0.0, 0.5, 0.8])
@pytest.mark.slow
def test_fast_simulator_agrees_with_the_reference_step_by_step(gaits, radius):
    """Both integrate to rtol = atol = 1e-10; measured agreement ~1e-12 in xi and in durations."""
    g = gaits(radius)
    q0, dq0 = perturbed_start(g)
    fast = FastSimulator(g.biped, g.path, sample_rate=0.0).run(q0, dq0, 5, record=False)
    ref = Simulator(g.biped, g.path, engine="reference", sample_rate=0.0).run(q0, dq0, 5, record=False)
    assert fast.status == ref.status == "ok", (fast.reason, ref.reason)
    assert [s.status for s in fast.steps] == [s.status for s in ref.steps]
    assert [s.impact_case for s in fast.steps] == [s.impact_case for s in ref.steps]
    np.testing.assert_allclose([s.xi_pre for s in fast.steps], [s.xi_pre for s in ref.steps], rtol=1e-8)
    np.testing.assert_allclose([s.duration for s in fast.steps], [s.duration for s in ref.steps], rtol=1e-8)
    np.testing.assert_allclose([s.x_origin for s in fast.steps], [s.x_origin for s in ref.steps],
                               rtol=1e-8, atol=1e-10)
    # statistics on the same instants, from different interpolants (quintic Hermite vs DOP853's)
    np.testing.assert_allclose([s.min_normal_force for s in fast.steps],
                               [s.min_normal_force for s in ref.steps], rtol=1e-7)
    np.testing.assert_allclose([s.max_friction_ratio for s in fast.steps],
                               [s.max_friction_ratio for s in ref.steps], rtol=1e-6)
    assert fast.steps[0].tracking_error == pytest.approx(ref.steps[0].tracking_error, rel=1e-6)
    assert max(s.tracking_error for s in fast.steps[1:]) < 1e-10


def test_fast_trajectory_matches_the_reference_sample_by_sample(gaits):
    """One recorded step from a perturbed start: same columns, same instants, same values."""
    g = gaits(0.5)
    q0, dq0 = perturbed_start(g)
    fast = FastSimulator(g.biped, g.path, sample_rate=100.0).run(q0, dq0, 1)
    ref = Simulator(g.biped, g.path, engine="reference", sample_rate=100.0).run(q0, dq0, 1)
    assert list(fast.trajectory) == list(TRAJECTORY_COLUMNS) == list(ref.trajectory)
    assert len(fast.trajectory["t"]) == len(ref.trajectory["t"]) > 50
    for column in TRAJECTORY_COLUMNS:
        # torques and reactions are ~100 N; errors and heights ~1e-3 m: atol covers both
        np.testing.assert_allclose(fast.trajectory[column], ref.trajectory[column], rtol=1e-7,
                                   atol=1e-7, err_msg=column)


@pytest.mark.parametrize("radius", [0.0, 0.5, 0.8])
@pytest.mark.parametrize("perturbed", [False, True])
def test_fast_simulation_follows_the_analytic_map(gaits, radius, perturbed):
    """20 steps from xi 10 % above the cycle: xi_{k+1} = delta2 xi_k + V to 1e-6 (measured ~1e-12).

    Off the path, the first step is not on the zero dynamics; its impact lands on the path (the
    tracking error has decayed to round-off), so from the second step on the map holds.
    """
    g = gaits(radius)
    if perturbed:
        q0, dq0 = perturbed_start(g)
    else:
        q0, dq0 = cycle_start_state(g.biped, g.path, 1.1 * g.map.xi_c)
    res = FastSimulator(g.biped, g.path, sample_rate=0.0).run(q0, dq0, 20, record=False)
    assert res.status == "ok", res.reason
    xi = np.array([r.xi_pre for r in res.steps])
    np.testing.assert_allclose(xi[1:], g.map.step(xi[:-1]), rtol=1e-6)
    if not perturbed:
        assert xi[0] == pytest.approx(g.map.zd.xi(g.path.th3_f, res.steps[0].xi_start), rel=1e-6)
    deviation = np.abs(xi - g.map.xi_c)
    assert deviation[-1] == pytest.approx(deviation[1] * g.map.delta2 ** 18, rel=1e-3)


def test_torque_free_fast_simulator_conserves_energy(gaits):
    """No torques, no impacts: the compiled integration (and its interpolant) keep T + V constant."""
    g = gaits(0.5)
    sim = FastSimulator(g.biped, g.path, sample_rate=0.0, torque_free=True, rtol=1e-11, atol=1e-11)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    outcome, _, x_end, pieces = sim.step(np.concatenate([q0, dq0]))
    piece = pieces[-1]
    assert piece.t[-1] > 0.05
    np.testing.assert_array_equal(piece.y[:, -1], x_end)
    xs = piece.sol(np.linspace(piece.t[0], piece.t[-1], 200))
    energies = np.array([sum(g.biped.energy(x[:5], x[5:])) for x in xs.T])
    assert np.max(np.abs(energies - energies[0])) < 1e-7
    np.testing.assert_allclose(piece.sol(piece.t[-1]), x_end, rtol=0, atol=1e-14)




def test_fast_rhs_is_the_reference_closed_loop(gaits):
    """The compiled closed loop = TrackingController + plant solve, at an off-path state."""
    g = gaits(0.5)
    q0, dq0 = perturbed_start(g)
    fast = FastSimulator(g.biped, g.path, sample_rate=0.0)
    ref = Simulator(g.biped, g.path, engine="reference", sample_rate=0.0)
    for a, b in zip(fast.closed_loop(q0, dq0), ref.closed_loop(q0, dq0)):
        np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-9)
    x = np.concatenate([q0, dq0])
    np.testing.assert_allclose(fast.rhs(0.0, x), ref.rhs(0.0, x), rtol=1e-11, atol=1e-9)


def test_compiled_kernels_are_cached_in_the_directory_of_their_key(gaits):
    """numba's cache index files, one per kernel and generated model function, sit in the cache
    directory keyed by the kernels' sources (``sim.compile.numba_cache_dir``), not beside the sources."""
    from arcstudy.model.codegen import cache_dir
    from arcstudy.sim.compile import numba_cache_dir

    g = gaits(0.5)
    sim = FastSimulator(g.biped, g.path, sample_rate=0.0)
    sim.run(*cycle_start_state(g.biped, g.path, g.map.xi_c), 1, record=False)
    directory = Path(sim.integrator.kernel_info["path"])
    assert directory == numba_cache_dir() and directory.parent == cache_dir()
    index = {p.name.split("-")[0] for p in directory.glob("*/*.nbi")}
    assert {"step.integrate_step", "run.sample_step", "biped.closed_loop", "biped.mass_matrix_at",
            "biped.plant_terms_at", "biped.event_terms_at", "run.run_steps"} <= index
