"""Finding a table among the result directories of one report (for claims and cross-directory figures).

A figure or a claim that compares studies looks its tables up by the paper figures a directory's
config reproduces (``reproduces: [fig08]``) or by its study kind; this module is the one place that does it, below both
``claims`` and the figure modules that grade claims of their own.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import pandas as pd

from .manifest import reproduces_of
from .tables import ok_rows

#: What a report has read: one (manifest, tables by name) pair per result directory.
Data = Sequence[tuple[Mapping, Mapping[str, pd.DataFrame]]]


def find_table(data: Data, table: str, *, keys: Sequence[str] = (), studies: Sequence[str] = (),
               valid_only: bool = True) -> tuple[pd.DataFrame, Mapping] | None:
    """The first ``table`` with valid rows: from a directory reproducing one of ``keys`` (in that
    order of preference), else from one of study kind ``studies``. Returns ``(valid rows, manifest)``
    (all rows with ``valid_only=False``: a diverging run that ends in a failure is still a result)."""
    candidates = []
    for key in keys:
        candidates += [(m, t) for m, t in data if key in reproduces_of(m)]
    candidates += [(m, t) for m, t in data if str(m.get("study", "")) in studies]
    for manifest, tables in candidates:
        frame = tables.get(table)
        if frame is None and table == "stability" and len(tables) == 1:
            frame = next(iter(tables.values()))
        if frame is not None and len(ok_rows(frame)):
            return (ok_rows(frame) if valid_only else frame), manifest
    return None
