"""Sweeps: config schema and validation, expansion into points, the parallel runner, the store.

>>> from arcstudy.sweep import load_config, expand, run_sweep
>>> config = load_config("configs/paper/fig09-stability.yaml")   # doctest: +SKIP
>>> len(expand(config))                                           # doctest: +SKIP
71
>>> result = run_sweep(config, "out/report", workers=2)            # doctest: +SKIP
"""

from importlib import import_module

# Names -> submodule; imported on first use so that `arcstudy --help` and `validate` stay quick
# (the runner pulls in pandas, pyarrow and joblib).
_EXPORTS = {
    "config": ("SWEEP_KEYS", "ConfigError", "ExperimentConfig", "Point", "config_hash", "expand",
               "parse_config", "resolved_config"),
    "compose": ("load_composed", "load_config"),
    "registry": ("STUDIES", "StudySpec", "available_studies", "get_study"),
    "runner": ("CodeChangedError", "OutputConflictError", "SweepError", "SweepInterrupted", "SweepResult", "check_output",
               "provenance", "run_sweep"),
    "store": ("read_provenance",),
}
_WHERE = {name: module for module, names in _EXPORTS.items() for name in names}

# a list built from _EXPORTS, which static checkers cannot read
__all__ = sorted(_WHERE)  # noqa: PLE0605


def __getattr__(name: str):
    if name not in _WHERE:
        raise AttributeError(f"module 'arcstudy.sweep' has no attribute {name!r}")
    return getattr(import_module(f"arcstudy.sweep.{_WHERE[name]}"), name)


def __dir__():
    return __all__
