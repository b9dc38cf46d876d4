"""Breadth-first exploration: the one explorer of state spaces.

:class:`BreadthFirst` knows the model only through the transition-system
protocol (:class:`cpn.system.TransitionSystem`: ``initial_state``,
``successor_keys``, ``condense``) and the states only through the public API
of :class:`analysis.explore.store.StateStore`.  It runs in two modes:

* **one process** (:meth:`BreadthFirst.run`, what :func:`analysis.state_space`
  calls): every successor is stored here, nodes and arcs are numbered from 1
  in the order found, and the stop options (nodes, arcs, seconds, a
  predicate) and Ctrl-C end the run at a node boundary;
* **one partition of many** (:meth:`BreadthFirst.expand_level`, what every
  worker of :mod:`analysis.explore.partitioned` calls): the current level is expanded,
  successors the partition owns are stored (they form the next level) and the
  others go to per-partition out-boxes; :meth:`BreadthFirst.receive`,
  :meth:`BreadthFirst.commit` and :meth:`BreadthFirst.abort` finish the round.

Both modes take successors from one place, :meth:`BreadthFirst.successors`
(the system's ``successor_keys``, with time condensation and the branching
options applied), so they explore the same graph; without either option,
:meth:`BreadthFirst.run` makes that same call itself.

>>> import cpn
>>> from models.classic.philosophers import coloured
>>> bfs = BreadthFirst(coloured(3))
>>> bfs.run(), len(bfs.store), len(bfs.arcs)
(None, 14, 27)
"""

from __future__ import annotations

import gc
import sys
import time as _time
from array import array
from collections.abc import Callable
from typing import Any

import cpn
from cpn import BindingElement, State

from .store import ArcStore, StateStore

__all__ = ["BreadthFirst", "check_limits"]

_PROGRESS_AFTER = 1.5  # seconds before an automatic progress bar appears


def check_limits(max_nodes: Any = None, max_arcs: Any = None, max_seconds: Any = None,
                 branching: Any = None) -> None:
    """Raise a :class:`cpn.CPNError` naming the first bad stop or branching option."""
    for name, val in (("max_nodes", max_nodes), ("max_arcs", max_arcs)):
        if val is not None and (not isinstance(val, int) or isinstance(val, bool) or val < 0):
            raise cpn.errors.CPNError(f"{name} must be a non-negative int or None, got {val!r}")
    if max_seconds is not None and (isinstance(max_seconds, bool) or not isinstance(max_seconds, (int, float))
                                    or not max_seconds >= 0):
        raise cpn.errors.CPNError(f"max_seconds must be a non-negative number or None, got {max_seconds!r}")
    if branching is not None and not callable(branching) and (
            not isinstance(branching, int) or isinstance(branching, bool) or branching < 1):
        raise cpn.errors.CPNError(f"branching must be a positive int or a predicate, got {branching!r}")


class BreadthFirst:
    """Breadth-first exploration of a transition system into a state store.

    Parameters
    ----------
    system:
        The model (a :class:`cpn.Net`, or anything with its
        transition-system methods).
    store:
        Where states go (default: a new :meth:`StateStore.for_net`).
    condense:
        Timed systems: condense every state (time-equivalence).
    branching:
        An ``int`` *k*: at most *k* binding elements of each transition
        instance per node (the first found); a callable: only the binding
        elements for which it returns true.

    Attributes
    ----------
    store : StateStore
    arcs : ArcStore
        The arcs (one-process mode).
    out_start : array
        Node *k*'s out arcs are the 0-based positions ``out_start[k] ..
        out_start[k+1]-1``; ``len(out_start) - 2`` nodes are expanded.
    parent_arc : array
        The arc (from 1) that found node *k* (0 for node 1): shortest paths.
    cut_nodes : set of int
        Expanded nodes whose binding elements a branching option dropped.
    """

    def __init__(self, system: Any, store: StateStore | None = None, *, condense: bool = False,
                 branching: int | Callable[[BindingElement], bool] | None = None) -> None:
        self.system = system
        self.store = store if store is not None else StateStore.for_net(system)
        self.condense = bool(condense and system.is_timed)
        self.branching = branching
        self.arcs = ArcStore()
        self.out_start = array("i", [0, 0])
        self.parent_arc = array("i", [0, 0])
        self.cut_nodes: set[int] = set()
        # partition mode: committed levels and the current round
        self.level_start = [0]  # level L is nodes level_start[L]+1 .. level_start[L+1]
        self._expanded = 0      # nodes expanded in committed rounds
        self._round: dict[str, Any] = {}
        self._begin()

    # -- the one successor step ---------------------------------------------
    def initial_key(self) -> tuple:
        """The key of the initial state (condensed if asked), interned in the store."""
        s0 = self.system.initial_state
        if self.condense:
            s0 = self.system.condense(s0)
        return self.store.key(s0, add=True)  # type: ignore[return-value]

    def successors(self, n: int) -> list[tuple[tuple, tuple]]:
        """Node *n*'s successors as ``((transition, values), key)`` pairs, the
        branching option applied (a node losing some is added to :attr:`cut_nodes`)."""
        store = self.store
        key = store.key_of(n)
        if self.condense:
            out = self.system.successor_keys(store.marking(key), key, store, condense=True)
        else:
            out = self.system.successor_keys(store.marking(key), key, store)
        if self.branching is not None:
            kept = _branch(out, self.branching)
            if len(kept) != len(out):
                self.cut_nodes.add(n)
            out = kept
        return out

    @property
    def num_expanded(self) -> int:
        return len(self.out_start) - 2

    # -- one process ----------------------------------------------------------
    def run(self, *, max_nodes: int | None = None, max_arcs: int | None = None,
            max_seconds: float | None = None, stop: Callable[[State], bool] | None = None,
            progress: bool | None = None) -> str | None:
        """Explore until done or a stop option holds; returns the stop reason
        (``None`` when the space is complete, else ``"max_nodes"``,
        ``"max_arcs"``, ``"max_seconds"``, ``"predicate"`` or ``"interrupted"``).

        Nodes ``1 .. num_expanded`` are fully expanded and the later nodes have
        no out arcs stored: a node whose expansion was cut by a limit or
        Ctrl-C is rolled back (its arcs and the nodes only it found are
        dropped), so ``max_nodes`` / ``max_arcs`` are never exceeded.
        """
        # Long by design: the explorer's hot loop: inlined so that a state costs no extra calls.
        t0 = _time.perf_counter()
        store = self.store
        if len(store) == 0:
            if max_nodes == 0:
                return "max_nodes"
            store.add(self.initial_key())
            if stop is not None and stop(store.state_of(1)):
                return "predicate"
        arcs = self.arcs
        out_start, parent_arc = self.out_start, self.parent_arc
        node, add, state = store.node_lookup(), store.add, store.state
        intern = arcs.intern
        ids_get = arcs._ids.get
        dst = arcs.dst
        # a node's sources go in at once when it is done (one extend, not an append per arc)
        src_ext, dst_app, bid_app = arcs.src.extend, dst.append, arcs.bid.append
        one = array("i", [0])
        par_app = parent_arc.append
        successors = self.successors
        # without branching or condensation, successors() is the system's own call: made here
        direct = self.branching is None and not self.condense and type(self).successors is BreadthFirst.successors
        successor_keys, key_of, marking = self.system.successor_keys, store.key_of, store.marking
        limit_nodes = max_nodes if max_nodes is not None else -1
        limit_arcs = max_arcs if max_arcs is not None else -1
        deadline = t0 + max_seconds if max_seconds is not None else None
        bar = None
        timed = bool(getattr(self.system, "is_timed", False))
        show_after = _progress_start(progress, t0)
        next_tick = 0
        k = len(out_start) - 1  # the next node to expand
        cur = k - 1             # the node whose expansion began last (finished once out_start has its end)
        count = len(store)      # the nodes stored
        nodes_before = count
        elems_before = len(arcs.elements)
        stop_reason: str | None = None
        # States are acyclic data; the cyclic collector would only rescan the
        # growing store again and again (about a third of the run time).
        gc_was_enabled = gc.isenabled()
        gc.disable()
        try:
            while k <= count:
                nodes_before = count
                elems_before = len(arcs.elements)
                cur = k  # last: an interruption before this line finds no node begun
                found = False
                if direct:
                    key = key_of(k)
                    out = successor_keys(marking(key), key, store)
                else:
                    out = successors(k)
                for be, key in out:
                    n = node(key)
                    if n is None:
                        if count == limit_nodes:
                            stop_reason = "max_nodes"
                            break
                        n = add(key)
                        count += 1
                        par_app(len(dst) + 1)
                        if stop is not None and stop(state(key)):
                            found = True
                    b = ids_get(be)
                    if b is None:
                        b = intern(be)
                    dst_app(n)
                    bid_app(b)
                if stop_reason is None and limit_arcs >= 0 and len(dst) > limit_arcs:
                    stop_reason = "max_arcs"
                if stop_reason is not None:
                    self._rollback(nodes_before, elems_before)
                    break
                one[0] = k
                src_ext(one * (len(dst) - out_start[-1]))
                out_start.append(len(dst))
                k += 1
                if found:
                    stop_reason = "predicate"
                    break
                if show_after is not None or deadline is not None:
                    now = _time.perf_counter()
                    if deadline is not None and now >= deadline and k <= count:
                        stop_reason = "max_seconds"
                        break
                    if show_after is not None and now >= show_after:
                        if bar is None:
                            bar = _make_bar(self.system, k - 1, progress)
                            show_after = now if bar is not None else None
                        if bar is not None and k >= next_tick:
                            bar.n = k - 1
                            extra = f", model time {store.key_of(k - 1)[-1]}" if timed and not self.condense else ""
                            bar.set_postfix_str(f"{len(store)} found, {len(arcs.src)} arcs{extra}", refresh=True)
                            next_tick = k + 256
        except KeyboardInterrupt:
            stop_reason = "interrupted"
            if len(out_start) - 1 == cur:  # node cur was begun and not finished: undo it
                self._rollback(nodes_before, elems_before)
        except BaseException:  # an error (the stop predicate's, the model's): no half-expanded node stays
            if len(out_start) - 1 == cur:
                self._rollback(nodes_before, elems_before)
            raise
        finally:
            if gc_was_enabled:
                gc.enable()
            if bar is not None:
                bar.n = len(out_start) - 2
                bar.close()
        if stop_reason is None and self.cut_nodes:
            stop_reason = "branching"
        return stop_reason

    def _rollback(self, nodes: int, elements: int) -> None:
        """Undo a partly done expansion: back to *nodes* nodes, the arcs of
        finished nodes and their *elements* binding elements."""
        self.arcs.truncate(self.out_start[-1], elements)
        self.store.truncate(nodes)
        del self.parent_arc[nodes + 1:]
        self.cut_nodes.discard(len(self.out_start) - 1)

    # -- one partition of many ------------------------------------------------
    def seed(self, owner: Callable[[tuple], int] | None, me: int) -> int:
        """Partition mode: store the initial state if this partition owns it
        (level 0); returns 1 or 0."""
        key = self.initial_key()
        mine = owner is None or owner(key) == me
        if mine:
            self.store.add(key)
        self.commit()
        return int(mine)

    def _begin(self) -> None:
        self._round = {"arcs": 0, "dead": [], "graph": [], "upto": self._expanded, "nodes": len(self.store)}

    @property
    def expanded(self) -> int:
        """Partition mode: the nodes expanded in committed rounds (``1 .. expanded``)."""
        return self._expanded

    def expand_level(self, owner: Callable[[tuple], int] | None, me: int, boxes: list[dict],
                     graph: bool = False, deadline: float | None = None) -> tuple[int, int, bool]:
        """Partition mode: expand the current level (the committed nodes not yet
        expanded).  Successors owned here (``owner(key) == me``) are stored,
        the others go to ``boxes[owner(key)]``; with *graph*, every arc is kept as
        ``(source node, transition index, values, target key)``.

        Returns ``(arcs, nodes expanded, finished)``; ``finished`` is false
        when *deadline* (a ``perf_counter`` time) passed first.  Nothing is
        final until :meth:`commit` (or :meth:`abort`).
        """
        r = self._round
        store = self.store
        node, add = store.node, store.add
        successors = self.successors
        dead, kept = r["dead"], r["graph"]
        arcs = 0
        k = self._expanded + 1
        end = self.level_start[-1]  # the committed nodes: this level ends there
        while k <= end:
            out = successors(k)
            if not out:
                dead.append(k)
            arcs += len(out)
            for be, key in out:
                o = me if owner is None else owner(key)
                if o == me:
                    if node(key) is None:
                        add(key)
                else:
                    boxes[o][key] = None
                if graph:
                    kept.append((k, be[0].index, be[1], key))
            k += 1
            if deadline is not None and not (k & 63) and _time.perf_counter() >= deadline and k <= end:
                r["arcs"], r["upto"] = arcs, k - 1
                return arcs, k - 1 - self._expanded, False
        r["arcs"], r["upto"] = arcs, k - 1
        return arcs, k - 1 - self._expanded, True

    def receive(self, keys: Any) -> int:
        """Partition mode: store the states of *keys* (routed here) that are new;
        returns how many nodes the round has added so far."""
        store = self.store
        node, add = store.node, store.add
        for key in keys:
            if node(key) is None:
                add(key)
        return len(store) - self._round["nodes"]

    def commit(self) -> dict[str, Any]:
        """Partition mode: accept the round (the expanded level, its arcs and the
        new nodes, which become the next level); returns its figures."""
        r = self._round
        self._expanded = max(self._expanded, r["upto"])
        self.level_start.append(len(self.store))
        self._begin()
        return r

    def abort(self) -> None:
        """Partition mode: undo the round (the level stays unexpanded, nothing new is stored)."""
        self.store.truncate(self._round["nodes"])
        self._begin()


def _branch(out: list, branching: int | Callable[[BindingElement], bool]) -> list:
    if callable(branching):
        return [(be, s) for be, s in out if branching(be if be.__class__ is BindingElement else BindingElement(*be))]
    seen: dict[Any, int] = {}
    kept = []
    for be, s in out:
        c = seen.get(be[0], 0)
        if c < branching:
            seen[be[0]] = c + 1
            kept.append((be, s))
    return kept


def _progress_start(progress: bool | None, t0: float) -> float | None:
    """When to show a progress bar: never (``False``), at once (``True``), or,
    by default, after 1.5 s and only when stderr is a terminal (a bar's frames
    would litter a redirected log)."""
    if progress is False:
        return None
    if progress:
        return t0
    isatty = getattr(sys.stderr, "isatty", None)
    try:
        on_terminal = bool(isatty()) if isatty is not None else False
    except ValueError:  # a closed stream
        on_terminal = False
    return t0 + _PROGRESS_AFTER if on_terminal else None


def _make_bar(system: Any, done: int = 0, progress: bool | None = None) -> Any:
    try:
        from tqdm.auto import tqdm
    except ImportError:  # pragma: no cover
        return None
    # start at the nodes already expanded so the first rate shown is not inflated
    name = getattr(system, "name", "the model")
    return tqdm(desc=f"state space of {name}", unit=" nodes", leave=False, mininterval=0.5, initial=done)
