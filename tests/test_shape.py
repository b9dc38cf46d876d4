"""The shape of the house (docs/architecture.md), read from the source with ``ast``.

* no import loops among the modules of ``cpn``, ``analysis``, ``robot`` and
  ``models`` -- imports inside functions count; imports under
  ``if TYPE_CHECKING:`` do not (they are annotations, not dependencies);
* ``cpn`` imports neither ``analysis`` nor ``robot``; ``robot`` imports no
  ``cpn`` (nor ``analysis``);
* no module outside ``analysis/explore`` touches the private fields of the
  state store or of a :class:`StateSpace`.
"""

from __future__ import annotations

import ast
import pathlib

import networkx as nx
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = ("cpn", "analysis", "robot", "models")


def _modules(root: pathlib.Path = ROOT) -> dict[str, tuple[pathlib.Path, bool]]:
    mods = {}
    for pkg in PACKAGES:
        for f in (root / pkg).rglob("*.py"):
            parts = list(f.relative_to(root).with_suffix("").parts)
            is_pkg = parts[-1] == "__init__"
            if is_pkg:
                parts = parts[:-1]
            mods[".".join(parts)] = (f, is_pkg)
    return mods


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or \
        (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree: ast.AST, type_checking: bool = False) -> list[ast.Import | ast.ImportFrom]:
    """Every import statement, at any depth; those under ``if TYPE_CHECKING:`` only if *type_checking*."""
    out: list[ast.Import | ast.ImportFrom] = []

    def walk(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if not type_checking and isinstance(child, ast.If) and _is_type_checking(child.test):
                for other in child.orelse:
                    walk(other)
                continue
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                out.append(child)
            walk(child)

    walk(tree)
    return out


def import_graph(root: pathlib.Path = ROOT, type_checking: bool = False) -> nx.DiGraph:
    """Module -> module it imports (resolved to the nearest module of the four packages;
    ``from pkg import name`` points at ``pkg.name`` when that is a module, else at ``pkg``)."""
    mods = _modules(root)

    def resolve(name: str) -> str | None:
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name or None

    g = nx.DiGraph()
    for mod, (path, is_pkg) in mods.items():
        g.add_node(mod)
        base = mod.split(".") if is_pkg else mod.split(".")[:-1]
        for node in _imports(ast.parse(path.read_text(), str(path)), type_checking):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                if node.level:
                    prefix = base[: len(base) - node.level + 1]
                    src = ".".join(prefix + ([node.module] if node.module else []))
                else:
                    src = node.module or ""
                targets = [src + "." + a.name if src + "." + a.name in mods else src for a in node.names]
            for t in targets:
                r = resolve(t)
                if r is not None and r != mod:
                    g.add_edge(mod, r, line=node.lineno)
    return g


@pytest.fixture(scope="module")
def graph() -> nx.DiGraph:
    return import_graph()


def _cycles(g: nx.DiGraph) -> list[list[str]]:
    out = []
    for comp in nx.strongly_connected_components(g):
        if len(comp) > 1:
            cycle = nx.find_cycle(g.subgraph(comp))
            out.append([f"{a} (line {g.edges[a, b]['line']})" for a, b in cycle] + [cycle[0][0]])
    return out


def test_no_import_loops(graph: nx.DiGraph) -> None:
    loops = _cycles(graph)
    assert not loops, "import loops:\n" + "\n".join(" -> ".join(c) for c in loops)


def test_robot_has_no_loops_even_through_annotations() -> None:
    """robot/ is stricter: its type-checking imports make no loop either."""
    g = import_graph(type_checking=True)
    loops = _cycles(g.subgraph([m for m in g if m.split(".")[0] == "robot"]))
    assert not loops, "import loops:\n" + "\n".join(" -> ".join(c) for c in loops)


def test_the_loop_finder_finds_a_loop(tmp_path: pathlib.Path) -> None:
    """The check above can fail: a loop through a function-local import is found;
    one through ``if TYPE_CHECKING:`` is not."""
    for pkg in PACKAGES:
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "__init__.py").write_text("")
    (tmp_path / "cpn" / "a.py").write_text("from . import b\n")
    (tmp_path / "cpn" / "b.py").write_text("def f():\n    from .a import x\n")
    (tmp_path / "robot" / "c.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                                             "    from .d import D\n")
    (tmp_path / "robot" / "d.py").write_text("from robot.c import C\n")
    loops = _cycles(import_graph(tmp_path))
    assert len(loops) == 1 and loops[0][0].startswith("cpn.")
    assert len(_cycles(import_graph(tmp_path, type_checking=True))) == 2


def _imported_packages(graph: nx.DiGraph, package: str) -> dict[str, set[str]]:
    out: dict[str, set[str]] = {}
    for a, b in graph.edges:
        if a.split(".")[0] == package and b.split(".")[0] != package:
            out.setdefault(b.split(".")[0], set()).add(a)
    return out


def test_cpn_imports_neither_analysis_nor_robot(graph: nx.DiGraph) -> None:
    used = _imported_packages(graph, "cpn")
    assert not {k: v for k, v in used.items() if k in ("analysis", "robot", "models")}, used


def test_robot_imports_no_cpn(graph: nx.DiGraph) -> None:
    used = _imported_packages(graph, "robot")
    assert not {k: v for k, v in used.items() if k in ("cpn", "analysis", "models")}, used


def test_layers_of_analysis(graph: nx.DiGraph) -> None:
    """explore knows nothing of questions, reports or the command line, except the one
    hand-over of ``state_space(reduce=...)`` to ``analysis.reduce``; nothing but the
    command line imports the command line."""
    bad = []
    for a, b in graph.edges:
        if a.startswith("analysis.explore") and b.startswith(("analysis.logic", "analysis.report", "analysis.cli",
                                                               "analysis.performance")):
            bad.append((a, b))
        if a.startswith("analysis.explore") and b.startswith("analysis.reduce") and a != "analysis.explore.dispatch":
            bad.append((a, b))
        if b.startswith("analysis.cli") and not a.startswith("analysis.cli"):
            bad.append((a, b))
    assert not bad, bad


# the private fields of StateStore / PlaceTable / ArcStore and StateSpace
def _private_fields() -> set[str]:
    names = set()
    for f in ("store.py", "statespace.py"):
        tree = ast.parse((ROOT / "analysis" / "explore" / f).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "self" \
                    and node.attr.startswith("_") and not node.attr.startswith("__"):
                names.add(node.attr)
    return names


def test_only_explore_touches_the_store(graph: nx.DiGraph) -> None:
    private = _private_fields()
    assert {"_store", "_arcs", "_out_start"} <= private
    bad = []
    for mod, (path, _) in _modules().items():
        if mod.startswith("analysis.explore"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Attribute) and node.attr in private and not (
                    isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")):
                bad.append(f"{path.relative_to(ROOT)}:{node.lineno} .{node.attr}")
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) in ("getattr", "hasattr", "setattr") \
                    and len(node.args) >= 2 and isinstance(node.args[1], ast.Constant) \
                    and node.args[1].value in private:
                bad.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.func.id}(..., {node.args[1].value!r})")
    assert not bad, "private fields of the store / StateSpace used outside analysis/explore:\n" + "\n".join(bad)


MODULE_LINES = 600
FUNCTION_LINES = 80
REASON = "# Long by design:"


def _long_without_reason() -> list[str]:
    out = []
    for mod, (path, _) in _modules().items():
        text = path.read_text()
        lines = text.splitlines()
        tree = ast.parse(text)
        doc = tree.body[0] if tree.body and isinstance(tree.body[0], ast.Expr) else None
        top = (doc.end_lineno if doc is not None else 0) + 5  # the reason: just after the module docstring
        if len(lines) > MODULE_LINES and REASON not in "\n".join(lines[:top]):
            out.append(f"{path.relative_to(ROOT)}: {len(lines)} lines")
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                first = node.body[0]
                if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) \
                        and isinstance(first.value.value, str):  # the docstring is not code
                    n -= first.end_lineno - first.lineno + 1
                head = "\n".join(lines[node.lineno - 1: node.lineno + 60])
                if n > FUNCTION_LINES and REASON not in head:
                    out.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name}(): {n} lines")
    return out


def test_long_modules_and_functions_say_why() -> None:
    """No module over 600 lines and no function over 80 (docstring not counted) without a
    ``# Long by design:`` line at its top."""
    long = _long_without_reason()
    assert not long, "too long, and no reason given at the top:\n" + "\n".join(long)
