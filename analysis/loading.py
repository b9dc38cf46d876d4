"""Loading a model named on the command line.

``MODEL`` is ``package.module:attribute`` -- a :class:`cpn.Net`, a
:class:`cpn.Module`, or a function returning one (called with the
``--param name=value`` arguments, values read as Python literals) -- or a
path to a ``.py`` file (then ``path.py:attribute``, default ``net``), a
``.pnml`` file, or a CPN Tools ``.cpn`` file (``--param`` overrides its ``val``
declarations and initial markings: :func:`cpn.load_cpn`).

>>> parse_params(["n=3", "name='x'", "flag=True", "word=abc"])
{'n': 3, 'name': 'x', 'flag': True, 'word': 'abc'}
"""

from __future__ import annotations

import ast
import importlib
import inspect
import math
import sys
import importlib.util
import os
from collections.abc import Iterable
from typing import Any

import cpn
from cpn.errors import CPNError

__all__ = ["load_model", "parse_params", "params_for", "model_files", "ModelLoadError"]


class ModelLoadError(CPNError, ValueError):
    """A MODEL argument that names nothing loadable."""


#: the longest ``--param`` value read (a Python literal this long is not a parameter)
MAX_PARAM_LENGTH = 10_000

_LITERAL_START = tuple("0123456789+-.([{'\"")


def parse_params(items: Iterable[str], ml_text: bool = False) -> dict[str, Any]:
    """``["n=3", ...]`` -> ``{"n": 3}``.

    With ``ml_text=True`` (the parameters of a CPN Tools ``.cpn`` model) a value
    that is not a Python literal stays text, as CPN ML source (``1`(1,"a")``).

    A value is read as a Python literal; a bare word that is not one (``abc``,
    ``lost_ack``, ``/tmp/x``) stays a string.  A value that starts like a
    literal but is not one (``(``, ``1e``, ``'x``), a non-finite number
    (``1e400``), and a nesting or length no parameter has are
    :class:`ModelLoadError` naming the parameter and its value.

    >>> parse_params(["n=1e400"])
    Traceback (most recent call last):
    ...
    analysis.loading.ModelLoadError: --param n=1e400: the value is not a finite number
    """
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ModelLoadError(f"--param {_show(item)}: expected name=value")
        k, v = item.split("=", 1)
        k = k.strip()
        if not k.isidentifier():
            raise ModelLoadError(f"--param {_show(item)}: {_show(k)} is not a parameter name (expected an identifier)")
        if k in out:
            raise ModelLoadError(f"--param {_show(item)}: parameter {k!r} is given twice")
        out[k] = _param_value(k, v, ml_text)
    return out


def _show(text: str, width: int = 60) -> str:
    """*text* quoted, cut to about *width* characters for a message."""
    r = repr(text)
    return r if len(r) <= width else r[: width - 5] + "...'" + f" ({len(text)} characters)"


def _param_value(name: str, text: str, ml_text: bool = False) -> Any:
    where = f"--param {name}={text if len(text) <= 40 else text[:35] + '...'}"
    if len(text) > MAX_PARAM_LENGTH:
        raise ModelLoadError(f"{where}: the value has {len(text)} characters, more than {MAX_PARAM_LENGTH}")
    try:
        value = ast.literal_eval(text)
    except (MemoryError, RecursionError):
        raise ModelLoadError(f"{where}: the value is nested too deeply to be a parameter") from None
    except (ValueError, SyntaxError, TypeError) as e:
        stripped = text.strip()
        if ml_text and stripped:
            return text
        if not stripped or stripped.startswith(_LITERAL_START) or any(c in stripped for c in "()[]{}'\""):
            detail = str(e).split(" (<unknown>")[0]
            raise ModelLoadError(
                f"{where}: not a Python literal ({detail}); expected a number, True/False/None, a quoted "
                f"string ('...'), a tuple/list/dict of those, or a bare word"
            ) from None
        return text
    if not _finite(value):
        raise ModelLoadError(f"{where}: the value is not a finite number")
    return value


def _finite(value: Any) -> bool:
    """Whether no float or complex inside *value* is infinite or NaN (iteratively)."""
    stack = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, float):
            if not math.isfinite(v):
                return False
        elif isinstance(v, complex):
            if not (math.isfinite(v.real) and math.isfinite(v.imag)):
                return False
        elif isinstance(v, (tuple, list, set, frozenset)):
            stack.extend(v)
        elif isinstance(v, dict):
            stack.extend(v.keys())
            stack.extend(v.values())
    return True


def load_model(spec: str, params: dict[str, Any] | None = None) -> cpn.Net:
    """Load the net named by *spec* (see the module docstring).

    Every failure is a :class:`cpn.CPNError`: a malformed *spec*, a module or
    file that cannot be imported, and a model function that raises (or calls
    ``sys.exit``, or reads standard input) become :class:`ModelLoadError`
    naming *spec* and what went wrong.

    >>> load_model(".models")
    Traceback (most recent call last):
    ...
    analysis.loading.ModelLoadError: MODEL '.models': '.models' is not a module name (expected dotted identifiers, as in models.classic.philosophers:pt)
    """
    if not isinstance(spec, str) or not spec.strip():
        raise ModelLoadError(f"MODEL {spec!r} is empty; expected {_FORMS}")
    params = params or {}
    if spec.lower().endswith(".pnml"):
        from cpn import pnml  # type: ignore[attr-defined]

        if params:
            raise ModelLoadError(f"{spec}: a PNML file takes no --param")
        return pnml.load(spec)
    if spec.lower().endswith(".cpn"):
        from cpn import cpntools

        return _guarded(spec, lambda: cpntools.load(spec, **params), "loading it")
    path, _, attr = spec.partition(":")
    if path.endswith(".py") or os.sep in path or (os.altsep and os.altsep in path):
        if not os.path.isfile(path):
            what = "is not a file" if os.path.exists(path) else "does not exist"
            raise ModelLoadError(f"model file {path!r} {what}")
        name = "_cpn_model_" + os.path.splitext(os.path.basename(path))[0]
        s = importlib.util.spec_from_file_location(name, path)
        if s is None or s.loader is None:
            raise ModelLoadError(f"cannot import {path!r} as a Python file")
        module = importlib.util.module_from_spec(s)
        _guarded(spec, lambda: s.loader.exec_module(module), "importing it")  # type: ignore[union-attr]
    else:
        if not path or not all(part.isidentifier() for part in path.split(".")):
            raise ModelLoadError(
                f"MODEL {spec!r}: {path!r} is not a module name (expected dotted identifiers, "
                f"as in models.classic.philosophers:pt)"
            )
        try:
            module = _guarded(spec, lambda: importlib.import_module(path), "importing it")
        except ModelLoadError as e:
            if isinstance(e.__cause__, ImportError):
                raise ModelLoadError(f"cannot import module {path!r} named in {spec!r}: {e.__cause__}") from None
            raise
    attr = attr or "net"
    if not all(part.isidentifier() for part in attr.split(".")):
        raise ModelLoadError(f"MODEL {spec!r}: {attr!r} is not an attribute name (expected an identifier)")
    obj: Any = module
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ModelLoadError(f"module {path!r} has no attribute {attr!r}") from None
    if callable(obj) and not isinstance(obj, (cpn.Net, cpn.Module)):
        if not (inspect.isfunction(obj) or inspect.ismethod(obj)):
            raise ModelLoadError(
                f"MODEL {spec!r} is {type(obj).__name__} {obj!r}, not a model: expected a cpn.Net, a "
                f"cpn.Module or a Python function returning one"
            )
        try:
            inspect.signature(obj).bind(**params)
        except TypeError as e:
            raise ModelLoadError(f"{spec}: cannot call it with parameters {params}: {e}") from None
        obj = _guarded(spec, lambda: obj(**params), f"calling it with parameters {params}" if params else "calling it")
    elif params:
        raise ModelLoadError(f"{spec} is not a function; it takes no --param")
    if isinstance(obj, cpn.Module):
        obj = cpn.Net(obj)
    if not isinstance(obj, cpn.Net):
        raise ModelLoadError(f"{spec} gave {type(obj).__name__}, expected a cpn.Net or cpn.Module")
    return obj


def params_for(spec: str, items: Iterable[str]) -> dict[str, Any]:
    """The ``--param`` values for the model *spec* (CPN ML text allowed for a ``.cpn`` file)."""
    return parse_params(items, ml_text=spec.lower().endswith(".cpn"))


def model_files(spec: str) -> list[str]:
    """The files *spec* reads (a ``.py``, ``.pnml`` or ``.cpn`` path), which no output may overwrite.

    >>> model_files("models/x.py:net"), model_files("net.pnml"), model_files("models.classic:x")
    (['models/x.py'], ['net.pnml'], [])
    """
    if spec.lower().endswith((".pnml", ".cpn")):
        return [spec]
    path = spec.partition(":")[0]
    if path.endswith(".py") or os.sep in path or (os.altsep and os.altsep in path):
        return [path]
    return []


_FORMS = "package.module:attribute, file.py[:attribute], file.pnml or file.cpn"


def _guarded(spec: str, run: Any, doing: str) -> Any:
    """``run()``, with what the model's own code raises turned into :class:`ModelLoadError`.

    The project's errors pass unchanged (they name the element already).
    ``sys.exit`` and reading standard input are refused: a model is built,
    not run.  The message names the innermost frame of the model's code.
    """
    saved_stdin = sys.stdin
    try:
        sys.stdin = _NoInput()
        return run()
    except CPNError:
        raise
    except (Exception, SystemExit) as e:  # noqa: BLE001 -- reported with the model's name and location
        where = _origin(e)
        if isinstance(e, SystemExit):
            what = f"called sys.exit({e.code!r})"
        else:
            what = f"raised {type(e).__name__}: {e}"
        raise ModelLoadError(f"MODEL {spec!r}: {doing} {what}{where}") from e
    finally:
        sys.stdin = saved_stdin


def _origin(e: BaseException) -> str:
    """`` (at file:line)`` of the innermost traceback frame outside this module."""
    tb = e.__traceback__
    last = None
    while tb is not None:
        if tb.tb_frame.f_code.co_filename != __file__ and "importlib" not in tb.tb_frame.f_code.co_filename:
            last = tb
        tb = tb.tb_next
    if last is None:
        return ""
    return f" (at {last.tb_frame.f_code.co_filename}:{last.tb_lineno})"


class _NoInput:
    """Standard input while a model loads: reading it is an error, not a wait."""

    def _refuse(self, *args: Any) -> str:
        raise EOFError("a model may not read standard input while it is loaded")

    read = readline = _refuse
    closed = False

    def readlines(self, *args: Any) -> list[str]:
        raise EOFError("a model may not read standard input while it is loaded")

    def fileno(self) -> int:
        raise OSError("standard input is closed while a model is loaded")

    def isatty(self) -> bool:
        return False

    def __iter__(self) -> Any:
        return iter(())
