"""The package's structure: no import cycles, no private names across modules, layers in their place.

The import graph is read statically with ``ast`` from every module of
src/synchrosim: module-level *and* function-level imports (a deferred import
inside a function is still a dependency), relative imports resolved against
the importing module's package. The name maps of the lazy package
``__getattr__`` (``synchrosim._LAZY``, ``synchrosim.rig._LAZY``) count as
imports of the modules they name: they load them on first use.

Private names: a module may import a private *module* of its own package
(``rig/_checks``, ``rig/_plotting`` from ``rig/*``), but no module imports a
private *name* (one leading underscore: ``_defaults``, ``_factor``, ...) from
another module, and no module outside a package imports that package's
private modules. Dunder names (``__version__``) are public.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "synchrosim"


def _module_name(path: Path, root: Path = SRC) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def import_graph(root: Path = SRC):
    """(modules, edges, names): the modules under ``root`` by dotted name, ``edges[m]`` = {(imported module,
    line)}, ``names`` = [(module, line, from module, imported name)] for every ``from X import name``."""
    modules = {_module_name(p, root): p for p in sorted(root.rglob("*.py"))}
    edges = {m: set() for m in modules}
    names = []
    for mod, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        for node in ast.walk(tree):          # every import, at module level or inside a function
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[:len(base) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                if target.split(".")[0] != root.name:
                    continue
                for alias in node.names:
                    sub = f"{target}.{alias.name}"
                    imported = sub if sub in modules else target     # `from . import module` or a name
                    if imported != mod:
                        edges[mod].add((imported, node.lineno))
                    if sub not in modules:
                        names.append((mod, node.lineno, target, alias.name))
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name in modules and alias.name != mod:
                        edges[mod].add((alias.name, node.lineno))
            elif (isinstance(node, ast.Assign) and path.name == "__init__.py" and isinstance(node.value, ast.Dict)
                  and any(isinstance(t, ast.Name) and t.id == "_LAZY" for t in node.targets)):
                for value in node.value.values:    # "module" or ("module", "attribute"), relative to the package
                    if isinstance(value, ast.Tuple):
                        value = value.elts[0]
                    if isinstance(value, ast.Constant) and f"{package}.{value.value}" in modules:
                        edges[mod].add((f"{package}.{value.value}", value.lineno))
    return modules, edges, names


def find_cycle(graph: dict):
    """A cycle of ``graph`` (node -> iterable of nodes) as [a, b, ..., a], or None."""
    state = {}               # 1: on the current path, 2: done
    path = []

    def visit(v):
        state[v] = 1
        path.append(v)
        for w in sorted(graph.get(v, ())):
            if state.get(w) == 1:
                return path[path.index(w):] + [w]
            if w not in state:
                found = visit(w)
                if found:
                    return found
        path.pop()
        state[v] = 2
        return None

    for v in sorted(graph):
        if v not in state:
            found = visit(v)
            if found:
                return found
    return None


@pytest.fixture(scope="module")
def graph():
    return import_graph()


def _where(edges, a, b):
    return min(line for m, line in edges[a] if m == b)


# --------------------------------------------------------------------------- the checker itself

def test_graph_resolves_relative_and_function_level_imports(graph):
    modules, edges, names = graph
    targets = {m: {t for t, _ in e} for m, e in edges.items()}
    # function-level, relative: build_parser() does `from ..rig.cli import add_rig_parser`
    assert "synchrosim.rig.cli" in targets["synchrosim.cli.main"]
    # module-level, relative, one level: `from .common import ...`
    assert "synchrosim.cli.common" in targets["synchrosim.cli.main"]
    # `from . import schema` inside a package names the module
    assert "synchrosim.params.schema" in targets["synchrosim.params.sets"]
    # the lazy name maps of the packages
    assert {"synchrosim.api", "synchrosim.analyses.thesis_report"} <= targets["synchrosim"]
    assert "synchrosim.rig.records" in targets["synchrosim.rig"]
    assert ("synchrosim.params.sets", "load_params") in {(t, n) for _, _, t, n in names}


def test_find_cycle_finds_a_cycle_and_none_in_a_tree():
    assert find_cycle({"a": ["b"], "b": ["c"], "c": ["a"], "d": ["a"]}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": ["b", "c"], "b": ["c"], "c": []}) is None


def test_checker_sees_a_function_level_cycle_and_a_private_import(tmp_path):
    pkg = tmp_path / "synchrosim"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "a.py").write_text("def f():\n    from .b import g\n")
    (pkg / "sub" / "b.py").write_text("from ..sub.a import f, _hidden\n")
    _, edges, names = import_graph(pkg)
    cycle = find_cycle({m: {t for t, _ in e} for m, e in edges.items()})
    assert cycle == ["synchrosim.sub.a", "synchrosim.sub.b", "synchrosim.sub.a"]
    assert ("synchrosim.sub.b", 1, "synchrosim.sub.a", "_hidden") in names


# --------------------------------------------------------------------------- the package

def test_import_graph_has_no_cycle(graph):
    _, edges, _ = graph
    cycle = find_cycle({m: {t for t, _ in e} for m, e in edges.items()})
    if cycle:
        steps = [f"{a} (line {_where(edges, a, b)}) -> {b}" for a, b in zip(cycle, cycle[1:])]
        pytest.fail("import cycle:\n  " + "\n  ".join(steps))


def test_no_module_imports_a_private_name_of_another(graph):
    _, _, names = graph
    bad = [f"{m} line {line}: from {src} import {n}" for m, line, src, n in names if _private(n)]
    assert not bad, "private names imported across modules:\n  " + "\n  ".join(bad)


def test_private_modules_are_imported_only_within_their_package(graph):
    _, edges, _ = graph
    bad = []
    for mod, targets in edges.items():
        for target, line in targets:
            parts = target.split(".")
            for i, part in enumerate(parts):
                if _private(part) and not mod.startswith(".".join(parts[:i]) + "."):
                    bad.append(f"{mod} line {line} imports {target}")
    assert not bad, "\n".join(bad)


def test_physics_layer_imports_nothing_above_it(graph):
    # the equations (physics/*) depend on nothing but each other and the error types
    _, edges, _ = graph
    bad = [f"{m} line {line} imports {t}" for m, e in edges.items() if m.startswith("synchrosim.physics")
           for t, line in e if not (t.startswith("synchrosim.physics") or t == "synchrosim.errors")]
    assert not bad, "\n".join(bad)


def test_report_and_limits_modules_are_named_for_what_they_hold(graph):
    modules, _, _ = graph
    stems = {m.rpartition(".")[2] for m in modules}
    assert not {"report", "limits"} & stems
    for name in ("synchrosim.analyses.thesis_report", "synchrosim.rig.rig_report", "synchrosim.params.describe",
                 "synchrosim.analyses.design_checks", "synchrosim.physics.failure_limits"):
        assert name in modules, name
    for gone in ("synchrosim.analyses.report", "synchrosim.rig.report", "synchrosim.params.report",
                 "synchrosim.analyses.limits", "synchrosim.physics.limits"):
        with pytest.raises(ModuleNotFoundError):
            importlib.import_module(gone)


def test_eq9_spindle_physics_lives_in_the_physics_layer():
    from synchrosim.physics import spindle
    from synchrosim.rig import models

    for name in ("input_torque", "spindle_speed", "spindle_acceleration", "steady_state_speed",
                 "coast_down_speed", "coast_down_stop_time", "braking_torque_per_force",
                 "engagement_acceleration"):
        fn = getattr(spindle, name)
        assert fn.__module__ == "synchrosim.physics.spindle", name
        assert getattr(models, name) is fn, name            # the rig model uses the physics layer's function
        assert "Eq" in fn.__doc__ or "Appendix A" in fn.__doc__, name
        assert "[" in fn.__doc__, name                      # units named
    # Eq. (9) at rest with no drive stays at rest; moving, Table 1 'low': (0.026 * 10 + 0.18) / 0.0429
    assert float(spindle.spindle_acceleration(0.0, 0.0, 0.0429, 0.026, 0.18)) == 0.0
    assert float(spindle.spindle_acceleration(10.0, 0.0, 0.0429, 0.026, 0.18)) == pytest.approx(-0.44 / 0.0429)
