"""The report's figures, one module per study kind, each holding its kind's ``FigureSet``.

Registration is this list: a module's figures reach the report only through ``FIGURE_SETS``
below (importing a module registers nothing anywhere else). A new study kind's figures are a
module ``report/figures/<kind>.py`` with ``FIGURES = FigureSet("<kind>")`` and one line here.

A plugin study (``ARCSTUDY_EXTRA_STUDIES=package`` or ``module:attr``) gets figures by defining
``FIGURES``, a ``FigureSet`` of its kind, in that module or, for a study package, in its
``figures`` module (imported by the report only, so a sweep never imports matplotlib for it).
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import itertools
from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from ...sweep.registry import EXTRA_STUDIES_ENV
from ..manifest import ManifestConfigError, sweep_of
from ..registry import FigureSet, FigureSpec, select
from . import (
    basin,
    calibration,
    com,
    energy,
    feedback,
    floquet,
    optimize,
    passive,
    profile,
    robot,
    simulation,
    soft_contact,
    stability,
    step_height,
    terrain,
)
from .common import line_label

#: Every figure set of the package, by study kind (the order is the page's within a section).
FIGURE_SETS: tuple[FigureSet, ...] = (
    calibration.FIGURES,    # Table 2
    simulation.FIGURES,     # Figs 3, 4, 11
    com.FIGURES,            # Figs 5, 6
    profile.FIGURES,        # Fig. 7
    stability.FIGURES,      # Figs 8, 9, and any stability sweep
    basin.FIGURES,          # Fig. 10
    energy.FIGURES,         # Fig. 12
    robot.FIGURES,          # Table 1, any study
    floquet.FIGURES,
    soft_contact.FIGURES,
    optimize.FIGURES,
    step_height.FIGURES,
    terrain.FIGURES,
    feedback.FIGURES,       # the terrain study with a control: section
    passive.FIGURES,
)


def plugin_figure_sets() -> tuple[FigureSet, ...]:
    """The ``FIGURES`` of the plug-in studies named by ``ARCSTUDY_EXTRA_STUDIES``: the module's own,
    else its package's ``figures`` module's (those that define one)."""
    found = []
    for reference in filter(None, (part.strip() for part in os.environ.get(EXTRA_STUDIES_ENV, "").split(","))):
        name = reference.partition(":")[0]
        module = importlib.import_module(name)
        figures = getattr(module, "FIGURES", None)
        if figures is None and hasattr(module, "__path__") and importlib.util.find_spec(f"{name}.figures"):
            figures = getattr(importlib.import_module(f"{name}.figures"), "FIGURES", None)
        if isinstance(figures, FigureSet):
            found.append(figures)
    return tuple(found)


def figures_for(manifest: Mapping) -> list[FigureSpec]:
    """The figures of a result folder (see :func:`arcstudy.report.registry.select`), a figure that
    draws against the radius alone once per combination of the other swept coordinates."""
    specs = select(FIGURE_SETS + plugin_figure_sets(), manifest)
    return [faceted for spec in specs for faceted in facets(spec, manifest)]


#: At most this many facets of one figure (evenly picked; the caption of each names its values).
MAX_FACETS = 6


def facets(spec: FigureSpec, manifest: Mapping) -> list[FigureSpec]:
    """``spec`` once per combination of the folder's swept coordinates other than the radius, each
    drawing (and captioning) only that combination's rows, its title naming it; ``[spec]`` when the
    figure handles every coordinate itself or the folder sweeps the radius alone."""
    if not spec.facets:
        return [spec]
    try:
        sweep = sweep_of(manifest)
    except ManifestConfigError:
        return [spec]
    others = [key for key, values in sweep.items() if key != "radius" and len(set(values)) > 1]
    if not others:
        return [spec]
    combos = list(itertools.product(*(sorted(set(sweep[key])) for key in others)))
    if len(combos) > MAX_FACETS:
        combos = [combos[i] for i in np.linspace(0, len(combos) - 1, MAX_FACETS).round().astype(int)]
    out = []
    for combo in combos:
        label = line_label(others, combo)
        where = dict(zip(others, combo))
        out.append(replace(
            spec, title=f"{spec.title} — {label}", draw=_on_rows(spec.draw, where),
            caption=_on_rows(spec.caption, where) if spec.caption is not None else None,
            expected=_on_rows(spec.expected, where) if spec.expected is not None else None, facets=False))
    return out


def _on_rows(function, where: Mapping[str, float]):
    """``function(tables, manifest)`` on the rows of each table whose coordinates are ``where``
    (a table without those columns is passed whole)."""
    def on_rows(tables, manifest, **kwargs):
        chosen = {}
        for name, table in tables.items():
            if all(key in table.columns for key in where):
                keep = np.ones(len(table), dtype=bool)
                for key, value in where.items():
                    keep &= np.isclose(table[key].to_numpy(float), float(value), rtol=1e-9, atol=1e-12)
                table = table[keep]
            chosen[name] = table
        return function(chosen, manifest, **kwargs)
    on_rows.__wrapped__ = function
    on_rows.__name__ = getattr(function, "__name__", "figure")
    on_rows.__qualname__ = getattr(function, "__qualname__", on_rows.__name__)
    return on_rows


def registered() -> dict[str, list[str]]:
    """Study kind -> its figures, ``"fig10: fig10_basin"`` (a paper key) or ``"generic: ..."`` (for docs
    and debugging)."""
    out: dict[str, list[str]] = {}
    for figures in FIGURE_SETS + plugin_figure_sets():
        key = str(figures.study or "any study") + (" (variant)" if figures.applies is not None else "")
        out.setdefault(key, []).extend([f"{k}: {spec.draw.__name__}" for k in sorted(figures.paper)
                                        for spec in figures.paper[k]]
                                       + [f"generic: {spec.draw.__name__}" for spec in figures.generic])
    return out


def paper_specs(key: str) -> list[FigureSpec]:
    """The figures registered under a paper key (``"fig10"``), whichever study kind holds them."""
    return [spec for figures in FIGURE_SETS for spec in figures.paper.get(key, [])]
