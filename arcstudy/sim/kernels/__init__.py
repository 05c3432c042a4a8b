"""The compiled engine: the biped's closed loop, a DOP853 integrator with events and dense output,
the Coulomb impact and the step loop, as numba kernels in ordinary modules.

* ``layout``: offsets into the kernels' vectors, the codes they return and the constants they take
  from ``model.biped`` and ``sim.outcomes`` (numba-free);
* ``jit``: the ``kernel`` decorator (nopython, cached in a directory keyed by every source the
  machine code depends on, ``sim.compile.numba_cache_dir``);
* ``model``: the generated model functions (``arcstudy.model.generated.biped``), compiled;
* ``biped``: the closed loop under the tracking law, the ground reaction and the event functions;
* ``dop853``: the DOP853 integrator written against a right-hand side and event functions passed
  in (``integrator(rhs, event, ...)``): step, error norm, step-size control, initial step, dense
  output, event location on the interpolant and refinement by redoing the step;
* ``step``: one single-support phase of the biped (``integrate_step``): that integrator on the
  closed loop, with the guard, the touchdown and the contact inequalities between steps;
* ``impact``: the impact map with Coulomb friction at both feet;
* ``run``: many steps in one call (``run_steps``) and the per-step statistics;
* ``probe``: the closed loop at one state for Python callers, and the benchmark's repeated call.

Importing this package compiles nothing and does not import numba; ``sim.compile.load_kernels``
imports the modules and compiles (or loads from the cache) the entry points a study needs.
"""
