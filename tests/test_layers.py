"""The package's layers only point down, and nothing imports in a circle.

Walks every module of ``arcstudy`` with ``ast``, imports inside functions included (a lazy import
is still a dependency). Layers, lowest first: declare (and the package's ``__init__``) < model, export
(the robot as MJCF/URDF text, beside the model it describes: it imports neither) <
control < sim, analysis < studies < sweep < report < cli, bench (bench_scale, its scale figures, one level below). sim and analysis sit at the same
level; analysis may use sim (the Floquet map runs the simulator), sim never uses analysis. The
report and the sweep, though above them, import no analysis, sim or control module: the report
reads results, the sweep runs the studies, which call the physics.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "arcstudy"
LEVELS = {"": 0, "declare": 0, "model": 1, "export": 1, "control": 2, "sim": 3, "analysis": 3, "studies": 4,
          "sweep": 5, "report": 6, "cli": 7, "bench": 7, "bench_scale": 6}
#: Imports between packages of one level, allowed in this direction only.
SIDEWAYS = {("analysis", "sim")}
#: Layers below a layer that it may still not import (issue 18): the report only reads what the
#: studies wrote (tables and manifests) and runs no physics (the sweep's rule is
#: ``test_the_sweep_reaches_the_physics_only_through_a_study_spec``).
FORBIDDEN = {"report": {"analysis", "sim", "control"}}


def _modules() -> dict[str, Path]:
    found = {}
    for path in PACKAGE.rglob("*.py"):
        parts = ("arcstudy",) + path.relative_to(PACKAGE).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(parts)] = path
    return found


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """arcstudy modules that module ``name`` imports, anywhere in its body."""
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    targets = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            candidates = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            candidates = [module] + [f"{module}.{alias.name}" for alias in node.names]
        else:
            continue
        targets.update(c for c in candidates if c in MODULES and c != name)
    # a module's own packages are imported before it is: ``from . import x`` depends on x only
    ancestors = {".".join(name.split(".")[:i]) for i in range(1, name.count(".") + 1)}
    return targets - ancestors


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def test_every_module_is_in_a_layer():
    assert {_layer(m) for m in MODULES} <= set(LEVELS)


def test_layers_only_point_down():
    wrong = []
    for module, targets in GRAPH.items():
        a = _layer(module)
        for target in targets:
            b = _layer(target)
            if a == b or (a, b) in SIDEWAYS:
                continue
            if not LEVELS[a] > LEVELS[b]:
                wrong.append(f"{module} -> {target}")
    assert not wrong, "imports that point up or sideways: " + ", ".join(sorted(wrong))


def test_the_report_runs_no_physics():
    wrong = sorted(f"{module} -> {target}" for module, targets in GRAPH.items()
                   for target in targets if _layer(target) in FORBIDDEN.get(_layer(module), ()))
    assert not wrong, "imports of physics by a layer that only reads results: " + ", ".join(wrong)


def test_the_forbidden_rule_sees_a_report_import_of_physics(tmp_path):
    """The rule is not vacuous: a report module importing the simple model is caught by the same walk."""
    path = tmp_path / "figure.py"
    path.write_text("from ...analysis.simple_model import simple_model_step\n")
    name = "arcstudy.report.figures.figure"
    found = {t for t in _imports(name, path) if _layer(t) in FORBIDDEN["report"]}
    assert found == {"arcstudy.analysis.simple_model"}


def test_no_import_circles():
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    cycles = []

    def visit(module, path):
        state[module] = 1
        for target in sorted(GRAPH[module]):
            if state.get(target) == 1:
                cycles.append(" -> ".join(path[path.index(target):] + [target]))
            elif target not in state:
                visit(target, path + [target])
        state[module] = 2

    for module in sorted(GRAPH):
        if module not in state:
            visit(module, [module])
    assert not cycles, cycles


def test_no_private_names_imported_across_modules():
    private = []
    for name, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("arcstudy")):
                private += [f"{name}: {alias.name}" for alias in node.names
                            if alias.name.startswith("_") and alias.name != "__version__"]
    assert not private, private


def test_the_model_layer_reads_no_simulator_files():
    """Building the compiled kernels lives in sim/ (it once read sim/fast_kernels.py from model/)."""
    for path in (PACKAGE / "model").glob("*.py"):
        strings = {node.value for node in ast.walk(ast.parse(path.read_text()))
                   if isinstance(node, ast.Constant) and isinstance(node.value, str)}
        assert not {s for s in strings if s == "sim" or "fast_kernels" in s}, path.name


def test_the_walk_sees_imports_inside_functions():
    """The lazy import of the compiled integrator (sim.hybrid, inside a function) is an edge."""
    assert "arcstudy.sim.fast" in GRAPH["arcstudy.sim.hybrid"]
    assert "arcstudy.sim.compile" in GRAPH["arcstudy.studies.spec"]


#: Layers the sweep may not import, however far below: it runs studies through their specs
#: (``arcstudy.studies.spec``: the point function by name, the kernels' warm-up), never the physics.
SWEEP_NEVER_IMPORTS = ("analysis", "sim", "control")


def test_the_sweep_reaches_the_physics_only_through_a_study_spec():
    wrong = sorted(f"{module} -> {target}" for module, targets in GRAPH.items() if _layer(module) == "sweep"
                   for target in targets if _layer(target) in SWEEP_NEVER_IMPORTS)
    assert not wrong, "the sweep imports the physics: " + ", ".join(wrong)
    # the rule sees what it forbids: the spec's warm-up imports the compiler, a study's point the physics
    assert "arcstudy.sim.compile" in GRAPH["arcstudy.studies.spec"]
    assert any(_layer(t) == "analysis" for t in GRAPH["arcstudy.studies.stability.point"])
