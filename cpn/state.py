"""States (markings with model time) and binding elements.

A :class:`State` is a tuple of multisets, one per place instance (indexed as
in :attr:`cpn.Net.places`), plus the model time.  It is immutable and
hashable; since every place has an entry, an empty place and an absent place
are the same marking.

A :class:`BindingElement` is a transition instance with a binding of its
variables.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from .colours import show_value

__all__ = ["State", "BindingElement", "TransitionInstance", "PlaceInstance"]


class State:
    """A marking (tuple of multisets, one per place instance) and the model time."""

    __slots__ = ("marking", "time", "_h")

    def __init__(self, marking: tuple, time: Any = 0) -> None:
        self.marking = marking
        self.time = time
        self._h: int | None = None

    def __getitem__(self, i: int) -> Any:
        return self.marking[i]

    def __len__(self) -> int:
        return len(self.marking)

    def __iter__(self):
        return iter(self.marking)

    def __hash__(self) -> int:
        h = self._h
        if h is None:
            h = self._h = hash((self.marking, self.time))
        return h

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, State):
            return NotImplemented
        return self.time == other.time and self.marking == other.marking

    def replace(self, marking: tuple | None = None, time: Any = None) -> "State":
        """A copy with the marking and/or time replaced (the functional update)."""
        return State(self.marking if marking is None else marking, self.time if time is None else time)

    def __reduce__(self) -> Any:
        return (State, (self.marking, self.time))

    def __repr__(self) -> str:
        parts = [f"{i}: {m!r}" for i, m in enumerate(self.marking) if m]
        t = f" @{self.time}" if self.time else ""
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
