"""Stand-in studies for the sweep tests: cheap, deterministic functions of the point.

Controlled through the environment so that they behave the same in loky workers and in a
``python -m arcstudy.cli`` subprocess (registered there by ``ARCSTUDY_EXTRA_STUDIES``):
``ARCSTUDY_FAKE_LOG`` (append one line per call), ``ARCSTUDY_FAKE_SLEEP`` (seconds per call),
``ARCSTUDY_FAKE_INTERRUPT`` (raise KeyboardInterrupt at this radius, as Ctrl-C would; with
``ARCSTUDY_FAKE_INTERRUPT_IN_KERNEL`` set, as the SystemError a Ctrl-C inside a numba kernel becomes),
``ARCSTUDY_FAKE_HANG`` (the point of this radius runs for a minute, as a point that never converges).
"""

from __future__ import annotations

import math
import os
import time

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from arcstudy.declare import table_of
from arcstudy.studies.stability.tables import STABILITY
from arcstudy.studies.spec import StudySpec

#: The point of this radius raises (a failed point must become an error row).
FAIL_RADIUS = 0.3
#: The point of this radius reports a named physics failure, as the stability study can.
INADMISSIBLE_RADIUS = 0.9
#: Recorded as the study's solver settings in the provenance.
SOLVER_SETTINGS = {"nodes": 7}


class FakeOptions(BaseModel):
    """Options of the fake study (its ``fake:`` config section)."""

    model_config = ConfigDict(extra="forbid")
    scale: float = Field(1.0, gt=0, description="scale of the value [-]")


def _log(robot, gait) -> None:
    path = os.environ.get("ARCSTUDY_FAKE_LOG")
    if path:
        with open(path, "a", encoding="utf-8") as handle:
            handle.write(f"{robot.radius!r} {gait.step_angle!r}\n")
    hang = os.environ.get("ARCSTUDY_FAKE_HANG")
    if hang and math.isclose(robot.radius, float(hang)):
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline:  # busy, in Python, as an iteration that never converges
            sum(range(1000))


def fake_point(robot, gait, options=None) -> dict:
    """A deterministic row; raises at FAIL_RADIUS, status impact_inadmissible at INADMISSIBLE_RADIUS."""
    _log(robot, gait)
    delay = float(os.environ.get("ARCSTUDY_FAKE_SLEEP") or 0)
    if delay:
        time.sleep(delay)
    trap = os.environ.get("ARCSTUDY_FAKE_INTERRUPT")
    if trap and math.isclose(robot.radius, float(trap)):
        if os.environ.get("ARCSTUDY_FAKE_INTERRUPT_IN_KERNEL"):
            # what a SIGINT during a numba kernel looks like when the kernel returns
            try:
                raise KeyboardInterrupt
            except KeyboardInterrupt:
                # the KeyboardInterrupt must stay the __context__, as numba leaves it
                raise SystemError("CPUDispatcher(<function run_steps>) returned a result with an exception set")  # noqa: B904
        raise KeyboardInterrupt
    if math.isclose(robot.radius, FAIL_RADIUS):
        raise ValueError(f"no gait at radius {robot.radius}")
    scale = options.scale if options is not None else 1.0
    value = scale * math.sin(3.0 * robot.radius + 1.0) * gait.step_angle * robot.torso_mass
    return {"fake": [{
        "radius": robot.radius,
        "step_angle": gait.step_angle,
        "value": np.float64(value),          # numpy scalars must be stored as plain numbers
        "steps": np.int64(round(10 * robot.radius)),
        "case": "stable" if value > 0 else "unstable",
        "status": "impact_inadmissible" if math.isclose(robot.radius, INADMISSIBLE_RADIUS) else "ok",
    }]}


def clean_point(robot, gait, options=None) -> dict:
    """Never fails."""
    _log(robot, gait)
    return {"clean": [{"value": robot.radius * gait.step_angle + robot.leg_length, "status": "ok"}]}


FAKE = table_of("fake", "a deterministic stand-in row",
                ("radius", "float64", "m", "foot radius"), ("step_angle", "float64", "rad", "step angle"),
                ("value", "float64", "-", "a smooth function of the point"),
                ("steps", "int64", "-", "an integer column"), ("case", "string", "-", "stable | unstable"))
CLEAN = table_of("clean", "a row that never fails", ("value", "float64", "m", "radius x step angle + leg length"))


#: Above this radius the "typo" study hits its injected bug.
TYPO_RADIUS = 0.5


def typo_point(robot, gait, options=None) -> dict:
    """The real stability study with a bug injected above TYPO_RADIUS (a float plus a str)."""
    from arcstudy.studies.stability import point as stability

    result = stability.run_point(robot, gait)
    row = result["stability"][0]
    if robot.radius > TYPO_RADIUS:
        row["xi_c"] = float(row["xi_c"]) + " (kg m^2/s)^2"  # TypeError: the kind of bug a refactor leaves
    return result


FAKE_STUDIES = {
    "fake": StudySpec(
        name="fake", table="fake", run=fake_point, options_section="fake", options_model=FakeOptions,
        solver_module="_fake_study", description="test stand-in", tables=(FAKE,),
    ),
    "fake_clean": StudySpec(name="fake_clean", table="clean", run=clean_point, description="test stand-in",
                            tables=(CLEAN,)),
    "typo": StudySpec(name="typo", table="stability", run=typo_point, description="test: an injected bug",
                      tables=(STABILITY,)),
}


# --- columns and batches (issue 13) ---------------------------------------------------------------

SERIES = table_of("series", "a time series of one point, many rows",
                  ("t", "float64", "s", "time"), ("y", "float64", "m", "a smooth signal"),
                  ("k", "int64", "-", "sample index"), ("phase", "string", "-", "rise | fall"),
                  ("up", "bool", "-", "whether y grows"))


def _series(robot, gait):
    t = np.linspace(0.0, 1.0, 40)
    y = np.sin(7.0 * t * (1.0 + robot.radius)) * gait.step_angle
    y[5] = np.nan  # a missing sample: null, in rows and in columns alike
    up = np.gradient(np.nan_to_num(y)) > 0
    return t, y, up


def rows_point(robot, gait, options=None) -> dict:
    """The fake row and a 40-row series, as lists of row dicts."""
    t, y, up = _series(robot, gait)
    series = [{"t": float(t[i]), "y": float(y[i]), "k": i,
               "phase": "rise" if up[i] else "fall", "up": bool(up[i]), "status": "ok"} for i in range(t.size)]
    return {"fake": fake_point(robot, gait, options)["fake"], "series": series}


def columns_point(robot, gait, options=None) -> dict:
    """``rows_point``'s tables, as columns (a mapping of arrays, and an Arrow table)."""
    import pyarrow as pa

    row = fake_point(robot, gait, options)["fake"][0]
    t, y, up = _series(robot, gait)
    series = {"t": t, "y": y, "k": np.arange(t.size),
              "phase": np.where(up, "rise", "fall"), "up": up, "status": "ok"}
    return {"fake": pa.table({key: [value] for key, value in row.items()}), "series": series}


class BatchOptions(BaseModel):
    """Options of the batched fake study."""

    model_config = ConfigDict(extra="forbid")
    batched: bool = Field(True, description="use run_batch [-]")


def batch_point(robot, gait, options=None) -> dict:
    return fake_point(robot, gait)


def fake_batch(pairs, options=None) -> dict:
    """``fake_point`` for many points in one call; raises when one of them does (as a vectorised
    evaluation would), so that the runner falls back to the points one by one."""
    path = os.environ.get("ARCSTUDY_FAKE_LOG")
    if path:
        with open(path, "a", encoding="utf-8") as handle:
            handle.write(f"batch {len(pairs)}\n")
    rows = [fake_point(robot, gait)["fake"][0] for robot, gait in pairs]
    columns = {key: [row[key] for row in rows] for key in rows[0]}
    return {"fake": {**columns, "value": np.array(columns["value"], float), "batch_index": np.arange(len(rows))}}


FAKE_STUDIES.update({
    "fake_rows": StudySpec(name="fake_rows", table="fake", run=rows_point, description="test: rows",
                           tables=(FAKE, SERIES)),
    "fake_columns": StudySpec(name="fake_columns", table="fake", run=columns_point, description="test: columns",
                              tables=(FAKE, SERIES)),
    "fake_batched": StudySpec(name="fake_batched", table="fake", run=batch_point, options_section="fake_batched",
                              options_model=BatchOptions, description="test: batched", tables=(FAKE,),
                              run_batch=fake_batch),
})
