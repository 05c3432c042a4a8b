"""Generate, cache and load the numeric model functions.

A derivation (a module of ``arcstudy.model`` with ``derive()`` and ``ARG_NAMES``: the biped's
``derivation``, the passive walker's ``passive``) is turned into plain Python source after
``sympy.cse``, once, and written to a cache directory keyed by a hash of the derivation's source
and the sympy version.
Two flavours of every function are emitted from the same expressions:

* ``<name>`` takes scalars and uses ``math`` (the hot path of the simulator);
* ``<name>_vec`` takes numpy arrays (evaluation along a whole reference path at once).

A derivation's ``MERGED`` functions (scalar only) return several functions' outputs from one call,
computing the sines and cosines they share once: each output bitwise its own function's.

Cache directory: ``$ARCSTUDY_CACHE_DIR`` if set, else ``~/.cache/arcstudy``. Writes are atomic
(temp file + rename), so parallel workers can race safely.
"""

from __future__ import annotations

import hashlib
import math
import importlib.util
import logging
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


def _cse_text(exprs, printer):
    """``sympy.cse`` of ``exprs``, printed: ([(symbol, text)], [output text])."""
    import sympy as sp

    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("x"), optimizations="basic")
    return [(str(sym), printer.doprint(expr)) for sym, expr in replacements], [printer.doprint(e) for e in reduced]


def _emit_merged(name, parts, printer, arg_names):
    """One scalar function returning the outputs of several functions in turn (``parts``: their
    (argument groups, expressions)), each cse'd on its own exactly as ``_emit_function`` does, so
    that every output is bitwise the one its own function returns; a subexpression whose text
    (its operands renamed to the merged function's) an earlier one already computes is reused
    instead of computed again: the sines and cosines of the angles the functions share, once."""
    groups = [g for g in arg_names if any(g in args for args, _ in parts)]
    lines = [f"def {name}({', '.join(groups)}):"]
    for group in groups:
        names = arg_names[group]
        lines.append(f"    {', '.join(names)}{',' if len(names) == 1 else ''} = {group}")
    seen, outs = {}, []
    for _args, exprs in parts:
        replacements, reduced = _cse_text(exprs, printer)
        rename = {}

        def renamed(text):
            return _CSE_NAME.sub(lambda m: rename[m.group(0)], text)
        for sym, text in replacements:
            text = renamed(text)
            if text not in seen:
                seen[text] = f"x{len(seen)}"
                lines.append(f"    {seen[text]} = {text}")
            rename[sym] = seen[text]
        outs += [renamed(text) for text in reduced]
    lines.append(f"    return ({', '.join(outs)},)")
    return "\n".join(lines)


def _emit_function(name, arg_groups, exprs, printer, vector, arg_names, into=False):
    """One function's source; ``into``: ``<name>(args..., out)`` fills a flat float array instead
    of returning a tuple (for numba kernels: no tuples mixing floats and integer zeros)."""
    import sympy as sp

    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("x"), optimizations="basic")
    lines = [f"def {name}({', '.join((*arg_groups, 'out') if into else arg_groups)}):"]
    for group in arg_groups:
        names = arg_names[group]
        lines.append(f"    {', '.join(names)}{',' if len(names) == 1 else ''} = {group}")
    for sym, expr in replacements:
        lines.append(f"    {sym} = {printer.doprint(expr)}")
    outs = []
    for expr in reduced:
        text = printer.doprint(expr)
        if vector and not expr.free_symbols:
            text = f"({text}) + _zero"
        outs.append(text)
    if vector:
        first = arg_names[arg_groups[0]][-1]
        lines.insert(1 + len(arg_groups), f"    _zero = 0.0 * {first}")
    if into:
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
        entry ``name: (function, ...)`` of its ``MERGED`` becomes one scalar function ``name``
        returning those functions' outputs in turn, bitwise theirs (``_emit_merged``).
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
    parts = [
        f'"""Generated by arcstudy.model.codegen from arcstudy.model.{derivation}; do not edit."""',
        "from math import sin, cos, pi, sqrt",
        "import numpy",
        "",
        f"SHAPES = {{{', '.join(f'{n!r}: {shape!r}' for n, shape in shapes.items())}}}",
        "",
    ]
    for name, (args, exprs, _shape) in functions.items():
        parts.append(_emit_function(name, args, exprs, scalar_printer, False, module.ARG_NAMES))
        parts.append("")
        vec = _emit_function(name + "_vec", args, exprs, vector_printer, True, module.ARG_NAMES)
        parts.append(vec)
        parts.append("")
        if getattr(module, "EMIT_INTO", False):
            parts.append(_emit_function(name + "_into", args, exprs, scalar_printer, False, module.ARG_NAMES, into=True))
            parts.append("")
    for name, members in merged.items():
        parts.append(_emit_merged(name, [functions[m][:2] for m in members], scalar_printer, module.ARG_NAMES))
        parts.append("")
    return "\n".join(parts) + "\n"


def _load(path: Path, key: str):
    return import_file(path, f"arcstudy_model_{key}")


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


def generated_path(derivation: str = BIPED) -> Path:
    """Where the cache keeps a derivation's generated module (it exists once derived)."""
    stem = "model" if derivation == BIPED else derivation
    return cache_dir() / f"{stem}_{derivation_hash(derivation)}.py"


def load_generated(force: bool = False, derivation: str = BIPED):
    """The generated module of a derivation, from the disk cache (derived and written there on a miss).

    Parameters
    ----------
    force : bool
        Derive again even when the cache holds the module.
    derivation : str
        Module of ``arcstudy.model`` holding the derivation (default: the biped's).

    Returns
    -------
    module, dict
        The module and timing info ``{"cold": bool, "seconds": float, "path": str}``.
    """
    key = derivation_hash(derivation)
    if key in _LOADED and not force:
        return _LOADED[key]
    start = time.perf_counter()
    path = generated_path(derivation)
    cold = force or not path.exists()
    if cold:
        log.info("deriving the %s model's equations with sympy (once per cache directory, %s)",
                 "biped" if derivation == BIPED else derivation, cache_dir())
        write_atomic(path, generate_source(derivation))
        log.info("  derived in %.1f s", time.perf_counter() - start)
    module = _load(path, key)
    info = {"cold": cold, "seconds": time.perf_counter() - start, "path": str(path), "hash": key}
    _LOADED[key] = (module, info)
    return module, info


if __name__ == "__main__":  # pragma: no cover - a convenience for inspecting the generated code
    module, info = load_generated(force="--force" in sys.argv)
    print(info)
