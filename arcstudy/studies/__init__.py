"""Study kinds: each module runs one point of a sweep and returns ``{table: [row, ...]}``.

The sweep layer (``arcstudy.sweep``) owns configs, expansion into points, parallel running, resume
and storage; a study only maps ``(RobotParams, GaitParams, options) -> {table: [row, ...]}``, whose
tables are declared, physics-free, in ``arcstudy.studies.tables``.
"""
