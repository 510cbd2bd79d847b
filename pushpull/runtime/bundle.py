"""The run-time modules a program needs, gathered so that a script can carry them.

`modules(roots)` follows the imports of the given modules (those inside functions too, not
those under `if TYPE_CHECKING:`) through the packages they belong to, and returns each one's
source as it is installed. An exported Robotarium script embeds them and imports them from
itself (`templates/robotarium/main.py.j2`), so it runs pushpull's own code, plugins' included.
Anything else a module imports must be the standard library or what the target provides.
"""

from __future__ import annotations

import ast
import importlib.util
import sys
from dataclasses import dataclass
from pathlib import Path

from pushpull.errors import PushpullError


@dataclass(frozen=True)
class Module:
    """One module to carry: its name, whether it is a package, and its source."""

    name: str
    package: bool
    source: str


class Unbundlable(PushpullError):
    """A module to carry imports something the target does not provide.

    `chain`: the modules through which a root came to need it, from that root to `module`.
    """

    def __init__(self, module: str, imported: str, chain: tuple[str, ...] = ()):
        self.module = module
        self.imported = imported
        self.chain = chain or (module,)
        super().__init__(f"{module} imports {imported}")


def _imports(tree: ast.Module, name: str, package: bool) -> list[str]:
    """The absolute names `tree` imports, outside `if TYPE_CHECKING:` blocks and outside
    `try:` blocks that handle their failure (optional accelerators, such as Numba's kernels)."""
    here = name if package else name.rpartition(".")[0]
    found: list[str] = []

    def visit(node: ast.AST) -> None:
        children: list[ast.AST] = list(ast.iter_child_nodes(node))
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            children = list(node.orelse)
        elif isinstance(node, ast.Try) and node.handlers:  # an import allowed to fail
            children = [*node.handlers, *node.orelse, *node.finalbody]
        elif isinstance(node, ast.Import):
            found.extend(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = here.split(".")
                parent = ".".join(parts[: len(parts) - node.level + 1])
                base = f"{parent}.{base}" if base else parent
            found.append(base)
            found.extend(f"{base}.{a.name}" for a in node.names)  # submodules imported by name
        for child in children:
            visit(child)

    visit(tree)
    return found


def modules(roots: list[str], ours: set[str], provided: set[str]) -> list[Module]:
    """Every module of the top-level packages `ours` that `roots` need, parents first.

    `provided`: top-level names the target has besides the standard library; an import of
    anything else raises `Unbundlable`.
    """
    out: dict[str, Module] = {}
    todo = list(roots)
    first = set(roots)
    via: dict[str, str] = {}  # a module -> the module that first led to it (not for roots)

    def need(wanted: str, by: str) -> None:
        if wanted not in first:
            via.setdefault(wanted, by)
        todo.append(wanted)

    def chain(name: str) -> tuple[str, ...]:
        found = [name]
        while found[-1] in via and via[found[-1]] not in found:
            found.append(via[found[-1]])
        return tuple(reversed(found))

    while todo:
        name = todo.pop()
        if name in out or name.split(".")[0] not in ours:
            continue
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):  # `from module import name`: not a module
            continue
        if spec is None or spec.origin is None:
            continue
        package = spec.submodule_search_locations is not None
        source = Path(spec.origin).read_text(encoding="utf-8")
        out[name] = Module(name, package, source)
        parts = name.split(".")
        for k in range(1, len(parts)):
            need(".".join(parts[:k]), name)
        for imported in _imports(ast.parse(source), name, package):
            top = imported.split(".")[0]
            if top in ours:
                need(imported, name)
            elif top and top not in sys.stdlib_module_names and top not in provided:
                raise Unbundlable(name, imported, chain(name))
    return sorted(out.values(), key=lambda m: (m.name.count("."), m.name))
