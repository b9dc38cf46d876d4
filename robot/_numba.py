"""numba, imported on first need, and the ``jit`` decorator of the compiled kernels.

The bottom of the compiled stack: :mod:`robot._kernels` and
:mod:`robot._ik_kernels` decorate their functions with :func:`jit`, and
:mod:`robot._jit` (the switch the rest of the library asks) reads
:func:`load_numba`.  Nothing here imports a kernel module, so the kernels and
the switch do not import each other.

``ROBOT_NUMBA=0`` in the environment, or a numba that is missing or fails to
import, means no numba: :func:`jit` then returns the function itself.

>>> jit(abs)(-2) if load_numba() is None else 2
2
"""

from __future__ import annotations

import os
from collections.abc import Callable
from types import ModuleType
from typing import Any, TypeVar

__all__ = ["jit", "load_numba"]

F = TypeVar("F", bound=Callable[..., Any])

_numba: ModuleType | None = None
_tried = False


def load_numba() -> ModuleType | None:
    """The numba module, or None without it (imported on the first call only)."""
    global _numba, _tried
    if not _tried:
        _tried = True
        if os.environ.get("ROBOT_NUMBA", "1") != "0":
            try:
                import numba

                _numba = numba
            except Exception:  # pragma: no cover - a missing or broken numba means the fallback
                _numba = None
    return _numba


def jit(fn: F) -> F:
    """``numba.njit(cache=True, nogil=True, error_model="numpy")`` when numba is there, else the function itself."""
    nb = load_numba()
    if nb is not None:
        return nb.njit(cache=True, nogil=True, error_model="numpy")(fn)  # type: ignore[no-any-return]
    return fn
