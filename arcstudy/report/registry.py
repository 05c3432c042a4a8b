"""Which figure functions a result directory gets.

A result directory's manifest names its config (``"fig08-stability"``) and its study kind
(``"stability"``). Paper figures are registered by the config name prefix (``fig08``, ``table02``);
a directory whose name matches no paper figure gets the generic figures of its study kind, so a
user's own sweep still gets a plot.

Adding a figure::

    @paper_figure("fig10", study="basin", title="Fig. 10 — Basin of attraction",
                  shows="xi_min, xi_max and xi_c against R.",
                  paper="The basin widens as R grows.")
    def fig10_basin(tables, manifest) -> Figure: ...

    @caption("fig10")
    def fig10_finding(tables, manifest) -> str: ...

One result directory may serve several paper figures: a name that lists further numbers after the
first key (``"fig05-06-com"`` -> Figs 5 and 6; ``"fig03-04-simulation"`` -> Figs 3 and 4;
``"fig03-table01-sim"`` -> Fig. 3 and Table 1) gets the figures of every key it lists, in that order
(see :func:`paper_keys`). A bare follow-up number keeps the kind of the key before it, and has at most
two digits, so ``"fig09-2024"`` is Fig. 9 only.

A figure function takes ``(tables: dict[str, DataFrame], manifest: dict)`` and returns a
``matplotlib.figure.Figure`` (build it with ``Figure()``, never pyplot), or a ``DataFrame`` for a
paper table (Tables 1–2), which the report shows as an HTML table. A caption function takes the same
arguments and returns the finding as plain text (it is escaped in the page). Several functions may
be registered under one key; they appear in registration order.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, replace

import pandas as pd
from matplotlib.figure import Figure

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
    """

    key: str
    title: str
    shows: str
    paper: str
    draw: DrawFunction
    caption: CaptionFunction | None = None
    study: str | None = None
    expected: Callable[[Tables, Manifest], Iterable[int]] | None = None

    @property
    def slug(self) -> str:
        """A fragment usable in an HTML id: the figure function's name."""
        return re.sub(r"[^a-z0-9]+", "-", self.draw.__name__.lower()).strip("-")


_PAPER: dict[str, list[FigureSpec]] = {}
_GENERIC: dict[str, list[FigureSpec]] = {}

_PAPER_KEY = re.compile(r"^(?P<kind>fig|table)[-_ ]?0*(?P<number>\d+)", re.IGNORECASE)


def paper_key(name: str) -> str | None:
    """``"fig08-stability"`` / ``"paper/fig8_x"`` -> ``"fig08"``; ``"table2"`` -> ``"table02"``."""
    base = re.split(r"[\\/]", str(name).strip())[-1]
    match = _PAPER_KEY.match(base)
    if not match:
        return None
    return f"{match['kind'].lower()}{int(match['number']):02d}"


_FOLLOW_KEY = re.compile(r"^[-_ ](?:(?P<kind>fig|table)[-_ ]?)?0*(?P<number>\d{1,2})(?=$|[^0-9])",
                         re.IGNORECASE)


def paper_keys(name: str) -> list[str]:
    """Every paper key a config name lists: ``"fig05-06-com"`` -> ``["fig05", "fig06"]``.

    The first key is :func:`paper_key`'s; it may be followed by ``-NN`` (same kind) or
    ``-figNN`` / ``-tableNN`` keys. A name with no paper key gives ``[]``.
    """
    base = re.split(r"[\\/]", str(name).strip())[-1]
    match = _PAPER_KEY.match(base)
    if not match:
        return []
    kind = match["kind"].lower()
    keys = [f"{kind}{int(match['number']):02d}"]
    rest = base[match.end():]
    while (follow := _FOLLOW_KEY.match(rest)) is not None:
        kind = (follow["kind"] or kind).lower()
        key = f"{kind}{int(follow['number']):02d}"
        if key not in keys:
            keys.append(key)
        rest = rest[follow.end():]
    return keys


def _register(store: dict[str, list[FigureSpec]], key: str, **fields) -> Callable[[DrawFunction], DrawFunction]:
    def decorator(draw: DrawFunction) -> DrawFunction:
        specs = store.setdefault(key, [])
        # Re-registering the same function (module reload) replaces it instead of duplicating it.
        specs[:] = [s for s in specs if s.draw.__qualname__ != draw.__qualname__]
        specs.append(FigureSpec(key=key, draw=draw, **fields))
        return draw
    return decorator


def paper_figure(key: str, *, title: str, shows: str, paper: str, study: str | None = None):
    """Register a paper figure (or table) function under a config name prefix such as ``"fig08"``."""
    normal = paper_key(key)
    if normal is None:
        raise ValueError(f"paper figure key {key!r} must look like 'fig08' or 'table02'")
    return _register(_PAPER, normal, title=title, shows=shows, paper=paper, study=study)


def generic_figure(study: str, *, title: str, shows: str):
    """Register a figure drawn for any result directory of this study kind with no paper figure."""
    return _register(_GENERIC, study, title=title, shows=shows, paper="", study=study)


def caption(key: str, *, generic: bool = False) -> Callable[[CaptionFunction], CaptionFunction]:
    """Attach a caption (finding) function to the figures already registered under ``key``.

    With several figures under one key, the caption goes to the last one registered.
    """
    store = _GENERIC if generic else _PAPER
    normal = key if generic else paper_key(key)

    def decorator(function: CaptionFunction) -> CaptionFunction:
        specs = store.get(normal or "")
        if not specs:
            raise KeyError(f"no figure registered under {key!r} to attach a caption to")
        specs[-1] = replace(specs[-1], caption=function)
        return function
    return decorator


def expected_outcome(key: str) -> Callable[[Callable], Callable]:
    """Attach an ``expected`` function (see ``FigureSpec``) to the last paper figure under ``key``."""
    normal = paper_key(key)

    def decorator(function: Callable) -> Callable:
        specs = _PAPER.get(normal or "")
        if not specs:
            raise KeyError(f"no figure registered under {key!r} to attach expected outcomes to")
        specs[-1] = replace(specs[-1], expected=function)
        return function
    return decorator


def figures_for(manifest: Manifest) -> list[FigureSpec]:
    """The figures of a result directory: its paper figures, else its study's generic figures.

    A name listing several keys (``"fig05-06-com"``) gets the figures of each registered key, in
    the order listed.
    """
    specs = [spec for key in paper_keys(str(manifest.get("name", ""))) for spec in _PAPER.get(key, [])]
    if specs:
        return specs
    return list(_GENERIC.get(str(manifest.get("study", "")), []))


def registered() -> dict[str, list[str]]:
    """Registered keys -> function names, paper figures first (for docs and debugging)."""
    return {
        **{k: [s.draw.__name__ for s in v] for k, v in sorted(_PAPER.items())},
        **{f"generic:{k}": [s.draw.__name__ for s in v] for k, v in sorted(_GENERIC.items())},
    }


# --- the other result directories of the report being built ----------------------------------------

_REPORT_DATA: ContextVar[tuple] = ContextVar("arcstudy_report_data", default=())


def report_data() -> tuple:
    """Every result directory of the report being built, as ``(manifest, tables)`` pairs (empty
    outside ``build_report``): a figure that sets its study beside another one (the passive walker
    beside the controlled biped) finds that one's tables here, e.g. with ``claims.find_table``."""
    return _REPORT_DATA.get()


@contextmanager
def reporting(data) -> Iterator[None]:
    """Make ``data`` (``(manifest, tables)`` pairs) what ``report_data()`` returns inside the block."""
    token = _REPORT_DATA.set(tuple(data))
    try:
        yield
    finally:
        _REPORT_DATA.reset(token)

