"""Study kinds: each module expands nothing itself; it runs one point of a sweep and returns one row.

The sweep layer (``arcstudy.sweep``) owns configs, expansion into points, parallel running, resume
and storage; a study only maps ``(RobotParams, GaitParams, options) -> row``.
"""
