"""The passive study's table (no physics imported)."""

from __future__ import annotations

from ...declare import Column, Table
from ..quantities import quantity

PASSIVE = Table("passive", "One passive walker (radius, slope, masses): its period-one gait and its modes", (
    quantity("radius"),
    Column("radius_ratio", "float64", "-", "R / l"),
    Column("slope", "float64", "rad", "slope angle gamma"),
    Column("gait_found", "bool", "-", "whether the gait branch from R = 0 reaches this point"),
    quantity("step_length", "distance between successive contact points along the slope"),
    Column("step_period", "float64", "s", "duration of a step"),
    quantity("speed", "step_length / step_period"),
    Column("eig1_abs", "float64", "-", "largest modulus of the eigenvalues of the linearised map"),
    Column("eig2_abs", "float64", "-", "second modulus"),
    Column("eig3_abs", "float64", "-", "smallest modulus"),
    Column("speed_mode", "float64", "-", "modulus of the eigenvalue whose eigenvector best aligns with d x*/d slope"),
    Column("speed_mode_alignment", "float64", "-", "|cos| between that eigenvector and d x*/d slope (rates times sqrt(l/g))"),
    Column("totter_mode", "float64", "-", "largest modulus of the two other eigenvalues"),
    Column("spectral_radius", "float64", "-", "largest modulus"),
    Column("stable", "bool", "-", "spectral radius below 1"),
    Column("basin_low", "float64", "-", "lowest scale s of the gait's stance rate that walks basin_steps steps and ends closer"),
    Column("basin_high", "float64", "-", "highest such scale s (capped at 3)"),
))

TABLES: tuple[Table, ...] = (PASSIVE,)
