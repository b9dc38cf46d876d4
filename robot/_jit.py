"""numba, when it is there: the switch between compiled kernels and the numpy code.

numba is a dependency of the project (``pyproject.toml``), but :mod:`robot`
must keep working where it cannot be installed, and ``import robot`` must not
pay for it (importing numba takes a third of a second and pulls in scipy).
So nothing here imports numba until a kernel is first needed:

* :func:`kernels` imports :mod:`robot._kernels` (and :func:`ik_kernels`
  :mod:`robot._ik_kernels`) on first use; with numba their
  functions are compiled then (``cache=True``: later processes load the
  machine code from ``__pycache__``), and ``fkine``/``jacob0`` of stacks, the
  closed-form IK and ``ikine_LM`` run in them;
* without numba (or if it fails to import), or with the environment variable
  ``ROBOT_NUMBA=0``, :func:`compiled` is False: ``fkine`` and ``jacob0`` use
  their numpy versions (the same results, a few times slower), and the closed
  forms and ``ikine_LM`` run the very same kernel functions as plain Python
  (the same algorithm and results: the closed forms 2 to 3 times slower for
  one pose and about 20 times for a stack, LM about a hundred times).  Nothing
  fails to import.

The decorator and the numba import itself live one floor down, in
:mod:`robot._numba`, which the kernel modules import: so this switch imports
the kernels and they do not import it back.

>>> isinstance(compiled(), bool)
True
"""

from __future__ import annotations

from types import ModuleType

from ._numba import jit, load_numba

__all__ = ["compiled", "ik_kernels", "jit", "kernels"]

_kernels: ModuleType | None = None
_ik_kernels: ModuleType | None = None


def kernels() -> ModuleType:
    """The module :mod:`robot._kernels` (FK, Jacobian, LM; compiled when numba is there), imported on first call."""
    global _kernels
    if _kernels is None:
        from . import _kernels as k

        _kernels = k
    return _kernels


def ik_kernels() -> ModuleType:
    """The module :mod:`robot._ik_kernels` (the closed-form IK), imported on first call."""
    global _ik_kernels
    if _ik_kernels is None:
        from . import _ik_kernels as k

        _ik_kernels = k
    return _ik_kernels


def compiled() -> bool:
    """True when the kernels are compiled by numba (imports numba on the first call)."""
    return load_numba() is not None
