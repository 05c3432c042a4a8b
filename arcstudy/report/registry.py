"""Which figure functions a result directory gets.

Figures are keyed by study kind: each module of ``report/figures/`` holds the figures of one kind
in a :class:`FigureSet` (``FIGURES = FigureSet("basin")``), and ``report/figures/__init__.py``
lists every set explicitly (``FIGURE_SETS``). A result folder gets the figures of its manifest's
``study``: the paper figures its config declares it reproduces (``reproduces: [fig08]``, validated
by the sweep against the items its study can reproduce, ``StudySpec.reproduces``; read here from
the typed manifest), else the kind's generic figures, so a user's own sweep still gets a plot. The
folder's name plays no part: a ``fig08-…`` folder that declares nothing gets the generic figures.

Adding a figure, in the module of its study kind::

    @FIGURES.paper_figure("fig10", title="Fig. 10 — Basin of attraction",
                          shows="xi_min, xi_max and xi_c against R.",
                          paper="The basin widens as R grows.")
    def fig10_basin(tables, manifest) -> Figure: ...

    @FIGURES.caption("fig10")
    def fig10_finding(tables, manifest) -> str: ...

One result directory may serve several paper figures: ``reproduces: [fig05, fig06]`` gets the
figures of every key it lists, in that order (``[fig03, table01]``: Fig. 3 and Table 1).

A figure function takes ``(tables: dict[str, DataFrame], manifest: dict)`` and returns a
``matplotlib.figure.Figure`` (build it with ``Figure()``, never pyplot), or a ``DataFrame`` for a
paper table (Tables 1–2), which the report shows as an HTML table. A caption function takes the same
arguments and returns the finding as plain text (it is escaped in the page). Several functions may
be registered under one key; they appear in registration order.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, replace

import pandas as pd
from matplotlib.figure import Figure

from .manifest import reproduces_of

Tables = Mapping[str, pd.DataFrame]
Manifest = Mapping
DrawFunction = Callable[[Tables, Manifest], "Figure | pd.DataFrame"]
CaptionFunction = Callable[[Tables, Manifest], str]


@dataclass(frozen=True)
class FigureSpec:
    """One registered figure (or paper table).

    Attributes
    ----------
    key : str
        ``"fig08"``-style paper key, or the study kind for a generic figure.
    title : str
        Heading in the report, e.g. ``"Fig. 8 — Slope of the Poincaré return map"``.
    shows : str
        What the figure shows (axes, lines, marks), one or two sentences.
    paper : str
        What the paper reports for it; empty for generic figures.
    draw : callable
        ``(tables, manifest) -> Figure | DataFrame``.
    caption : callable or None
        ``(tables, manifest) -> str``: what the tool finds, computed from the data.
    study : str or None
        The study kind whose tables the function reads (documentation, and a guard).
    expected : callable or None
        ``(tables, manifest) -> points``: the points whose status other than "ok" is the outcome
        the figure is about (Fig. 11's run above the leg length diverges until its stance foot
        lifts off); the caption reports them, and they are not listed as failed points.
    facets : bool
        The figure draws one line against the foot radius (a paper figure used as its kind's
        generic one): a folder that sweeps other coordinates as well gets one such figure per
        combination of them, each drawn from the rows of that combination (see
        ``report.figures.facets``), instead of lines that zig-zag between them.
    reads : tuple of str
        Study kinds of the report's other folders the figure sets beside its own (the passive
        walker beside the controlled biped's stability and basin): the figure and its caption are
        then called with ``others=`` those folders' ``(manifest, tables)`` pairs, given by the
        report build explicitly.
    """

    key: str
    title: str
    shows: str
    paper: str
    draw: DrawFunction
    caption: CaptionFunction | None = None
    study: str | None = None
    expected: Callable[[Tables, Manifest], Iterable[int]] | None = None
    reads: tuple[str, ...] = ()
    facets: bool = False

    @property
    def slug(self) -> str:
        """A fragment usable in an HTML id: the figure function's name."""
        return re.sub(r"[^a-z0-9]+", "-", self.draw.__name__.lower()).strip("-")


_PAPER_KEY = re.compile(r"^(?P<kind>fig|table)[-_ ]?0*(?P<number>\d+)", re.IGNORECASE)


def paper_key(name: str) -> str | None:
    """A registration key in the form configs give it: ``"fig8"`` / ``"fig08-x"`` -> ``"fig08"``;
    ``"table2"`` -> ``"table02"``."""
    base = re.split(r"[\\/]", str(name).strip())[-1]
    match = _PAPER_KEY.match(base)
    if not match:
        return None
    return f"{match['kind'].lower()}{int(match['number']):02d}"


class FigureSet:
    """The figures of one study kind, registered explicitly: one ``FigureSet`` per module of
    ``report/figures/``, listed in ``report/figures/__init__.py`` (``FIGURE_SETS``).

    Parameters
    ----------
    study : str or None
        The study kind whose result folders get these figures; None for a paper table any study's
        folder may list (Table 1, read from the manifest alone).
    applies : callable, optional
        ``manifest -> bool``: a variant of the kind (the terrain study with a ``control:`` section,
        whose folders get these figures instead of the kind's plain set).

    A module writes ``FIGURES = FigureSet("basin")`` and decorates its functions with
    ``@FIGURES.paper_figure("fig10", ...)``, ``@FIGURES.generic_figure("basin", ...)``,
    ``@FIGURES.caption(...)`` and ``@FIGURES.expected_outcome(...)`` (or local names bound to them).
    Decorating only records the function in this set; nothing global changes.
    """

    def __init__(self, study: str | None, *, applies: Callable[[Manifest], bool] | None = None):
        self.study = study
        self.applies = applies
        self.paper: dict[str, list[FigureSpec]] = {}
        self.generic: list[FigureSpec] = []

    @classmethod
    def joined(cls, *sets: "FigureSet") -> "FigureSet":
        """One kind's figures from the modules that draw them (a kind's package of figure modules,
        ``report/figures/stability/``): every set's paper figures and generic figures, in the order
        given. The sets must be of one study kind, none a variant."""
        if not sets or any(s.study != sets[0].study or s.applies is not None for s in sets):
            raise ValueError(f"joined() takes plain figure sets of one study kind, got {sets!r}")
        out = cls(sets[0].study)
        for figures in sets:
            for key, specs in figures.paper.items():
                out.paper.setdefault(key, []).extend(specs)
            out.generic.extend(figures.generic)
        return out

    def __repr__(self) -> str:
        variant = " (a variant)" if self.applies is not None else ""
        return f"FigureSet({self.study!r}{variant}: {sorted(self.paper)}, {len(self.generic)} generic)"

    def _check_study(self, study: str | None) -> None:
        if study is not None and study != self.study:
            raise ValueError(f"a figure of study {study!r} registered in the figure set of {self.study!r}")

    @staticmethod
    def _add(specs: list[FigureSpec], spec: FigureSpec) -> None:
        # re-registering the same function (a module reload) replaces it instead of duplicating it
        specs[:] = [s for s in specs if s.draw.__qualname__ != spec.draw.__qualname__]
        specs.append(spec)

    def paper_figure(self, key: str, *, title: str, shows: str, paper: str, study: str | None = None):
        """Register a paper figure (or table) under its key (``"fig08"``, ``"table02"``): the folders
        of this kind whose config lists that key in ``reproduces:`` get it."""
        self._check_study(study)
        normal = paper_key(key)
        if normal is None:
            raise ValueError(f"paper figure key {key!r} must look like 'fig08' or 'table02'")

        def decorator(draw: DrawFunction) -> DrawFunction:
            self._add(self.paper.setdefault(normal, []), FigureSpec(
                key=normal, title=title, shows=shows, paper=paper, draw=draw, study=self.study))
            return draw
        return decorator

    def generic_figure(self, study: str | None = None, *, title: str, shows: str, reads: tuple[str, ...] = ()):
        """Register a figure for every folder of this kind that lists no paper figure of it;
        ``reads``: see ``FigureSpec``."""
        self._check_study(study)

        def decorator(draw: DrawFunction) -> DrawFunction:
            self._add(self.generic, FigureSpec(key=str(self.study), title=title, shows=shows, paper="",
                                               draw=draw, study=self.study, reads=tuple(reads)))
            return draw
        return decorator

    def _last(self, key: str, generic: bool) -> list[FigureSpec]:
        specs = self.generic if generic else self.paper.get(paper_key(key) or "", [])
        if not specs:
            raise KeyError(f"no figure registered under {key!r} in {self!r}")
        return specs

    def caption(self, key: str | None = None, *, generic: bool = False):
        """Attach a caption (finding) function to the last figure registered under ``key`` (a paper
        key), or with ``generic=True`` to the last generic figure."""
        def decorator(function: CaptionFunction) -> CaptionFunction:
            specs = self._last(str(key), generic)
            specs[-1] = replace(specs[-1], caption=function)
            return function
        return decorator

    def expected_outcome(self, key: str | None = None, *, generic: bool = False):
        """Attach an ``expected`` function (see ``FigureSpec``) to the last paper figure under ``key``
        (with ``generic=True``, to the last generic figure)."""
        def decorator(function: Callable) -> Callable:
            specs = self._last(str(key), generic)
            specs[-1] = replace(specs[-1], expected=function)
            return function
        return decorator

    def also_generic(self, *keys: str) -> None:
        """Make the paper figures under ``keys`` (captions and expected outcomes included) this
        kind's generic figures as well, so that a folder of the kind that reproduces no paper
        figure (a user's own basin sweep) still gets them. Call it after their captions."""
        for key in keys:
            for spec in self._last(key, False):
                self._add(self.generic, replace(spec, key=str(self.study), facets=True))

    def specs(self) -> list[FigureSpec]:
        """Every figure of the set: the paper figures by key, then the generic ones."""
        return [spec for key in sorted(self.paper) for spec in self.paper[key]] + list(self.generic)


def select(sets: Iterable[FigureSet], manifest: Manifest) -> list[FigureSpec]:
    """The figures of a result folder from ``sets``: the sets of its study kind (a variant whose
    ``applies`` holds replaces the plain set), then the paper figures of every key its config lists
    in ``reproduces:``, in that order (also from the sets of no study, Table 1), else the kind's
    generic figures.

    Raises
    ------
    arcstudy.report.manifest.ManifestConfigError
        The manifest's config does not validate.
    """
    sets = list(sets)
    study = str(manifest.get("study", ""))
    kind = [s for s in sets if s.study == study]
    variants = [s for s in kind if s.applies is not None and s.applies(manifest)]
    own = variants or [s for s in kind if s.applies is None]
    anywhere = [s for s in sets if s.study is None]
    specs = [spec for key in reproduces_of(manifest) for s in own + anywhere
             for spec in s.paper.get(key, [])]
    if specs:
        return specs
    return [spec for s in own for spec in s.generic]
