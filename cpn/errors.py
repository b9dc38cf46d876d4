"""The exceptions of the engine.

One root, :class:`CPNError`; every subclass also derives from the natural
builtin (``ValueError``, ``TypeError``, ``KeyError``) so ``except ValueError``
keeps working.  Messages name the model element, the offending value and what
was expected.

>>> try:
...     raise ColourError("place 'Top'P 1': token 7 is not in colour set PH")
... except ValueError as e:
...     print(e)
place 'Top'P 1': token 7 is not in colour set PH
"""

from __future__ import annotations

__all__ = [
    "CPNError",
    "ColourError",
    "MultiSetError",
    "ModelError",
    "InscriptionError",
    "HierarchyError",
    "NotEnabledError",
    "UnknownElementError",
]


class CPNError(Exception):
    """Root of every error raised by :mod:`cpn`."""


class ColourError(CPNError, ValueError):
    """A value outside its colour set, or a malformed colour set."""


class MultiSetError(CPNError, ValueError):
    """An impossible multiset operation (e.g. subtracting what is not included)."""


class ModelError(CPNError, ValueError):
    """A net that is ill-formed: duplicate names, bad arcs, bad declarations."""


class InscriptionError(ModelError):
    """An inscription (arc expression, guard, code segment, delay) that cannot be used.

    Raised for unbound variables, unknown parameter names and inscriptions
    that fail when evaluated; the message names the transition.
    """


class HierarchyError(ModelError):
    """A hierarchy problem: port without socket, socket of another colour set,
    a module that contains itself."""


class NotEnabledError(CPNError, ValueError):
    """A binding element fired in a state where it is not enabled."""


class UnknownElementError(CPNError, KeyError):
    """A place or transition name that the net does not have."""

    def __str__(self) -> str:  # KeyError quotes its message; we do not
        return str(self.args[0]) if self.args else ""
