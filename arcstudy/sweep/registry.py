"""The kinds of study a config can name: the study packages, plus any a plug-in registers.

A study kind is a package ``arcstudy/studies/<kind>/`` whose ``__init__`` exports one
``arcstudy.studies.spec.StudySpec`` as ``SPEC``: its options model (the ``<kind>:`` section), its
tables, its point function (``LazyStudy``: imported in the process that runs a point, so
``arcstudy --help`` and ``validate`` never import the physics) and batch function, the compiled
kernels it needs, its derived tables. Its point function maps one point of a sweep to rows of
those tables; every row has ``status`` (``"ok"`` or a named physical outcome). A table with many
rows may come as columns instead (a mapping of equal-length arrays, a single value standing for
every row, or a pyarrow Table / RecordBatch): the runner checks them column-wise against the
declaration and writes them without a dict per row. The sweep layer owns everything else
(configs, expansion, parallel running, resume, storage).

Adding a study kind is its package and one line in ``STUDY_PACKAGES``.

Tests and plug-ins can register more studies without editing this file: the environment variable
``ARCSTUDY_EXTRA_STUDIES`` holds comma-separated references: a study package or module (its
``SPEC``, as a built-in study's), or ``module:attr`` naming a ``StudySpec`` or a mapping
``name -> StudySpec``. It is read again whenever it changes, so a worker
process that inherits the variable sees the same studies as its parent.
"""

from __future__ import annotations

import importlib
import os

from arcstudy.studies.spec import LazyBatch, LazyStudy, RunPoint, StudySpec

__all__ = ["EXTRA_STUDIES_ENV", "STUDIES", "STUDY_PACKAGES", "LazyBatch", "LazyStudy", "RunPoint", "StudySpec",
           "available_studies", "get_study"]

EXTRA_STUDIES_ENV = "ARCSTUDY_EXTRA_STUDIES"

#: The built-in study kinds, in the order ``arcstudy schema`` lists them: packages of
#: ``arcstudy.studies``, each exporting ``SPEC``.
STUDY_PACKAGES = (
    "stability",
    "calibration",
    "profile",
    "energy",
    "com",
    "basin",
    "simulation",
    "floquet",
    "passive",
    "optimize",
    "step_height",
    "terrain",
    "soft_contact",
)


def _spec_of(package: str) -> StudySpec:
    spec = importlib.import_module(f"arcstudy.studies.{package}").SPEC
    if not isinstance(spec, StudySpec):
        raise TypeError(f"arcstudy.studies.{package}.SPEC is {type(spec).__name__}, not StudySpec")
    return spec


STUDIES: dict[str, StudySpec] = {spec.name: spec for spec in map(_spec_of, STUDY_PACKAGES)}

_extra_cache: tuple[str, dict[str, StudySpec]] = ("", {})


def _extra_studies() -> dict[str, StudySpec]:
    """Studies named by ``ARCSTUDY_EXTRA_STUDIES`` (cached per value of the variable)."""
    global _extra_cache
    value = os.environ.get(EXTRA_STUDIES_ENV, "").strip()
    if value == _extra_cache[0]:
        return _extra_cache[1]
    found: dict[str, StudySpec] = {}
    for reference in filter(None, (part.strip() for part in value.split(","))):
        module_name, colon, attr = reference.partition(":")
        if colon and not attr:
            raise ValueError(f"{EXTRA_STUDIES_ENV}: {reference!r} is not of the form module or module:attr")
        target = getattr(importlib.import_module(module_name), attr or "SPEC")
        specs = [target] if isinstance(target, StudySpec) else list(dict(target).values())
        for spec in specs:
            if not isinstance(spec, StudySpec):
                raise TypeError(f"{EXTRA_STUDIES_ENV}: {reference!r} holds {type(spec).__name__}, not StudySpec")
            found[spec.name] = spec
    _extra_cache = (value, found)
    return found


def available_studies() -> dict[str, StudySpec]:
    """All registered studies: the built-in ones, then those from ``ARCSTUDY_EXTRA_STUDIES``."""
    return {**STUDIES, **_extra_studies()}


def get_study(name: str) -> StudySpec:
    """The study called ``name``; ``KeyError`` naming the known ones if there is none."""
    studies = available_studies()
    try:
        return studies[name]
    except KeyError:
        raise KeyError(f"unknown study {name!r}; expected one of: {', '.join(sorted(studies))}") from None
