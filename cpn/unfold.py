"""Unfolding a net with finite colour sets into integer vectors.

:func:`unfold` turns a :class:`cpn.Net` whose places all have small finite
colour sets into its *unfolding*: one **slot** per (place instance, colour)
holding a token count, and one **unfolded transition** per binding element
that can ever be enabled, with its demand (``pre``), its effect on each slot
and its inhibitor and reset arcs.  A marking is then a vector of counts, a
binding element is enabled when ``pre <= M`` (and its inhibitors allow), and
it occurs as ``M + effect``: what the compiled backend
(:mod:`analysis.explore.compiled`) runs in machine code.

Every slot and unfolded transition keeps its map back to the coloured net
(``slot_place``, ``slot_value``, ``labels``), so results speak of the
original places, transitions and bindings.

The bindings come from each transition's own enumeration (the binding plan
of :mod:`cpn.compiler`) run on a *saturated* marking, one that holds every
colour of every place many times: so an unfolded transition is exactly a
binding whose guard holds and whose tokens can exist, and the unfolded
transitions of one transition come in the order that transition's
enumeration yields them on a marking whose multisets list their values in
colour-set order (the order :class:`analysis.explore.store.StateStore` keeps them
in).  Inscriptions are evaluated once per binding, which assumes what the
engine assumes everywhere: they are functions of the binding.

A net that cannot be unfolded raises :class:`NotUnfoldable` with the reason
(a timed net, an infinite or too large colour set, an inscription that
fails for a binding, a token outside its colour set ...); explorers then use
the Python backend.

>>> from models.classic.philosophers import coloured
>>> u = unfold(coloured(3))
>>> u.num_slots, u.num_transitions
(12, 9)
>>> u.labels[0]
(Philosophers'TakeLeft 1, <p=ph(1)>)
>>> u.pre(0), u.effect(0)
([(0, 1), (9, 1)], [(0, -1), (3, 1), (9, -1)])
"""

from __future__ import annotations

import itertools

from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import CPNError
from .gcpause import paused_gc
from .inscriptions import NOW, Const, Pattern, Tuple, Var, parameters, term_list
from .multiset import MultiSet
from .state import BindingElement

__all__ = ["NotUnfoldable", "Unfolding", "unfold", "SLOTS_PER_PLACE", "MAX_SLOTS", "MAX_TRANSITIONS"]

#: the largest colour set a place may have to be unfolded
SLOTS_PER_PLACE = 1 << 16
#: the most slots (place x colour) and unfolded transitions of an unfolding
MAX_SLOTS = 1 << 22
MAX_TRANSITIONS = 1 << 20

_BIG = 1 << 62  # a count no demand reaches: the saturated marking's
_tnew = tuple.__new__


class NotUnfoldable(CPNError):
    """The net has no unfolding the compiled backend can run; the message says why."""


@dataclass(frozen=True, eq=False)
class Unfolding:
    """A net as counts per (place, colour) and transitions per binding.

    Arrays are numpy ``int64``; per-transition lists are in CSR form
    (``pre_ptr[u] .. pre_ptr[u+1]`` index ``pre_slot`` / ``pre_count``).

    Attributes
    ----------
    net : cpn.Net
    place_lo : ndarray
        Place *p*'s slots are ``place_lo[p] .. place_lo[p+1]-1``, one per
        value of its colour set, in colour-set order.
    slot_place, slot_value :
        The place index and the value of each slot.
    initial : ndarray
        The initial marking's counts.
    labels : list of BindingElement
        The binding element of each unfolded transition, in the order the
        Python backend yields successors: priority groups (highest first),
        transition instances by index, bindings in enumeration order.
    group_ptr : ndarray
        Unfolded transitions ``group_ptr[g] .. group_ptr[g+1]-1`` form
        priority group *g* (only the first group with an enabled transition
        occurs).
    pre_ptr, pre_slot, pre_count :
        The demand of each unfolded transition.
    eff_ptr, eff_slot, eff_delta :
        Its effect: count changes, applied after the resets.
    inh_ptr, inh_lo, inh_hi, inh_weight :
        Inhibitor arcs: enabled only while the slots ``lo .. hi-1`` hold
        fewer than *weight* tokens in all.
    rst_ptr, rst_lo, rst_hi :
        Reset arcs: the slots ``lo .. hi-1`` are emptied first.
    """

    net: Any
    place_lo: np.ndarray
    slot_place: np.ndarray
    slot_value: tuple
    initial: np.ndarray
    labels: list
    group_ptr: np.ndarray
    pre_ptr: np.ndarray
    pre_slot: np.ndarray
    pre_count: np.ndarray
    eff_ptr: np.ndarray
    eff_slot: np.ndarray
    eff_delta: np.ndarray
    inh_ptr: np.ndarray
    inh_lo: np.ndarray
    inh_hi: np.ndarray
    inh_weight: np.ndarray
    rst_ptr: np.ndarray
    rst_lo: np.ndarray
    rst_hi: np.ndarray

    @property
    def num_slots(self) -> int:
        return len(self.slot_place)

    @property
    def num_transitions(self) -> int:
        return len(self.labels)

    def pre(self, u: int) -> list[tuple[int, int]]:
        """``(slot, count)`` demanded by unfolded transition *u*."""
        a, b = self.pre_ptr[u], self.pre_ptr[u + 1]
        return [(int(s), int(c)) for s, c in zip(self.pre_slot[a:b], self.pre_count[a:b])]

    def effect(self, u: int) -> list[tuple[int, int]]:
        """``(slot, change)`` of unfolded transition *u* (after its resets)."""
        a, b = self.eff_ptr[u], self.eff_ptr[u + 1]
        return [(int(s), int(c)) for s, c in zip(self.eff_slot[a:b], self.eff_delta[a:b])]

    def counts(self, state: Any) -> np.ndarray:
        """The count vector of a :class:`cpn.State` of the net (``ValueError`` if a
        token is outside its place's colour set)."""
        out = np.zeros(self.num_slots, dtype=np.int64)
        for p, m in enumerate(state[0]):
            index = self._slot_index[p]
            lo = int(self.place_lo[p])
            for v, n in m.items():
                j = index.get(v)
                if j is None:
                    raise ValueError(f"token {v!r} on place {self.net.places[p].name} is not in its colour set")
                out[lo + j] = n
        return out

    def markings(self, counts: np.ndarray) -> tuple:
        """The marking (tuple of multisets) of a count vector."""
        out = []
        lo = self.place_lo
        values = self.slot_value
        for p in range(len(lo) - 1):
            a, b = int(lo[p]), int(lo[p + 1])
            row = counts[a:b]
            nz = np.flatnonzero(row)
            out.append(MultiSet._make({values[a + j]: int(row[j]) for j in nz.tolist()}))
        return tuple(out)

    @property
    def _slot_index(self) -> list[dict]:
        cached = self.__dict__.get("_index_cache")
        if cached is None:
            lo = self.place_lo
            cached = [{v: j for j, v in enumerate(self.slot_value[int(lo[p]):int(lo[p + 1])])}
                      for p in range(len(lo) - 1)]
            object.__setattr__(self, "_index_cache", cached)
        return cached


def _fail(net: Any, why: str) -> NotUnfoldable:
    return NotUnfoldable(f"net {net.name} cannot be unfolded for the compiled backend: {why}")


def _pattern_value(term: Any, binding: dict) -> Any:
    if isinstance(term, Var):
        return binding[term.name]
    if isinstance(term, Const):
        return term.value
    if isinstance(term, Tuple):
        return tuple(_pattern_value(i, binding) for i in term.items)
    raise AssertionError(term)  # pragma: no cover


def _call(fn: Any, binding: dict) -> Any:
    return fn(*[0 if p == NOW else binding[p] for p in parameters(fn)])


def _add(acc: dict, term: Any, k: int, binding: dict) -> None:
    """Add *k* times the tokens of arc term *term* under *binding* to ``acc[value]``."""
    if isinstance(term, Pattern):
        v = _pattern_value(term, binding)
        acc[v] = acc.get(v, 0) + k
        return
    r = _call(term, binding)
    if isinstance(r, MultiSet):
        for v, n in r.items():
            acc[v] = acc.get(v, 0) + n * k
    else:
        acc[r] = acc.get(r, 0) + k


def _constant_rows(const: Any, index: list[dict], place_lo: list[int]) -> tuple[list, list, list, list] | None:
    """The demand and the effect of a constant transition (:mod:`cpn.constant`: no variables,
    guard, inhibitor or reset arcs; its one binding is the empty one): its demanded slots and
    counts, and its changed slots and changes, sorted by slot, as the general path of
    :func:`unfold` makes them from its arcs: the same sums per slot, zero effects left out.  None when a token has no slot or a count
    reaches 2**62: the general path then fails with the reason.  The produced tokens need
    no colour check here: the net checked them when it was built (``check_colours``, which
    :func:`unfold` requires).

    >>> import cpn
    >>> m = cpn.Module("M")
    >>> a, b = m.place("A", cpn.UNIT, init=[()]), m.place("B", cpn.UNIT)
    >>> t = m.transition("T")
    >>> _ = m.arc(a, t, cpn.Copies(2, cpn.Const(()))); _ = m.arc(t, b); _ = m.both(b, t)
    >>> net = cpn.Net(m)
    >>> _constant_rows(net._compiled[0].constant, [{(): 0}, {(): 0}], [0, 1, 2])
    ([0, 1], [2, 1], [0, 1], [-2, 1])
    """
    pre_slot: list[int] = []
    pre_count: list[int] = []
    for p, dem in const.demands:  # by place, so by slot
        at = index[p]
        lo = place_lo[p]
        if len(dem) == 1:
            v, k = dem[0]
            j = at.get(v)
            if j is None or k >= _BIG:
                return None
            pre_slot.append(lo + j)
            pre_count.append(k)
            continue
        row = []
        for v, k in dem:
            j = at.get(v)
            if j is None or k >= _BIG:
                return None
            row.append((lo + j, k))
        for s, k in sorted(row):
            pre_slot.append(s)
            pre_count.append(k)
    # the effect: place by place, the written ones (a pure read changes nothing, and its tokens were
    # found slots above)
    eff_slot: list[int] = []
    eff_delta: list[int] = []
    for p, takes, gives in const.updates:
        at = index[p]
        lo = place_lo[p]
        if len(takes) + len(gives) == 1:
            v, k, _ = takes[0] if takes else gives[0]
            j = at.get(v)
            if j is None or k >= _BIG:
                return None
            eff_slot.append(lo + j)
            eff_delta.append(-k if takes else k)
            continue
        change: dict[int, int] = {}
        for v, k, _ in takes:
            change[at[v]] = change.get(at[v], 0) - k  # at[v]: taken, so found a slot above
        for v, k, _ in gives:
            j = at.get(v)
            if j is None:
                return None
            change[j] = change.get(j, 0) + k
        for j in sorted(change):
            n = change[j]
            if n >= _BIG or -n >= _BIG:
                return None
            if n:
                eff_slot.append(lo + j)
                eff_delta.append(n)
    return pre_slot, pre_count, eff_slot, eff_delta


def unfold(net: Any, max_slots: int = MAX_SLOTS, max_transitions: int = MAX_TRANSITIONS) -> Unfolding:
    """The unfolding of *net* (see the module docstring), or :class:`NotUnfoldable`."""
    with paused_gc():  # a binding element per unfolded transition: many objects for a large net (cpn.gcpause)
        return _unfold(net, max_slots, max_transitions)


def _unfold(net: Any, max_slots: int, max_transitions: int) -> Unfolding:
    # Long by design: one pass over the transitions: bindings enumerated, guards and arcs evaluated, demand and effect vectors built, with the limits and the error context of each step in view.
    from .runtime import code_out as _code_out

    if net.is_timed:
        raise _fail(net, "it is timed (the compiled backend runs untimed nets)")
    if not getattr(net, "_check_colours", True):
        raise _fail(net, "it was built with check_colours=False, so tokens may lie outside their colour sets")
    places = net.places
    # -- slots ---------------------------------------------------------------
    place_lo = [0]
    slot_value: list = []
    slot_place: list[int] = []
    index: list[dict] = []
    for p in places:
        cs = p.colour_set
        if not cs.is_finite:
            raise _fail(net, f"place {p.name} has the infinite colour set {cs.describe()}")
        if cs.size > SLOTS_PER_PLACE:
            raise _fail(net, f"place {p.name} has {cs.size} colours, more than {SLOTS_PER_PLACE}")
        values = list(cs.all())
        slot_value.extend(values)
        slot_place.extend([p.index] * len(values))
        index.append({v: j for j, v in enumerate(values)})
        place_lo.append(len(slot_value))
        if len(slot_value) > max_slots:
            raise _fail(net, f"it has more than {max_slots} (place, colour) slots")
    initial = np.zeros(len(slot_value), dtype=np.int64)
    for p, m in enumerate(net.initial_state.marking):
        for v, n in m.items():
            j = index[p].get(v)
            if j is None:  # pragma: no cover - the net checks initial markings
                raise _fail(net, f"initial token {v!r} of place {places[p].name} is outside its colour set")
            if n >= _BIG:
                raise _fail(net, f"place {places[p].name} starts with {n} tokens of {v!r} (2**62 or more)")
            initial[place_lo[p] + j] = n

    # -- transitions ------------------------------------------------------------
    flat = net._flat
    sat = [MultiSet._make({v: _BIG for v in slot_value[place_lo[p]:place_lo[p + 1]]}) for p in range(len(places))]
    empty = MultiSet._make({})
    labels: list = []
    groups: list[int] = []
    pre_ptr, pre_slot, pre_count = [0], [], []
    eff_ptr, eff_slot, eff_delta = [0], [], []
    inh_ptr, inh_lo, inh_hi, inh_w = [0], [], [], []
    rst_ptr, rst_lo, rst_hi = [0], [], []
    compiled = net._compiled
    for g, (_, members) in enumerate(net._groups):
        for ti in members:
            t = net.transitions[ti]
            const = compiled[ti].constant
            rows = None if const is None else _constant_rows(const, index, place_lo)
            if rows is not None:  # a constant transition (every one of a P/T net): its one binding, from its data
                if len(labels) + 1 > max_transitions:
                    raise _fail(net, f"it has more than {max_transitions} binding elements (transition {t.name} "
                                     f"alone has at least 1)")
                labels.append(_tnew(BindingElement, (t, ())))  # BindingElement(t, ()), without its __new__
                groups.append(g)
                pre_slot += rows[0]
                pre_count += rows[1]
                pre_ptr.append(len(pre_slot))
                eff_slot += rows[2]
                eff_delta += rows[3]
                eff_ptr.append(len(eff_slot))
                inh_ptr.append(len(inh_lo))
                rst_ptr.append(len(rst_lo))
                continue
            ft = flat.transitions[ti]
            decl = ft.decl
            ins: list[tuple[int, int, Any]] = []
            outs: list[tuple[int, int, Any]] = []
            inhibit: dict[int, int] = {}
            resets: set[int] = set()
            for arc in ft.arcs:
                if arc.kind == "in":
                    ins.extend((arc.place, k, term) for k, term in term_list(arc.inscription) if k)
                elif arc.kind == "out":
                    outs.extend((arc.place, k, term) for k, term in term_list(arc.inscription) if k)
                elif arc.kind == "inhibitor":
                    if arc.weight >= _BIG:
                        raise _fail(net, f"transition {t.name} has an inhibitor arc of weight {arc.weight}")
                    inhibit[arc.place] = min(arc.weight, inhibit.get(arc.place, arc.weight))
                elif arc.kind == "reset":
                    resets.add(arc.place)
            if any(p in inhibit for p, _, _ in ins):
                raise _fail(net, f"transition {t.name} has an inhibitor arc and an input arc on one place")
            if t.variables:
                marking = tuple(empty if p in inhibit else sat[p] for p in range(len(places)))
                try:
                    # at most what the limit leaves (a generator: a huge binding set is never listed)
                    room = max_transitions - len(labels) + 1
                    bindings = list(itertools.islice(net._compiled[ti].enum(marking), room))
                except CPNError as e:
                    raise _fail(net, f"enumerating the bindings of transition {t.name} raised: {e}") from None
            else:
                ok = True
                for gd in decl.guard:  # in order, as the compiled enabling test does
                    try:
                        r = gd()
                    except Exception as e:  # noqa: BLE001 -- reported with the transition's name
                        raise _fail(net, f"the guard of transition {t.name} raised {type(e).__name__}: {e}") from None
                    if not isinstance(r, (bool, np.bool_)):
                        raise _fail(net, f"the guard of transition {t.name} returned {r!r}, not a bool")
                    if not r:
                        ok = False
                        break
                bindings = [()] if ok else []
            if len(labels) + len(bindings) > max_transitions:
                raise _fail(net, f"it has more than {max_transitions} binding elements (transition {t.name} "
                                 f"alone has at least {len(bindings)})")
            for values in bindings:
                binding = dict(zip(t.variables, values))
                try:
                    if decl.code is not None:
                        res = _call(decl.code, binding)
                        if decl.outputs:
                            binding.update(zip(decl.outputs, _code_out(res, tuple(decl.outputs), t.name)))
                    demand: dict[int, dict] = {}
                    for p, k, term in ins:
                        _add(demand.setdefault(p, {}), term, k, binding)
                    produce: dict[int, dict] = {}
                    for p, k, term in outs:
                        _add(produce.setdefault(p, {}), term, k, binding)
                except Exception as e:  # noqa: BLE001 -- reported with the binding
                    raise _fail(net, f"an inscription of transition {t.name} raised {type(e).__name__}: {e} "
                                     f"for binding {net.format_binding(BindingElement(t, values))}") from None
                pre: dict[int, int] = {}
                for p, dem in demand.items():
                    for v, n in dem.items():
                        if not n:
                            continue
                        j = index[p].get(v)
                        if j is None:  # the Python backend names this error when it tries the binding
                            raise _fail(net, f"transition {t.name} would take token {v!r}, outside colour set "
                                             f"{places[p].colour_set.name}, from place {places[p].name} for "
                                             f"binding {net.format_binding(BindingElement(t, values))}")
                        pre[place_lo[p] + j] = n
                delta: dict[int, int] = {}
                for s, n in pre.items():
                    if slot_place[s] not in resets:
                        delta[s] = -n
                for p, prod in produce.items():
                    cs = places[p].colour_set
                    for v, n in prod.items():
                        if not n:
                            continue
                        j = index[p].get(v)
                        if j is None or v not in cs:
                            raise _fail(net, f"transition {t.name} would put token {v!r}, outside colour set "
                                             f"{cs.name}, on place {places[p].name} for binding "
                                             f"{net.format_binding(BindingElement(t, values))}")
                        s = place_lo[p] + j
                        delta[s] = delta.get(s, 0) + n
                if any(n >= _BIG for n in pre.values()) or any(abs(n) >= _BIG for n in delta.values()):
                    raise _fail(net, f"transition {t.name} moves 2**62 tokens or more at once for binding "
                                     f"{net.format_binding(BindingElement(t, values))}")
                labels.append(BindingElement(t, tuple(values)))
                groups.append(g)
                for s in sorted(pre):
                    pre_slot.append(s)
                    pre_count.append(pre[s])
                pre_ptr.append(len(pre_slot))
                for s in sorted(delta):
                    if delta[s]:
                        eff_slot.append(s)
                        eff_delta.append(delta[s])
                eff_ptr.append(len(eff_slot))
                for p, w in sorted(inhibit.items()):
                    inh_lo.append(place_lo[p])
                    inh_hi.append(place_lo[p + 1])
                    inh_w.append(w)
                inh_ptr.append(len(inh_lo))
                for p in sorted(resets):
                    rst_lo.append(place_lo[p])
                    rst_hi.append(place_lo[p + 1])
                rst_ptr.append(len(rst_lo))
                if len(labels) > max_transitions:
                    raise _fail(net, f"it has more than {max_transitions} binding elements")
    per_group = [0] * len(net._groups)
    for g in groups:
        per_group[g] += 1
    group_ptr = [0]
    for c in per_group:
        group_ptr.append(group_ptr[-1] + c)

    def arr(x: list) -> np.ndarray:
        return np.asarray(x, dtype=np.int64)

    return Unfolding(
        net=net, place_lo=arr(place_lo), slot_place=arr(slot_place), slot_value=tuple(slot_value),
        initial=initial, labels=labels, group_ptr=arr(group_ptr),
        pre_ptr=arr(pre_ptr), pre_slot=arr(pre_slot), pre_count=arr(pre_count),
        eff_ptr=arr(eff_ptr), eff_slot=arr(eff_slot), eff_delta=arr(eff_delta),
        inh_ptr=arr(inh_ptr), inh_lo=arr(inh_lo), inh_hi=arr(inh_hi), inh_weight=arr(inh_w),
        rst_ptr=arr(rst_ptr), rst_lo=arr(rst_lo), rst_hi=arr(rst_hi),
    )
