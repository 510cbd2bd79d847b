"""The package's layout holds: no import cycle, and the layers import only downwards.

The import graph is read from the source, every `import` statement included, deferred ones
(inside functions) too; only those under `if TYPE_CHECKING:` are left out, as they never run.
"""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "pushpull"

#: What runs where the robots run (the Robotarium included): the runtime and the plugin contract
#: it runs. It imports nothing else of pushpull and no library the Robotarium lacks, so an
#: export can carry it as it is (pushpull.runtime.bundle).
RUN_TIME = (
    "pushpull.runtime",
    "pushpull.behaviors",
    "pushpull.triggers",
    "pushpull.world",
    "pushpull.parameters",
    "pushpull.errors",
    "pushpull.escaping",
    "pushpull.targets.interface",
)
#: Libraries the run-time layer must not import (load-time validation and file formats).
LOAD_TIME_LIBRARIES = ("pydantic", "yaml", "jinja2")


def _module(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _type_checking(test: ast.expr) -> bool:
    return "TYPE_CHECKING" in ast.unparse(test)


def _imports(node: ast.AST):
    """Every import statement under `node` that can run (TYPE_CHECKING blocks left out)."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.If) and _type_checking(child.test):
            for other in child.orelse:
                yield from _imports(other)
            continue
        if isinstance(child, ast.Import | ast.ImportFrom):
            yield child
        yield from _imports(child)


def _graph() -> tuple[nx.DiGraph, dict[str, set[str]]]:
    """The package's import graph (module -> module), and each module's external imports."""
    files = {_module(p): p for p in PACKAGE.rglob("*.py")}
    graph: nx.DiGraph = nx.DiGraph()
    external: dict[str, set[str]] = {}
    for name, path in files.items():
        graph.add_node(name)
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in _imports(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                base = node.module or ""
                if node.level:  # relative: from the module's package, up level - 1
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join([*up, base] if base else up)
                targets = [base, *(f"{base}.{a.name}" for a in node.names)]
            for target in targets:
                if target in files:
                    if target != name:
                        graph.add_edge(name, target)
                elif not target.startswith("pushpull"):
                    external.setdefault(name, set()).add(target.split(".")[0])
    return graph, external


def _within(name: str, prefixes) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def test_the_graph_is_read_with_deferred_imports():
    graph, _ = _graph()
    # pushpull.runtime.neighbors imports gridsearch at the top, gridsearch its compiled loops
    # only inside a function: both edges are in the graph.
    assert graph.has_edge("pushpull.runtime.neighbors", "pushpull.runtime.gridsearch")
    assert graph.has_edge("pushpull.runtime.gridsearch", "pushpull.runtime._gridkernels")
    assert graph.number_of_nodes() > 90


def test_no_import_cycle():
    graph, _ = _graph()
    cycles = [c for c in nx.strongly_connected_components(graph) if len(c) > 1]
    described = [
        " -> ".join(nx.find_cycle(graph.subgraph(c))[i][0] for i in range(2)) for c in cycles
    ]
    assert not cycles, "import cycles (deferred imports included): " + "; ".join(
        f"{sorted(c)} (for example {d} ...)" for c, d in zip(cycles, described, strict=True)
    )


def test_the_run_time_layer_imports_nothing_above_it():
    graph, external = _graph()
    run_time = [m for m in graph if _within(m, RUN_TIME)]
    assert "pushpull.runtime.engine" in run_time and "pushpull.behaviors.social" in run_time
    wrong = {(m, t) for m in run_time for t in graph.successors(m) if not _within(t, RUN_TIME)}
    assert not wrong, f"run-time modules importing load-time ones: {sorted(wrong)}"
    libraries = {
        (m, lib) for m in run_time for lib in external.get(m, ()) if lib in LOAD_TIME_LIBRARIES
    }
    assert not libraries, f"run-time modules importing load-time libraries: {sorted(libraries)}"


def test_only_the_command_line_imports_the_command_line():
    graph, _ = _graph()
    wrong = {
        (m, t)
        for m, t in graph.edges
        if _within(t, ["pushpull.cli"]) and not _within(m, ["pushpull.cli", "pushpull.__main__"])
    }
    assert not wrong, f"modules below the command line importing it: {sorted(wrong)}"


@pytest.mark.parametrize(
    ("old", "new", "name"),
    [
        ("pushpull.diagram", "pushpull.views.diagram", "write_diagram"),
        ("pushpull.spec", "pushpull.spec.models", "load_scenario"),
    ],
)
def test_moved_public_names_still_import_with_a_deprecation_warning(old, new, name):
    import importlib

    module = importlib.import_module(old)
    with pytest.warns(DeprecationWarning, match=new.replace(".", r"\.")):
        moved = getattr(module, name)
    assert moved is getattr(importlib.import_module(new), name)
    with pytest.raises(AttributeError):
        module.no_such_name  # noqa: B018
