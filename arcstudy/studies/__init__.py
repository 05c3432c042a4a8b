"""Study kinds: one package per kind (``studies/<kind>/``), each exporting one ``SPEC``.

A study's package holds its options model (``options.py``, the config section ``<kind>:``), its
table declarations (``tables.py``), its point function (``point.py``: ``run_point(robot, gait,
options) -> {table: rows}``, and ``run_batch`` where it has one) and, in ``__init__.py``, the
``StudySpec`` (``studies.spec``) that names them with the kernels its simulations need and its
derived tables. What several studies share sits beside the packages: ``common`` (preparing a
point's gait and cycle), ``control`` (step-to-step control), ``limits``, ``options`` (shared option
pieces), ``tables`` and ``quantities`` (shared columns). The sweep layer (``arcstudy.sweep``) owns
configs, expansion into points, parallel running, resume and storage, and lists the packages in
``arcstudy.sweep.registry``.
"""
