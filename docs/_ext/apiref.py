"""The API reference's one rule, as a Sphinx directive: a page per module, generated from ``__all__``.

``.. api-module:: analysis.explore`` documents a module: its docstring, then every name of its
``__all__`` in that order (a package without ``__all__``, such as :mod:`models`, stands for its
public submodules):

* a class, exception or function: ``autoclass`` / ``autoexception`` / ``autofunction``;
* a constant: a ``py:data`` entry with the ``#:`` doc comment that precedes its assignment in the
  module that assigns it (autodoc's own convention), and its value when that is short;
* a module: a section of the same page documented by the same rule, unless it has a page of its own;
* a name whose object another module documents first (the :func:`homes` order: pages in
  :data:`PAGES` order, sections depth first) is not documented twice but linked: the front door
  :mod:`analysis` documents ``StateSpace`` and :mod:`analysis.explore`'s page links to it.

:func:`documented_modules`, :func:`homes` and :func:`constant_doc` are plain functions, so
``tests/test_api_reference.py`` checks the same rule without a build.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import sys
import types
from functools import lru_cache
from typing import Any, Iterator

#: the pages of ``docs/api/``, in the index's order: each documents the module of its name
PAGES = (
    "cpn",
    "analysis",
    "analysis.explore",
    "analysis.explore.compiled",
    "analysis.explore.partitioned",
    "analysis.logic",
    "analysis.report",
    "analysis.reduce",
    "analysis.performance",
    "analysis.cli",
    "robot",
    "models",
)

#: the packages whose modules the reference documents
PACKAGES = ("cpn", "analysis", "robot", "models")

_MISSING = object()

#: a constant's value is shown when its ``repr`` is at most this long
VALUE_WIDTH = 60


def public_names(module: types.ModuleType) -> list[str]:
    """The names *module* exports: its ``__all__``, or, for a package without one, its public submodules."""
    names = getattr(module, "__all__", None)
    if names is not None:
        return list(names)
    if hasattr(module, "__path__"):
        return sorted(m.name for m in pkgutil.iter_modules(module.__path__) if not m.name.startswith("_"))
    raise ValueError(f"module {module.__name__!r} has no __all__ and is not a package")


def member(module: types.ModuleType, name: str) -> Any:
    """``module.name``; a submodule that the package does not import is imported."""
    try:
        return getattr(module, name)
    except AttributeError:
        if hasattr(module, "__path__"):
            return importlib.import_module(f"{module.__name__}.{name}")
        raise


def sections(modname: str) -> Iterator[str]:
    """*modname* and, depth first, the modules it exports that have no page of their own."""
    yield modname
    module = importlib.import_module(modname)
    for name in public_names(module):
        obj = member(module, name)
        if isinstance(obj, types.ModuleType) and obj.__name__ not in PAGES:
            yield from sections(obj.__name__)


@lru_cache(maxsize=None)
def documented_modules() -> tuple[str, ...]:
    """Every module the reference documents, in document order (pages, then sections depth first)."""
    out: list[str] = []
    for page in PAGES:
        for modname in sections(page):
            if modname not in out:
                out.append(modname)
    return tuple(out)


@lru_cache(maxsize=None)
def homes() -> dict[tuple[str, int], str]:
    """``(name, id(object))`` -> the module that documents it: the first in document order to export it."""
    out: dict[tuple[str, int], str] = {}
    for modname in documented_modules():
        module = importlib.import_module(modname)
        for name in public_names(module):
            obj = member(module, name)
            if isinstance(obj, types.ModuleType):
                continue
            out.setdefault((name, id(obj)), modname)
    return out


def home(modname: str, name: str) -> str:
    """The module whose page documents *modname*'s *name* (*modname* itself unless another comes first)."""
    obj = member(importlib.import_module(modname), name)
    if isinstance(obj, types.ModuleType):
        return obj.__name__
    return homes()[(name, id(obj))]


def kind(obj: Any) -> str:
    """``"module"``, ``"exception"``, ``"class"``, ``"function"`` or ``"data"``."""
    if isinstance(obj, types.ModuleType):
        return "module"
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if inspect.isroutine(obj):
        return "function"
    return "data"


def constant_doc(modname: str, name: str) -> str | None:
    """The ``#:`` doc comment of constant *name* exported by *modname*, from the module that assigns it.

    The modules searched: *modname*, then every loaded module of the same package (:data:`PACKAGES`)
    that holds the same object under the same name.
    """
    from sphinx.errors import PycodeError
    from sphinx.pycode import ModuleAnalyzer

    obj = getattr(importlib.import_module(modname), name)
    top = modname.split(".")[0]
    candidates = [modname] + sorted(
        m for m, mod in list(sys.modules.items())
        if m != modname and m.split(".")[0] == top and mod is not None and getattr(mod, name, _MISSING) is obj
    )
    for candidate in candidates:
        try:
            docs = ModuleAnalyzer.for_module(candidate).find_attr_docs()
        except PycodeError:  # no source (a compiled or generated module): nothing to read
            continue
        lines = docs.get(("", name))
        if lines and "".join(lines).strip():
            return "\n".join(lines).strip()
    return None


def module_rst(modname: str, level: int = 0) -> list[str]:
    """The reStructuredText that documents *modname* (a section title first when *level* > 0)."""
    module = importlib.import_module(modname)
    out: list[str] = []
    if level:
        title = f"``{modname}``"
        out += [title, "-~^"[min(level, 3) - 1] * len(title), ""]
    out += [f".. automodule:: {modname}", "   :no-members:", "", f".. currentmodule:: {modname}", ""]
    linked: dict[str, list[str]] = {}  # home module -> links to the names it documents
    pages: list[str] = []
    subsections: list[str] = []
    for name in public_names(module):
        obj = member(module, name)
        what = kind(obj)
        if what == "module":
            if obj.__name__ in PAGES:
                pages.append(f":py:mod:`{obj.__name__}`")
            else:
                subsections.append(obj.__name__)
            continue
        where = home(modname, name)
        if where != modname:
            linked.setdefault(where, []).append(f":py:obj:`{name} <{where}.{name}>`")
            continue
        if what in ("class", "exception"):
            out += [f".. auto{what}:: {name}", "   :members:", "   :show-inheritance:", ""]
        elif what == "function":
            out += [f".. autofunction:: {name}", ""]
        else:
            out += [f".. py:data:: {name}"]
            value = repr(obj)
            if len(value) <= VALUE_WIDTH and "\n" not in value:
                out += [f"   :value: {value}"]
            out += [""]
            doc = constant_doc(modname, name)
            out += ["   " + line if line else "" for line in (doc or "").splitlines()] + [""]
    for where, links in linked.items():
        out += [f"Also exported here, documented with :py:mod:`{where}`: " + ", ".join(links) + ".", ""]
    if pages:
        out += ["Its modules with a page of their own: " + ", ".join(pages) + ".", ""]
    for sub in subsections:
        out += module_rst(sub, level + 1)
    return out


def setup(app: Any) -> dict[str, Any]:
    """Register the ``api-module`` directive."""
    from docutils import nodes
    from docutils.statemachine import StringList
    from sphinx.util.docutils import SphinxDirective
    from sphinx.util.nodes import nested_parse_with_titles

    class ApiModule(SphinxDirective):
        """``.. api-module:: NAME``: the module's reference, generated from its ``__all__``."""

        required_arguments = 1

        def run(self) -> list[nodes.Node]:
            modname = self.arguments[0]
            for m in documented_modules():
                mod = sys.modules.get(m)
                if mod is not None and getattr(mod, "__file__", None):
                    self.env.note_dependency(mod.__file__)
            text = StringList(module_rst(modname), source=f"<api-module {modname}>")
            node = nodes.section()
            node.document = self.state.document
            nested_parse_with_titles(self.state, text, node)
            return node.children

    app.add_directive("api-module", ApiModule)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
