"""Imports run one way: each module imports only from its own layer or the layers below it, and
no group of modules imports itself round in a cycle.

The layers, bottom first (docs/architecture.md says what each holds).  Every import of a
flightfaux module counts, including those inside functions and under TYPE_CHECKING: a
lazy import is still a dependency.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "flightfaux"
LAYERS = (
    ("base", ("__init__.py", "geodesy.py", "jit.py", "stacked.py")),
    ("models", ("models",)),
    ("riccati and kernels", ("kernels.py", "riccati.py")),
    ("control", ("control", "autopilot")),
    ("plants and loop", ("plants", "sim")),
    ("scenarios and sinks", ("scenarios", "telemetry")),
    ("applications", ("apps",)),
    ("command line", ("cli.py", "__main__.py")),
)


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def layer_of(path: Path) -> int:
    first = path.relative_to(PACKAGE).parts[0]
    for i, (_, members) in enumerate(LAYERS):
        if first in members:
            return i
    raise AssertionError(f"{path.relative_to(PACKAGE.parent)} is in no layer: add it to LAYERS")


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def imported(path: Path) -> set[str]:
    """The flightfaux modules ``path`` imports: ``from X import Y`` is an import of the module
    X.Y where there is one, else of X (importing a submodule also runs its package's
    __init__, which is Python's, not a dependency of the importer)."""
    names = set()
    package = module_name(path) if path.name == "__init__.py" else module_name(path).rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: from the package up level - 1
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            for a in node.names:
                names.add(f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base)
    return {n for n in names if n in MODULES and n != module_name(path)}


GRAPH = {name: imported(path) for name, path in MODULES.items()}


def test_every_module_has_a_layer():
    for path in MODULES.values():
        layer_of(path)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_imports_point_down(name):
    here = layer_of(MODULES[name])
    upward = [f"{other} ({LAYERS[layer_of(MODULES[other])][0]})" for other in sorted(GRAPH[name])
              if layer_of(MODULES[other]) > here]
    assert not upward, f"{name} ({LAYERS[here][0]}) imports from above: {', '.join(upward)}"


def test_no_import_cycles():
    # Tarjan's strongly connected components: any of more than one module is a cycle.
    index, low, stack, on_stack, cycles = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in GRAPH[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    assert not cycles, f"import cycles: {cycles}"


def test_the_checks_catch_what_they_look_for(tmp_path):
    """The parser sees a lazy upward import and the search finds a cycle."""
    sample = tmp_path / "sample.py"
    sample.write_text("def f():\n    from flightfaux.apps import flight\n")
    names = set()
    for node in ast.walk(ast.parse(sample.read_text())):
        if isinstance(node, ast.ImportFrom):
            names |= {f"{node.module}.{a.name}" for a in node.names}
    assert "flightfaux.apps.flight" in names and "flightfaux.apps.flight" in MODULES
    global GRAPH
    saved = GRAPH
    try:
        GRAPH = {**saved, "flightfaux.jit": saved["flightfaux.jit"] | {"flightfaux.kernels"}}
        with pytest.raises(AssertionError, match="import cycles"):
            test_no_import_cycles()
    finally:
        GRAPH = saved
