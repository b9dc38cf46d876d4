"""The API reference (``docs/api/``, built by Sphinx) documents every public name (issue 18 item 7).

The public names are the ``__all__`` of each module the reference documents (the front doors
``cpn``, ``analysis``, ``robot``, ``models``, the rooms of ``analysis`` and the modules those
export, :func:`apiref.documented_modules`; a package without ``__all__``, such as ``models``,
stands for its public submodules) and the ``__all__`` of every module their classes and functions
come from (``cpn.net``, ``analysis.explore.statespace``, ...).

The rule each name's documentation follows, as autodoc reads it:

* a module: a non-empty module docstring;
* a class or exception: a non-empty docstring of its own (not inherited, and not the
  ``Name(field, ...)`` line that ``dataclasses`` and ``NamedTuple`` write for a class without one);
* a function: a non-empty docstring;
* any other value (a constant, a colour set, a formula): a ``#:`` doc comment on the line(s)
  before its assignment (or ``#:`` after it on the same line) in the module that assigns it, which
  is what autodoc shows for it; a mention in the module docstring does not count.

Names that miss their documentation in files being edited elsewhere are listed in
:data:`PENDING` (``"module: name"``); :func:`test_pending_is_listed` prints them in every run's
summary (as a skip reason), and a pending name that has gained its documentation fails the test
until it leaves the set.

The full build (``python -m sphinx -b html -W --keep-going docs docs/_build/html``) takes about a
minute of CPU here, so :func:`test_build_lists_every_name` is marked slow; it checks the build's
``objects.inv``. The default suite checks the rule above and that the pages the build would write
have an entry for every name (:func:`apiref.module_rst`, without running Sphinx).
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import subprocess
import sys
import types
from pathlib import Path

import pytest

pytest.importorskip("sphinx", reason="the API reference needs Sphinx: pip install -e '.[docs]' (also in '.[dev]')")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))
import apiref  # noqa: E402  (docs/_ext/apiref.py: the pages' rule)

#: ``"module: name"`` whose documentation is missing in files that other work is editing now
#: (``cpn/compiler.py``, ``cpn/simulator.py``, ``cpn/unfold.py``, ``robot/``, ``analysis/logic/``);
#: empty it as they gain their docstrings / ``#:`` comments
PENDING: set[str] = set()


def own_doc(obj: object) -> str | None:
    """The documentation *obj* itself carries, by the rule of the module docstring (None for a constant)."""
    if isinstance(obj, types.ModuleType):
        return obj.__doc__
    if inspect.isclass(obj):
        doc = obj.__dict__.get("__doc__")
        if isinstance(doc, str) and _generated_class_doc(obj, doc):
            return None
        return doc if isinstance(doc, str) else None
    if inspect.isroutine(obj):
        return inspect.getdoc(obj)
    return None


def _generated_class_doc(cls: type, doc: str) -> bool:
    """Whether *doc* is the ``Name(field, ...)`` line a dataclass or NamedTuple gets when it has none."""
    if not (dataclasses.is_dataclass(cls) or (issubclass(cls, tuple) and hasattr(cls, "_fields"))):
        return False
    return doc.startswith(f"{cls.__name__}(") and doc.rstrip().endswith(")") and "\n" not in doc.strip()


def checked_modules() -> list[str]:
    """The documented modules, then the modules (with an ``__all__``) their classes and functions come from."""
    out = list(apiref.documented_modules())
    i = 0
    while i < len(out):
        module = importlib.import_module(out[i])
        for name in apiref.public_names(module):
            obj = apiref.member(module, name)
            origin = getattr(obj, "__module__", None) if (inspect.isclass(obj) or inspect.isroutine(obj)) else None
            if (isinstance(origin, str) and origin.split(".")[0] in apiref.PACKAGES and origin not in out
                    and hasattr(importlib.import_module(origin), "__all__")):
                out.append(origin)
        i += 1
    return out


def undocumented() -> set[str]:
    """``"module: name"`` of every public name that breaks the rule."""
    out = set()
    for modname in checked_modules():
        module = importlib.import_module(modname)
        if not (module.__doc__ or "").strip():
            out.add(f"{modname}: (module docstring)")
        for name in apiref.public_names(module):
            obj = apiref.member(module, name)
            if apiref.kind(obj) == "data":
                doc = apiref.constant_doc(modname, name)
            else:
                doc = own_doc(obj)
            if not (doc or "").strip():
                out.add(f"{modname}: {name}")
    return out


def test_every_public_name_is_documented():
    missing = undocumented()
    new = sorted(missing - PENDING)
    assert not new, f"{len(new)} public names without documentation (see this test's docstring for the rule):\n" + "\n".join(new)
    done = sorted(PENDING - missing)
    assert not done, "documented now; remove from PENDING:\n" + "\n".join(done)


def test_pending_is_listed():
    if PENDING:
        pytest.skip(f"PENDING, {len(PENDING)} public names still without documentation: " + ", ".join(sorted(PENDING)))


def expected_entries() -> dict[str, str]:
    """``object name in the reference -> "module: name"`` for every public name of the documented modules."""
    out = {}
    for modname in apiref.documented_modules():
        module = importlib.import_module(modname)
        for name in apiref.public_names(module):
            where = apiref.home(modname, name)
            full = where if apiref.kind(apiref.member(module, name)) == "module" else f"{where}.{name}"
            out.setdefault(full, f"{modname}: {name}")
    return out


def test_pages_have_an_entry_for_every_name():
    written = {}
    for page in apiref.PAGES:
        text = "\n".join(apiref.module_rst(page))
        for modname in apiref.sections(page):
            written[modname] = text
    for full, origin in expected_entries().items():
        modname, _, name = full.rpartition(".")
        if full in written:  # a module: a page or a section of one
            continue
        text = written[modname]
        assert (f":: {name}\n" in text + "\n") or (f".. py:data:: {name}\n" in text), f"{origin}: no entry for {full}"


def test_homes_prefer_the_front_door():
    assert apiref.home("analysis.explore", "StateSpace") == "analysis"
    assert apiref.home("analysis.explore.partitioned", "PartitionWorker") == "analysis.explore.partitioned"
    assert apiref.home("robot.transforms", "rotx") == "robot"


@pytest.mark.slow
def test_build_lists_every_name(tmp_path):
    from sphinx.util.inventory import InventoryFile

    out = tmp_path / "html"
    run = subprocess.run([sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going", "-q",
                          str(ROOT / "docs"), str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    with open(out / "objects.inv", "rb") as f:
        inventory = InventoryFile.load(f, "", lambda base, uri: uri)
    names = {name for objects in inventory.data.values() for name in objects} if hasattr(inventory, "data") \
        else {name for objects in inventory.values() for name in objects}
    missing = sorted(f"{origin} (as {full})" for full, origin in expected_entries().items() if full not in names)
    assert not missing, "not in the built reference:\n" + "\n".join(missing)
