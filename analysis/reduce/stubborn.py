"""Partial-order reduction with stubborn sets.

:class:`StubbornSystem` wraps a net (the transition-system protocol,
:mod:`cpn.system`): its :meth:`~StubbornSystem.successor_keys` returns only
the successors by the enabled binding elements of a *stubborn set* of the
state.  Stubborn sets are Valmari's strong stubborn sets:

* an enabled element of the set brings in every element it is in conflict
  with (one may disable the other, or their effects do not commute);
* a disabled element of the set brings in the elements that could enable
  it through one *scapegoat*: an input slot holding too few tokens (its
  producers), or an inhibitor that holds too many (its consumers);
* the set holds an enabled element whenever the state has one.

Then every dead marking reachable in the full state space is reachable in
the reduced one, and every dead node of the reduced one is dead in the full
one (Valmari 1991).  For formulas (``visible`` places, ``proviso=True``) two
conditions are added: a node is reduced only by a set that holds no enabled
*visible* element (one that changes a visible place), and a node whose
reduced successors include a node found no later than itself is expanded
fully (the cycle proviso for breadth-first search: every cycle of the
reduced graph then has a fully expanded node).  This preserves LTL without
next over the visible places (Peled's ample sets C0-C3: a strong stubborn
set gives C1, the first condition is C2, the proviso C3).  The weaker
condition used before (a set with an enabled visible element holds every
visible element) is not enough for AF, EG and until: with ``t2`` visible
and a self-loop ``t1`` independent of it, the set ``{t2}`` loses the path
that loops on ``t1`` for ever.

**Where dependencies come from.**  For a net with finite colour sets the
elements are the binding elements of its unfolding (:func:`cpn.unfold.unfold`):
pre-sets, effects, inhibitor and reset arcs per (place, colour) slot, so two
philosophers using one transition instance are independent.  Otherwise the
elements are transition instances, with conservative dependencies from
their ``reads`` and ``writes`` places (``level="transitions"``): an enabled
instance brings in every instance that writes a place it reads or reads a
place it writes; a disabled one the writers of an empty input place whose
arcs always take a token, else of every place it reads.

Timed nets and nets with several priority levels are refused
(:class:`~analysis.reduce.base.ReductionError`): their enabling depends on
the clock and on other transitions in ways these dependencies do not
capture.  Use the sweep-line for timed nets.
"""

from __future__ import annotations

from typing import Any

from cpn import State

from .errors import ReductionError

__all__ = ["StubbornSystem", "check_reducible"]

_MAX_SEEDS = 64  # enabled elements tried as the seed of a stubborn set (the smallest set wins)
_MAX_SLOTS = 1 << 18      # larger unfoldings: dependencies between transition instances instead
_MAX_ELEMENTS = 1 << 17


class StubbornSystem:
    """A net's transition system with stubborn-set successors.

    Parameters
    ----------
    net : cpn.Net
    visible : iterable of int, optional
        Place indices whose markings the formulas read (``None``: for deadlocks only).
    proviso : bool
        Apply the cycle proviso (needed for anything beyond deadlocks).
    level : ``"auto"``, ``"bindings"`` or ``"transitions"``
        ``"bindings"`` needs an unfoldable net; ``"auto"`` uses it when the net unfolds.

    Attributes
    ----------
    reduced, full, proviso_expanded : int
        Nodes expanded with a proper stubborn subset, with every enabled
        element (a single one, or no proper stubborn set), and fully by the proviso.
    level : str
        ``"bindings"`` or ``"transitions"``.
    level_note : str or None
        Why not ``"bindings"`` under ``"auto"``.
    """

    def __init__(self, net: Any, visible: Any = None, proviso: bool = False, level: str = "auto") -> None:
        if level not in ("auto", "bindings", "transitions"):
            raise ReductionError(f"stubborn sets: level must be 'auto', 'bindings' or 'transitions', got {level!r}")
        check_reducible(net)
        self.base = net
        self.name = net.name
        self.places = net.places
        self.transitions = net.transitions
        self.is_timed = False
        self.initial_state = net.initial_state
        self.visible = None if visible is None else frozenset(int(v) for v in visible)
        self.proviso = bool(proviso)
        self.level_note: str | None = None
        self.reduced = self.full = self.proviso_expanded = 0
        struct: Any = None
        if level != "transitions":
            from cpn.unfold import NotUnfoldable, unfold

            bound = _bindings_bound(net)
            try:
                if bound > _MAX_ELEMENTS:
                    raise NotUnfoldable(f"net {net.name} may have up to {bound} binding elements (the product of "
                                        f"its variables' colour-set sizes), more than {_MAX_ELEMENTS}")
                struct = _Bindings(net, unfold(net, max_slots=_MAX_SLOTS, max_transitions=_MAX_ELEMENTS),
                                   self.visible)
            except NotUnfoldable as e:
                if level == "bindings":
                    raise ReductionError(f"stubborn sets at the level of binding elements: {e}") from None
                self.level_note = str(e)
        if struct is None:
            struct = _Transitions(net, self.visible)
        self.struct = struct
        self.level = struct.level

    # -- the protocol ------------------------------------------------------------------
    def successor_keys(self, marking: tuple, key: tuple, store: Any, condense: bool = False) -> list:
        out = self.base.successor_keys(marking, key, store, condense)
        if len(out) < 2:
            return out
        keep = self.struct.stubborn(marking, [be for be, _ in out])
        if keep is None or len(keep) == len(out):
            self.full += 1
            return out
        if self.proviso:
            me = store.node(key)
            node = store.node
            for i in keep:
                n = node(out[i][1])
                if n is not None and (me is None or n <= me):
                    self.proviso_expanded += 1
                    return out
        self.reduced += 1
        return [out[i] for i in keep]

    def successors(self, state: State) -> list:
        """Stubborn successors of *state* (for explorers without a store; no cycle proviso)."""
        if self.proviso:
            raise ReductionError("stubborn sets with the cycle proviso need node numbers: explore them with "
                                 "analysis.state_space, which keeps a store")
        out = self.base.successors(state)
        if len(out) < 2:
            return out
        keep = self.struct.stubborn(state[0], [be for be, _ in out])
        if keep is None or len(keep) == len(out):
            self.full += 1
            return out
        self.reduced += 1
        return [out[i] for i in keep]

    def condense(self, state: State) -> State:
        return self.base.condense(state)

    def encode(self, state: State) -> bytes:
        return self.base.encode(state)

    def stubborn_set(self, state: State) -> list:
        """The binding elements of the stubborn set of *state* that are enabled (all of them if none is smaller)."""
        bes = [be for be, _ in self.base.successors(state)]
        keep = self.struct.stubborn(state[0], bes) if len(bes) > 1 else None
        return bes if keep is None else [bes[i] for i in keep]


def check_reducible(net: Any) -> None:
    """Raise :class:`ReductionError` if stubborn sets cannot reduce *net* (timed, several priority levels)."""
    if getattr(net, "is_timed", False):
        raise ReductionError(
            f"stubborn sets cannot reduce net {net.name}: it is timed, and whether a binding element is "
            f"enabled then depends on the clock, not only on the transitions that could occur; use "
            f"reduce='sweep' (the sweep-line, progress = model time) for timed nets")
    groups = getattr(net, "_groups", None)
    if groups is not None and len(groups) > 1:
        raise ReductionError(
            f"stubborn sets cannot reduce net {net.name}: it has {len(groups)} priority levels "
            f"({', '.join(str(p) for p, _ in groups)}), and a higher-priority binding element disables "
            f"lower ones without sharing a place with them; explore it without reduce='stubborn'")


def _bindings_bound(net: Any) -> int:
    """An upper bound on the binding elements of *net*'s unfolding (without making it)."""
    total = 0
    for t in net.transitions:
        n = 1
        for cs in getattr(t, "colour_sets", ()):
            if cs is None or not cs.is_finite:
                return 1 << 62
            n *= cs.size
        total += n
    return total


class _Closure:
    """The search for a small stubborn set, shared by both levels.

    Subclasses give ``element(be)`` (the element of a binding element),
    ``conflicts(e)`` (what an enabled element brings in), ``enablers(e,
    marking)`` (what a disabled one brings in, or ``None``) and ``visible_elements``.
    """

    visible_elements: tuple = ()
    visible_set: frozenset = frozenset()
    size = 0  # the number of elements
    _work = 0

    def stubborn(self, marking: tuple, bes: list) -> list[int] | None:
        """Positions in *bes* (the enabled binding elements) of a stubborn set's
        enabled elements, or ``None`` for all of them."""
        enabled: dict[int, list[int]] = {}
        element = self.element
        for i, be in enumerate(bes):
            e = element(be)
            if e is None:
                return None
            enabled.setdefault(e, []).append(i)
        if len(enabled) < 2:
            return None
        seeds = sorted(enabled, key=self.cost)[:_MAX_SEEDS]
        best: list[int] | None = None
        limit = len(bes)
        self._work = 0
        # elements visited over all seeds: a closure that takes in (nearly) everything is not tried
        # again and again (Dekker-PT-010, where no state has a proper stubborn set), while a state
        # with many enabled elements may try more seeds (the philosophers from N = 24 on)
        budget = 2 * self.size + 64 + 16 * len(enabled)
        for seed in seeds:
            if self._work > budget:
                break
            got = self._close(seed, enabled, marking, limit)
            if got is not None and len(got) < limit:
                best, limit = got, len(got)
                if limit == len(enabled[seed]):
                    break
        if best is None:
            return None
        best.sort()
        return best

    def _close(self, seed: int, enabled: dict, marking: tuple, limit: int) -> list[int] | None:
        members = {seed}
        stack = [seed]
        found: list[int] = []
        vis = self.visible_set
        conflicts, enablers = self.conflicts, self.enablers
        while stack:
            e = stack.pop()
            pos = enabled.get(e)
            if pos is not None:
                found.extend(pos)
                if len(found) >= limit:
                    self._work += len(members)
                    return None
                if e in vis:  # a proper set of formulas' stubborn sets holds no enabled visible element
                    self._work += len(members)
                    return None
                more = conflicts(e)
            else:
                more = enablers(e, marking)
                if more is None:
                    self._work += len(members)
                    return None
            for x in more:
                if x not in members:
                    members.add(x)
                    stack.append(x)
        self._work += len(members)
        return found


class _Bindings(_Closure):
    """Elements: the binding elements of the net's unfolding."""

    level = "bindings"

    def __init__(self, net: Any, u: Any, visible: frozenset | None) -> None:
        self.u = u
        self.index = {be: i for i, be in enumerate(u.labels)}
        n, U = u.num_slots, u.num_transitions
        self.size = U
        sp = u.slot_place.tolist()
        self.slot_of = [(sp[s], u.slot_value[s]) for s in range(n)]
        pre_ptr, pre_slot, pre_count = u.pre_ptr.tolist(), u.pre_slot.tolist(), u.pre_count.tolist()
        eff_ptr, eff_slot, eff_delta = u.eff_ptr.tolist(), u.eff_slot.tolist(), u.eff_delta.tolist()
        inh_ptr, inh_lo, inh_hi, inh_w = u.inh_ptr.tolist(), u.inh_lo.tolist(), u.inh_hi.tolist(), \
            u.inh_weight.tolist()
        rst_ptr, rst_lo, rst_hi = u.rst_ptr.tolist(), u.rst_lo.tolist(), u.rst_hi.tolist()
        self.pre = [list(zip(pre_slot[pre_ptr[e]:pre_ptr[e + 1]], pre_count[pre_ptr[e]:pre_ptr[e + 1]]))
                    for e in range(U)]
        self.inh = [[(inh_lo[j], inh_hi[j], inh_w[j]) for j in range(inh_ptr[e], inh_ptr[e + 1])]
                    for e in range(U)]
        readers: list[list[int]] = [[] for _ in range(n)]     # slot in pre(e)
        inhibited: list[list[int]] = [[] for _ in range(n)]   # slot in an inhibitor range of e
        dec: list[set] = [set() for _ in range(U)]
        inc: list[set] = [set() for _ in range(U)]
        rst: list[set] = [set() for _ in range(U)]
        for e in range(U):
            for s, _ in self.pre[e]:
                readers[s].append(e)
            for lo, hi, _ in self.inh[e]:
                for s in range(lo, hi):
                    inhibited[s].append(e)
            for j in range(eff_ptr[e], eff_ptr[e + 1]):
                (dec if eff_delta[j] < 0 else inc)[e].add(eff_slot[j])
            for j in range(rst_ptr[e], rst_ptr[e + 1]):
                rst[e].update(range(rst_lo[j], rst_hi[j]))
        decreasers: list[list[int]] = [[] for _ in range(n)]
        increasers: list[list[int]] = [[] for _ in range(n)]
        changers: list[list[int]] = [[] for _ in range(n)]
        resetters: list[list[int]] = [[] for _ in range(n)]
        for e in range(U):
            for s in dec[e] | rst[e]:
                decreasers[s].append(e)
            for s in inc[e] | rst[e]:
                increasers[s].append(e)
            for s in dec[e] | inc[e] | rst[e]:
                changers[s].append(e)
            for s in rst[e]:
                resetters[s].append(e)
        self._dec, self._inc, self._rst = dec, inc, rst
        self._readers, self._inhibited = readers, inhibited
        self._decreasers, self._increasers = decreasers, increasers
        self._changers, self._resetters = changers, resetters
        self._conf: list[list[int] | None] = [None] * U
        if visible is not None:
            vslots = {s for s in range(n) if sp[s] in visible}
            vis = [e for e in range(U) if (dec[e] | inc[e] | rst[e]) & vslots]
            self.visible_elements = tuple(vis)
            self.visible_set = frozenset(vis)

    def element(self, be: Any) -> int | None:
        return self.index.get(be)

    def cost(self, e: int) -> int:
        return len(self.conflicts(e))

    def conflicts(self, e: int) -> list[int]:
        c = self._conf[e]
        if c is None:
            out: set[int] = set()
            for s, _ in self.pre[e]:
                out.update(self._decreasers[s])          # may take what e needs
            for s in self._dec[e] | self._rst[e]:
                out.update(self._readers[s])             # e may take what they need
            for lo, hi, _ in self.inh[e]:
                for s in range(lo, hi):
                    out.update(self._increasers[s])      # may fill e's inhibitor
            for s in self._inc[e] | self._rst[e]:
                out.update(self._inhibited[s])           # e may fill their inhibitor
            for s in self._rst[e]:
                out.update(self._changers[s])            # a reset does not commute with a change
            for s in self._dec[e] | self._inc[e]:
                out.update(self._resetters[s])
            out.discard(e)
            c = self._conf[e] = sorted(out)
        return c

    def enablers(self, e: int, marking: tuple) -> list[int] | None:
        best: list[int] | None = None
        slot_of = self.slot_of
        for s, need in self.pre[e]:
            p, v = slot_of[s]
            if marking[p]._d.get(v, 0) < need:
                cand = self._increasers[s]
                if best is None or len(cand) < len(best):
                    best = cand
                    if not cand:
                        return best
        for lo, hi, w in self.inh[e]:
            have = 0
            for s in range(lo, hi):
                p, v = slot_of[s]
                have += marking[p]._d.get(v, 0)
            if have >= w:
                cand = sorted({x for s in range(lo, hi) for x in self._decreasers[s]})
                if best is None or len(cand) < len(best):
                    best = cand
        return best


class _Transitions(_Closure):
    """Elements: transition instances, with dependencies from the places they read and write."""

    level = "transitions"

    def __init__(self, net: Any, visible: frozenset | None) -> None:
        from cpn.inscriptions import Pattern, term_list

        T = self.size = len(net.transitions)
        reads = [frozenset(t.reads) for t in net.transitions]
        writes = [frozenset(t.writes) for t in net.transitions]
        resets: list[set] = [set() for _ in range(T)]
        always: list[set] = [set() for _ in range(T)]  # input places every binding takes a token from
        for ft in net._flat.transitions:
            for arc in ft.arcs:
                if arc.kind == "reset":
                    resets[ft.index].add(arc.place)
                elif arc.kind == "in" and any(k > 0 and isinstance(term, Pattern)
                                              for k, term in term_list(arc.inscription)):
                    always[ft.index].add(arc.place)
        P = len(net.places)
        writers: list[list[int]] = [[] for _ in range(P)]
        readers: list[list[int]] = [[] for _ in range(P)]
        for t in range(T):
            for p in writes[t]:
                writers[p].append(t)
            for p in reads[t]:
                readers[p].append(t)
        self.reads, self.writes, self.resets, self.always = reads, writes, resets, always
        self._writers, self._readers = writers, readers
        self._conf: list[list[int] | None] = [None] * T
        self._all_writers: list[list[int] | None] = [None] * T
        if visible is not None:
            vis = [t for t in range(T) if writes[t] & visible]
            self.visible_elements = tuple(vis)
            self.visible_set = frozenset(vis)

    def element(self, be: Any) -> int:
        return be[0].index

    def cost(self, t: int) -> int:
        return len(self.conflicts(t))

    def conflicts(self, t: int) -> list[int]:
        c = self._conf[t]
        if c is None:
            out: set[int] = set()
            for p in self.reads[t]:
                out.update(self._writers[p])
            for p in self.writes[t]:
                out.update(self._readers[p])
            for p in self.resets[t]:
                out.update(self._writers[p])
            for p in self.writes[t]:
                out.update(x for x in self._writers[p] if p in self.resets[x])
            out.discard(t)
            c = self._conf[t] = sorted(out)
        return c

    def enablers(self, t: int, marking: tuple) -> list[int]:
        best: list[int] | None = None
        for p in self.always[t]:
            if not marking[p]:
                cand = self._writers[p]
                if best is None or len(cand) < len(best):
                    best = cand
        if best is not None:
            return best
        c = self._all_writers[t]
        if c is None:
            c = self._all_writers[t] = sorted({x for p in self.reads[t] for x in self._writers[p]})
        return c
