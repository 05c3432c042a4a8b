"""Generate and load the numeric model functions.

A derivation (a module of ``arcstudy.model`` with ``derive()`` and ``ARG_NAMES``: the biped's
``derivation``, the passive walker's ``passive``) is turned into plain Python source after
``sympy.cse``. The source is committed as ``arcstudy/model/generated/<name>.py`` (``GENERATED``):
``python -m arcstudy.model.codegen`` rewrites it after a change of the derivation, and a test checks
that ``generate_source`` reproduces it byte for byte; so no run needs sympy, and the compiled
kernels (``arcstudy.sim.kernels``) import the model as an ordinary module.
Flavours of every function, emitted from the same expressions:

* ``<name>`` takes scalars and uses ``math`` (the Python model);
* ``<name>_vec`` takes numpy arrays (evaluation along a whole reference path at once);
* ``<name>_into(args..., out)`` (derivations with ``EMIT_INTO``) and ``<name>_at(state, p, out,
  offset)`` (with ``EMIT_AT``) fill a flat float array, for the numba kernels.

A derivation's ``MERGED`` functions return several functions' outputs from one call (``<name>``
and, with ``EMIT_AT``, ``<name>_at``), computing the sines and cosines they share once: each
output bitwise its own function's.

``cache_dir()`` (``$ARCSTUDY_CACHE_DIR`` if set, else ``~/.cache/arcstudy``) is where the compiled
kernels and the other caches of the package live. Writes are atomic (temp file + rename), so
parallel workers can race safely.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import logging
import math
import os
import re
import sys
import tempfile
import time
from functools import lru_cache
from pathlib import Path

from .. import COLD_START_LOGGER

_HERE = Path(__file__).resolve().parent


def cache_dir() -> Path:
    env = os.environ.get("ARCSTUDY_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "arcstudy"


#: The biped's derivation module, and the files (in ``arcstudy/model``) each derivation's hash covers.
BIPED = "derivation"
_HASHED_SOURCES = {BIPED: ("derivation.py", "codegen.py", "params.py"), "passive": ("passive.py", "codegen.py")}


@lru_cache(maxsize=None)
def derivation_hash(derivation: str = BIPED) -> str:
    from importlib.metadata import version  # not ``import sympy``: a warm start must not pay for it

    h = hashlib.sha256()
    for name in _HASHED_SOURCES[derivation]:
        h.update((_HERE / name).read_bytes())
    h.update(version("sympy").encode())
    return h.hexdigest()[:16]


#: A name that ``sympy.cse`` gives a subexpression (``x0``, ``x1``...): no argument is named so.
_CSE_NAME = re.compile(r"\bx\d+\b")


def _unpack_lines(arg_groups, arg_names, at):
    """The lines that bind each argument group's names (from the state at ``at``'s offsets)."""
    lines = []
    for group in arg_groups:
        names = arg_names[group]
        if at is not None and group in at:
            values = ", ".join(f"state[{at[group] + i}]" for i in range(len(names)))
            lines.append(f"    {', '.join(names)}{',' if len(names) == 1 else ''} = {values}")
            continue
        lines.append(f"    {', '.join(names)}{',' if len(names) == 1 else ''} = {group}")
    return lines


def _emit_merged(name, parts, printer, arg_names, at=None, trig=None):
    """One scalar function returning the outputs of several functions in turn (``parts``: their
    (argument groups, expressions)); with ``at``, ``<name>(state, <other groups>, out, offset)``
    filling ``out[offset:]`` with them, as ``_emit_function``'s ``at`` flavour. Each function is
    cse'd on its own exactly as ``_emit_function`` does, so that every output is bitwise the one
    its own function gives; a subexpression whose text (its operands renamed to the merged
    function's) an earlier one already computes is reused instead of computed again: the sines
    and cosines of the angles the functions share, once. ``trig``: as ``_emit_function``'s."""
    groups = [g for g in arg_names if any(g in args for args, _ in parts)]
    if at is not None:
        tail = ("out", "offset", *(("trig", "toff") if trig else ()))
        lines = [f"def {name}({', '.join(('state', *(g for g in groups if g not in at), *tail))}):"]
    else:
        lines = [f"def {name}({', '.join(groups)}):"]
    lines += _unpack_lines(groups, arg_names, at)
    seen, outs = {}, []
    for _args, exprs in parts:
        replacements, reduced = _trig_slots(exprs, trig, printer) if trig else _cse(exprs)
        rename = {}

        def renamed(text, rename=rename):  # this part's renaming (bound now: B023)
            return _CSE_NAME.sub(lambda m: rename[m.group(0)], text)
        for sym, expr in replacements:
            text = _trig_text(renamed(printer.doprint(expr)))
            if text not in seen:
                seen[text] = f"x{len(seen)}"
                lines.append(f"    {seen[text]} = {text}")
            rename[str(sym)] = seen[text]
        outs += [_trig_text(renamed(printer.doprint(expr))) for expr in reduced]
    if at is not None:
        lines += [f"    out[offset + {i}] = {text}" for i, text in enumerate(outs)]
    else:
        lines.append(f"    return ({', '.join(outs)},)")
    return "\n".join(lines)


def _cse(exprs):
    """``sympy.cse`` as every emitted function applies it. Each function's expressions are emitted
    in up to five flavours (scalar, ``_vec``, ``_into``, ``_at``, merged), all from the same cse:
    it is computed once per expression list (14 lists, 58 emissions for the biped; the cse is
    ~85 % of the derivation's time) and the flavours read it."""
    return _cse_of(tuple(exprs))


@functools.lru_cache(maxsize=None)
def _cse_of(exprs: tuple):
    import sympy as sp

    replacements, reduced = sp.cse(list(exprs), symbols=sp.numbered_symbols("x"), optimizations="basic")
    return tuple(replacements), tuple(reduced)


#: The placeholder of trig slot k in a ``trig`` flavour's expressions, printed then as ``trig[toff + k]``.
_TRIG_SLOT = re.compile(r"\btrigslot(\d+)\b")


def _trig_text(text):
    """A printed expression with ``_trig_slots``' placeholders as reads of ``trig``."""
    return _TRIG_SLOT.sub(lambda m: f"trig[toff + {m.group(1)}]", text)


def _trig_slots(exprs, angles, printer):
    """For the ``trig`` flavour: (cse replacements, outputs) of ``exprs`` with each sine and cosine
    replaced by the placeholder of its slot in ``trig`` (``_trig_text``): the sine of
    ``angles[k]`` (printed) at 2 k, its cosine at 2 k + 1. Every one must be of one of ``angles``."""
    import sympy as sp

    replacements, reduced = _cse(exprs)
    full = {}

    def placeholders(expr):
        def slot(node):
            angle = printer.doprint(node.args[0].xreplace(full))
            if angle not in angles:
                raise ValueError(f"a sine or cosine of {angle}, not of one of {angles}")
            return sp.Symbol(f"trigslot{2 * angles.index(angle) + (1 if node.func is sp.cos else 0)}")
        return expr.xreplace({node: slot(node) for node in expr.atoms(sp.sin, sp.cos)})
    out = []
    for sym, expr in replacements:
        out.append((sym, placeholders(expr)))
        full[sym] = expr.xreplace(full)
    return tuple(out), tuple(placeholders(expr) for expr in reduced)


def _emit_function(name, arg_groups, exprs, printer, vector, arg_names, into=False, at=None, trig=None):
    """One function's source; ``into``: ``<name>(args..., out)`` fills a flat float array instead
    of returning a tuple (for numba kernels: no tuples mixing floats and integer zeros). ``at``
    (``{group: offset}``, the derivation's ``EMIT_AT``): ``<name>(state, <other groups>, out,
    offset)`` reads those groups from the one state vector at their offsets and fills
    ``out[offset:offset + size]`` (the compiled kernels' hot path: scalars and an offset, no slices).
    ``trig`` (the angles, with ``at``): ``<name>(state, <other groups>, out, offset, trig, toff)``
    reads each sine and cosine from ``trig`` (``_trig_slots``) instead of computing it."""
    replacements, reduced = _trig_slots(exprs, trig, printer) if trig else _cse(exprs)
    if at is not None:
        others = [group for group in arg_groups if group not in at]
        lines = [f"def {name}({', '.join(('state', *others, 'out', 'offset', *(('trig', 'toff') if trig else ())))}):"]
    else:
        lines = [f"def {name}({', '.join((*arg_groups, 'out') if into else arg_groups)}):"]
    lines += _unpack_lines(arg_groups, arg_names, at)
    for sym, expr in replacements:
        lines.append(f"    {sym} = {_trig_text(printer.doprint(expr))}")
    outs = []
    for expr in reduced:
        text = _trig_text(printer.doprint(expr))
        if vector and not expr.free_symbols:
            text = f"({text}) + _zero"
        outs.append(text)
    if vector:
        first = arg_names[arg_groups[0]][-1]
        lines.insert(1 + len(arg_groups), f"    _zero = 0.0 * {first}")
    if at is not None:
        lines += [f"    out[offset + {i}] = {text}" for i, text in enumerate(outs)]
    elif into:
        lines += [f"    out[{i}] = {text}" for i, text in enumerate(outs)]
    else:
        lines.append(f"    return ({', '.join(outs)},)")
    return "\n".join(lines)


def generate_source(derivation: str = BIPED) -> str:
    """Derive a model and return the module source (the slow step, a few seconds).

    Parameters
    ----------
    derivation : str
        Module of ``arcstudy.model`` with ``derive()`` and ``ARG_NAMES`` (default: the biped's);
        with ``EMIT_INTO = True`` it also gets an ``<name>_into(args..., out)`` flavour; each
        entry ``name: (function, ...)`` of its ``MERGED`` becomes one function ``name`` (and
        ``name_at`` with ``EMIT_AT``) giving those functions' outputs in turn, bitwise theirs.
    """
    import importlib

    from sympy.printing.numpy import NumPyPrinter
    from sympy.printing.pycode import PythonCodePrinter

    module = importlib.import_module(f"{__package__}.{derivation}")
    functions = module.derive()
    merged = getattr(module, "MERGED", {})
    shapes = {n: spec[2] for n, spec in functions.items()}
    shapes.update({n: (sum(math.prod(shapes[m]) for m in members),) for n, members in merged.items()})
    scalar_printer = PythonCodePrinter({"fully_qualified_modules": False, "standard": "python3"})
    vector_printer = NumPyPrinter()
    emit_trig = getattr(module, "EMIT_TRIG", ())
    trig_angles = getattr(module, "TRIG_ANGLES", None)
    parts = [
        f'"""Generated by arcstudy.model.codegen from arcstudy.model.{derivation}; do not edit."""',
        "from math import sin, cos, pi, sqrt",
        "import numpy",
        "",
        f"SHAPES = {{{', '.join(f'{n!r}: {shape!r}' for n, shape in shapes.items())}}}",
        "",
    ]
    if emit_trig:
        parts += [f"TRIG_ANGLES = {tuple(trig_angles)!r}", ""]
    for name, (args, exprs, _shape) in functions.items():
        parts.append(_emit_function(name, args, exprs, scalar_printer, False, module.ARG_NAMES))
        parts.append("")
        vec = _emit_function(name + "_vec", args, exprs, vector_printer, True, module.ARG_NAMES)
        parts.append(vec)
        parts.append("")
        if getattr(module, "EMIT_INTO", False):
            parts.append(_emit_function(name + "_into", args, exprs, scalar_printer, False, module.ARG_NAMES, into=True))
            parts.append("")
        at = getattr(module, "EMIT_AT", None)
        if at is not None and any(group in at for group in args):
            parts.append(_emit_function(name + "_at", args, exprs, scalar_printer, False, module.ARG_NAMES, at=at))
            parts.append("")
            if name in emit_trig:
                parts.append(_emit_function(name + "_trig_at", args, exprs, scalar_printer, False, module.ARG_NAMES,
                                            at=at, trig=trig_angles))
                parts.append("")
    at = getattr(module, "EMIT_AT", None)
    for name, members in merged.items():
        pieces = [functions[m][:2] for m in members]
        parts.append(_emit_merged(name, pieces, scalar_printer, module.ARG_NAMES))
        parts.append("")
        if at is not None:
            parts.append(_emit_merged(name + "_at", pieces, scalar_printer, module.ARG_NAMES, at=at))
            parts.append("")
            if name in emit_trig:
                parts.append(_emit_merged(name + "_trig_at", pieces, scalar_printer, module.ARG_NAMES, at=at,
                                          trig=trig_angles))
                parts.append("")
    return "\n".join(parts) + "\n"


def import_file(path: Path, name: str, register: bool = False):
    """Import the Python file ``path`` as module ``name`` (in ``sys.modules`` if ``register``:
    numba's cache looks functions up by module)."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    if register:
        sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` by a temporary file and a rename, so racing workers never read half."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)


_LOADED = {}
#: Logger of the one-off work of a cold cache (``run_sweep`` and the CLI print it).
log = logging.getLogger(COLD_START_LOGGER)

#: The committed module of each derivation, ``arcstudy/model/generated/<name>.py``: the output of
#: ``generate_source`` (``python -m arcstudy.model.codegen`` rewrites them; a test checks them byte
#: for byte), so that no run derives with sympy and the compiled kernels import the model as a module.
GENERATED = {BIPED: "biped", "passive": "passive"}


def generated_path(derivation: str = BIPED) -> Path:
    """The committed generated module of a derivation."""
    return _HERE / "generated" / f"{GENERATED[derivation]}.py"


def write_generated(derivation: str = BIPED) -> Path:
    """Derive a model again and rewrite its committed module (after a change of the derivation)."""
    path = generated_path(derivation)
    write_atomic(path, generate_source(derivation))
    return path


def load_generated(derivation: str = BIPED):
    """The generated module of a derivation (``arcstudy.model.generated.<name>``, committed).

    Parameters
    ----------
    derivation : str
        Module of ``arcstudy.model`` holding the derivation (default: the biped's).

    Returns
    -------
    module, dict
        The module and ``{"cold": False, "seconds": float, "path": str, "hash": str}`` (``hash``: the
        derivation's, ``derivation_hash``).
    """
    if derivation in _LOADED:
        return _LOADED[derivation]
    import importlib

    start = time.perf_counter()
    module = importlib.import_module(f"{__package__}.generated.{GENERATED[derivation]}")
    info = {"cold": False, "seconds": time.perf_counter() - start, "path": str(generated_path(derivation)),
            "hash": derivation_hash(derivation)}
    _LOADED[derivation] = (module, info)
    return module, info


if __name__ == "__main__":  # pragma: no cover - rewrites the committed modules after a derivation change
    for name in GENERATED:
        print(write_generated(name))
