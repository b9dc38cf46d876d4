"""The shape of ``robot/``: what it may import, and no import loops.

Every module of the package is parsed with :mod:`ast` (never imported), and
*every* import statement counts: top level, inside functions, and under
``if TYPE_CHECKING:``.  A loop hidden behind a function-local import or a
type-checking import is still a loop a reader has to untangle.

* ``robot`` knows nothing of Petri nets: no ``cpn``, no ``analysis`` (nor
  ``models``, which sits above both).
* The graph of ``robot`` modules is acyclic.  An edge goes from a module to
  each ``robot`` module it names: ``import robot.x``, ``from robot.x import
  y`` and ``from . import x`` (relative imports resolved; ``from P import
  name`` points at ``P.name`` when that is a module, else at ``P``).  The
  implicit import of a parent package by its submodules is not an edge (it
  would make every package that re-exports its submodules a loop).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "robot"
FORBIDDEN = ("cpn", "analysis", "models")


def module_files(root: Path = ROOT, package: str = PACKAGE) -> dict[str, Path]:
    """``{dotted module name: file}`` for every ``.py`` file of the package."""
    out: dict[str, Path] = {}
    for path in sorted((root / package).rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def imports_of(name: str, path: Path) -> list[tuple[int, str, list[str]]]:
    """``(line, imported module, names)`` of every import in the file, relative ones resolved."""
    is_package = path.name == "__init__.py"
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found: list[tuple[int, str, list[str]]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name, []) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_package else name.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            found.append((node.lineno, target, [alias.name for alias in node.names]))
    return found


def import_graph(root: Path = ROOT, package: str = PACKAGE) -> dict[str, dict[str, int]]:
    """``{module: {robot module it imports: first line}}``."""
    modules = module_files(root, package)
    graph: dict[str, dict[str, int]] = {m: {} for m in modules}
    for mod, path in modules.items():
        for line, target, names in imports_of(mod, path):
            if target != package and not target.startswith(package + "."):
                continue
            targets = [f"{target}.{n}" for n in names if f"{target}.{n}" in modules] if names else []
            if len(targets) < len(names) or not names:  # some names are attributes of the module itself
                targets.append(target)
            for t in targets:
                while t not in modules and "." in t:  # ``import robot.x.y`` of a non-module: its package
                    t = t.rsplit(".", 1)[0]
                if t != mod:
                    graph[mod].setdefault(t, line)
    return graph


def find_cycle(graph: dict[str, dict[str, int]]) -> list[str] | None:
    """One cycle ``[a, b, ..., a]`` of the graph, or None (depth-first search)."""
    WHITE, GREY, BLACK = 0, 1, 2
    colour = dict.fromkeys(graph, WHITE)
    stack: list[str] = []

    def visit(u: str) -> list[str] | None:
        colour[u] = GREY
        stack.append(u)
        for v in sorted(graph[u]):
            if colour.get(v) == GREY:
                return stack[stack.index(v):] + [v]
            if colour.get(v) == WHITE:
                cycle = visit(v)
                if cycle:
                    return cycle
        stack.pop()
        colour[u] = BLACK
        return None

    for u in sorted(graph):
        if colour[u] == WHITE:
            cycle = visit(u)
            if cycle:
                return cycle
    return None


def describe(cycle: list[str], graph: dict[str, dict[str, int]], root: Path = ROOT) -> str:
    files = module_files(root)
    return " -> ".join(cycle) + "  (" + "; ".join(
        f"{files[a].relative_to(root)}:{graph[a][b]} imports {b}" for a, b in zip(cycle, cycle[1:])
    ) + ")"


def test_robot_imports_no_petri_nets():
    offending = []
    for mod, path in module_files().items():
        for line, target, _ in imports_of(mod, path):
            if target.split(".")[0] in FORBIDDEN:
                offending.append(f"{path.relative_to(ROOT)}:{line} imports {target}")
    assert not offending, "robot/ must not import cpn, analysis or models:\n" + "\n".join(offending)


def test_robot_import_graph_has_no_cycle():
    graph = import_graph()
    assert len(graph) > 20, f"found only {len(graph)} robot modules: is ROOT right? ({ROOT})"
    cycle = find_cycle(graph)
    assert cycle is None, "import loop in robot/: " + describe(cycle, graph)


def test_the_checker_sees_hidden_imports(tmp_path):
    """A loop through a function-local and a TYPE_CHECKING import is found; relative imports resolve."""
    pkg = tmp_path / "robot"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from . import a\n")
    (pkg / "a.py").write_text("def f():\n    from .sub import b\n")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "b.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from ..a import f\nimport cpn.net\n"
    )
    graph = import_graph(tmp_path)
    assert graph["robot.a"] == {"robot.sub.b": 2}
    assert graph["robot.sub.b"] == {"robot.a": 3}
    assert find_cycle(graph) == ["robot.a", "robot.sub.b", "robot.a"]
    assert (4, "cpn.net", []) in imports_of("robot.sub.b", pkg / "sub" / "b.py")
