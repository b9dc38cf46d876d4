"""The transition-system protocol: what explorers need of a model.

This is the first of the three exploration layers (transition system ->
state store -> explorer), in the manner of LTSmin's PINS interface and
Stateright's ``Model``: the model says what its initial state is, what the
successors of a state are, which places each transition reads and writes,
and how a state is written as canonical bytes.  :class:`cpn.Net`
implements it; reductions and other wrappers implement it too (by
delegating to a net), and explorers (:class:`analysis.explore.bfs.BreadthFirst`)
and partition workers use nothing else.

Successors are given in a state store's terms: a state is a **key**, the
tuple of its places' multiset ids in the store followed by the model time,
and the system interns the multisets it produces through the store's
per-place tables (``store.tables[p].intern(multiset)`` and
``store.interners[p](counts, hash)``).  A **label** is the pair
``(transition instance, values)``, equal to (and hashing like) the
:class:`cpn.BindingElement` it stands for.

>>> import cpn
>>> from models.classic.philosophers import coloured
>>> isinstance(coloured(3), TransitionSystem)
True
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

from .state import PlaceInstance, State, TransitionInstance

__all__ = ["TransitionSystem"]


@runtime_checkable
class TransitionSystem(Protocol):
    """A model as explorers see it.

    Attributes
    ----------
    name : str
        For reports and progress lines.
    places : sequence of PlaceInstance
        The slots of a state, in order (a key has one id per place).
    transitions : sequence of TransitionInstance
        Each with ``reads`` and ``writes``: the place indices it reads
        (input and inhibitor arcs) and may change (LTSmin's dependency
        matrix, for partial-order reduction and incremental enabling).
    is_timed : bool
        Whether states carry a model time that successors may advance.
    initial_state : State
    """

    name: str
    places: Sequence[PlaceInstance]
    transitions: Sequence[TransitionInstance]
    is_timed: bool
    initial_state: State

    def successor_keys(self, marking: tuple, key: tuple, store: Any,
                       condense: bool = False) -> list[tuple[tuple, tuple]]:
        """The ``(label, successor key)`` pairs of the state *key* whose
        marking (canonical multisets of *store*) is *marking*, in a fixed
        order; condensed (:meth:`condense`) when *condense*."""
        ...

    def successors(self, state: State) -> list[tuple[Any, State]]:
        """The ``(binding element, successor state)`` pairs of *state*."""
        ...

    def condense(self, state: State) -> State:
        """Time condensation of *state* (the state itself for untimed systems)."""
        ...

    def encode(self, state: State) -> bytes:
        """The canonical bytes of *state* (:func:`cpn.encoding.encode_state`)."""
        ...
