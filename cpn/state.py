"""States (markings with model time) and binding elements.

A :class:`State` is a tuple of multisets, one per place instance (indexed as
in :attr:`cpn.Net.places`), plus the model time.  It is immutable and
hashable; since every place has an entry, an empty place and an absent place
are the same marking.

A :class:`BindingElement` is a transition instance with a binding of its
variables.
"""

from __future__ import annotations

from operator import itemgetter as _itemgetter
from typing import Any, NamedTuple

from .colours import show_value

__all__ = ["State", "BindingElement", "TransitionInstance", "PlaceInstance"]


class State(tuple):
    """A marking (tuple of multisets, one per place instance) and the model time.

    A ``(marking, time)`` tuple underneath, so hashing and equality run in C.
    """

    __slots__ = ()

    def __new__(cls, marking: tuple, time: Any = 0) -> "State":
        return tuple.__new__(cls, (marking, time))

    marking = property(_itemgetter(0), doc="The tuple of multisets, indexed by place instance.")
    time = property(_itemgetter(1), doc="The model time (0 for an untimed net).")

    def replace(self, marking: tuple | None = None, time: Any = None) -> "State":
        """A copy with the marking and/or time replaced (the functional update)."""
        return State(self[0] if marking is None else marking, self[1] if time is None else time)

    def __reduce__(self) -> Any:
        return (State, (self[0], self[1]))

    def __repr__(self) -> str:
        parts = [f"{i}: {m!r}" for i, m in enumerate(self[0]) if m]
        t = f" @{self[1]}" if self[1] else ""
        return "State(" + ", ".join(parts) + ")" + t


class PlaceInstance(NamedTuple):
    """A place instance of the flat net."""

    index: int
    name: str
    colour_set: Any
    module: str
    instance: int
    members: tuple[str, ...]

    @property
    def timed(self) -> bool:
        return self.colour_set.timed

    def __repr__(self) -> str:
        return f"<place instance {self.name} : {self.colour_set.name}>"


class TransitionInstance:
    """A transition instance of the flat net (hashes by identity: one per net)."""

    __slots__ = ("index", "name", "module", "instance", "priority", "variables", "reads", "writes", "colour_sets")

    def __init__(self, index: int, name: str, module: str, instance: int, priority: int,
                 variables: tuple[str, ...], reads: frozenset, writes: frozenset) -> None:
        self.index = index
        self.name = name
        self.module = module
        self.instance = instance
        self.priority = priority
        self.variables = variables
        self.reads = reads
        self.writes = writes
        self.colour_sets: tuple = (None,) * len(variables)

    @property
    def label(self) -> str:
        """The name without the instance number, as in ``Module'Trans``."""
        return self.name.rsplit(" ", 1)[0]

    def __repr__(self) -> str:
        return self.name

    def __reduce__(self) -> Any:
        raise TypeError(
            "a TransitionInstance belongs to one compiled net; send its index "
            f"({self.index}) and rebuild the net instead of pickling it"
        )


class BindingElement(NamedTuple):
    """A transition instance and the values of its variables.

    ``values`` follows the order of ``transition.variables``; :attr:`binding`
    gives them as a dict.  Printed as CPN Tools does:
    ``(Top'Take 1, <p=ph(1)>)``.
    """

    transition: TransitionInstance
    values: tuple

    @property
    def binding(self) -> dict[str, Any]:
        return dict(zip(self.transition.variables, self.values))

    def __getitem__(self, key: Any) -> Any:  # type: ignore[override]
        if isinstance(key, str):
            return self.binding[key]
        return tuple.__getitem__(self, key)

    def __repr__(self) -> str:
        t = self.transition
        inner = ",".join(
            f"{k}={cs.show(v) if cs is not None else _show(v)}"
            for k, v, cs in zip(t.variables, self.values, t.colour_sets)
        )
        return f"({self.transition.name}, <{inner}>)"


def _show(v: Any) -> str:
    return show_value(v)
