"""The front door of exploration, :func:`state_space`: it picks the backend.

``backend="compiled"`` unfolds a net with finite colour sets and explores it
in machine code (:mod:`analysis.explore.compiled`); ``"python"`` runs the
one breadth-first explorer; ``reduce=`` hands the run to :mod:`analysis.reduce`.

:func:`state_space` explores breadth-first from ``net.initial_state`` with
the one explorer, :class:`analysis.explore.bfs.BreadthFirst`, which knows the
net only through the transition-system protocol (``successor_keys``, with
time condensation and the branching options) and the states only through
:class:`analysis.explore.store.StateStore`.  Nodes are markings (with model time for
timed nets), numbered from 1 in the order found; arcs are binding elements,
numbered from 1, so two binding elements leading to the same marking are two
arcs (CPN Tools' count).

Stop options (``max_nodes``, ``max_arcs``, ``max_seconds``, ``stop``) and
Ctrl-C give a *Partial* space, never an exception.  A Partial space keeps one
invariant: nodes ``1 .. ss.num_expanded`` are fully expanded (all their arcs
are stored) and the later nodes have no out arcs stored at all.  A node whose
expansion was cut by a limit is rolled back (its arcs and the nodes only it
found are dropped), so ``max_nodes`` / ``max_arcs`` are never exceeded.

>>> import cpn
>>> PH = cpn.colours.index("PH", 1, 3)
>>> p = cpn.var("p", PH)
>>> top = cpn.Module("Phil")
>>> think = top.place("Think", PH, init=PH.all())
>>> eat = top.place("Eat", PH)
>>> sticks = top.place("Sticks", PH, init=PH.all())
>>> take = top.transition("Take"); put = top.transition("Put")
>>> _ = top.arc(think, take, p); _ = top.arc(take, eat, p)
>>> _ = top.arc(sticks, take, lambda p: cpn.ms(p, PH.succ(p)))
>>> _ = top.arc(eat, put, p); _ = top.arc(put, think, p)
>>> _ = top.arc(put, sticks, lambda p: cpn.ms(p, PH.succ(p)))
>>> ss = state_space(cpn.Net(top))
>>> ss.status, ss.num_nodes, ss.num_arcs
('Full', 4, 6)
>>> ss.out_arcs(1), ss.successors(1)
([1, 2, 3], [2, 3, 4])
>>> ss.arc(1)
(1, 2, (Phil'Take 1, <p=ph(1)>))
>>> ss.path_to(3)
[(Phil'Take 1, <p=ph(2)>)]
>>> state_space(ss.net, max_nodes=2).status
'Partial'
"""

from __future__ import annotations

import time as _time
from array import array
from collections.abc import Callable
from typing import Any

import cpn
from cpn import BindingElement, State

from .bfs import BreadthFirst, check_limits
from .statespace import StateSpace

__all__ = ["state_space", "BACKENDS"]


#: the values of ``state_space(..., backend=)``: ``"auto"`` picks ``"compiled"`` when the net allows it
BACKENDS = ("auto", "python", "compiled")


def state_space(
    net: cpn.Net,
    *,
    max_nodes: int | None = None,
    max_arcs: int | None = None,
    max_seconds: float | None = None,
    stop: Callable[[State], bool] | None = None,
    branching: int | Callable[[BindingElement], bool] | None = None,
    condense: bool = False,
    progress: bool | None = None,
    backend: str = "auto",
    reduce: Any = None,
) -> StateSpace:
    """Explore the state space of *net* breadth-first.

    Parameters
    ----------
    net : cpn.Net
    max_nodes, max_arcs : int, optional
        Stop before storing more nodes / arcs than this (CPN Tools' stop options).
    max_seconds : float, optional
        Stop after this much wall-clock time.
    stop : callable, optional
        ``stop(state) -> bool``; exploration stops once a node satisfying it is
        found (the node is kept; the node being expanded is finished).
    branching : int or callable, optional
        An ``int`` *k*: at most *k* binding elements of each transition
        instance per node (the first found).  A callable: only binding
        elements for which it returns true.  Dropping any makes the space
        Partial (``stop_reason == "branching"`` unless another stop came first).
    condense : bool
        Timed nets: apply ``net.condense`` to every state (time-equivalence).
    progress : bool, optional
        ``None`` shows a tqdm bar only once the run takes more than 1.5 s,
        and only when stderr is a terminal; ``True`` always, ``False`` never.
    backend : ``"auto"``, ``"python"`` or ``"compiled"``
        ``"compiled"`` unfolds a net with finite colour sets to integer
        vectors and explores it in machine code (:mod:`analysis.explore.compiled`);
        ``"python"`` runs the generated per-net Python code and handles any
        net; ``"auto"`` (default) takes the compiled backend when it applies
        (``ss.backend`` says which ran, ``ss.backend_note`` why not the
        compiled one).  Both give the same nodes, numbered alike, and the
        same arcs.

    Returns
    -------
    StateSpace
    """
    # Long by design: half of it is the docstring of the public entry point.
    check_limits(max_nodes, max_arcs, max_seconds, branching)
    if backend not in BACKENDS:
        raise cpn.errors.CPNError(f"backend must be one of {', '.join(map(repr, BACKENDS))}, got {backend!r}")
    if reduce is not None:
        from ..reduce import reduced_state_space

        return reduced_state_space(net, reduce, max_nodes=max_nodes, max_arcs=max_arcs, max_seconds=max_seconds,
                                   stop=stop, branching=branching, condense=condense, progress=progress,
                                   backend=backend)
    note = None
    if backend != "python":
        from . import compiled

        note = compiled.why_not(net, stop=stop, branching=branching, condense=condense)
        unfolding = None
        if note is None:
            from cpn.unfold import NotUnfoldable, unfold

            try:
                unfolding = unfold(net)
            except NotUnfoldable as e:
                note = str(e)
        if note is None:
            from .compiled.explore import CountOverflow

            try:
                return compiled.compiled_state_space(net, unfolding, max_nodes=max_nodes, max_arcs=max_arcs,
                                                     max_seconds=max_seconds, progress=progress)
            except CountOverflow as e:
                if backend == "compiled":
                    raise
                note = str(e)
        if backend == "compiled":
            raise cpn.errors.CPNError(f"backend='compiled' cannot explore net {getattr(net, 'name', net)!r}: {note}")
    t0 = _time.perf_counter()
    bfs = BreadthFirst(net, condense=condense, branching=branching)
    stop_reason = bfs.run(max_nodes=max_nodes, max_arcs=max_arcs, max_seconds=max_seconds, stop=stop,
                          progress=progress)
    status = "Full" if stop_reason is None else "Partial"
    out_start = bfs.out_start if len(bfs.store) else array("i", [0])
    parent_arc = bfs.parent_arc if len(bfs.store) else array("i", [0])
    ss = StateSpace(net, bfs.store, bfs.arcs, out_start, parent_arc, status, stop_reason,
                    _time.perf_counter() - t0, bfs.condense, frozenset(bfs.cut_nodes))
    ss.backend_note = note
    return ss
