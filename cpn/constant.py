"""Constant transitions: one shared enumerator, parameterised by data, instead of generated code.

A transition instance of an untimed net whose arcs are all ordinary input and
output arcs inscribed with constant tokens (``Const`` or ``k`` copies of one;
a P/T net's arcs are ``Const(())``), with no guard, code segment, delay or
time inscription, has one binding, the empty one, enabled when each input
place holds what its arcs take.  Generating and compiling source for each
such transition (about 1 ms each) dominated the loading and the first
exploration of large P/T nets, so :func:`constant_transition` describes one
as data (:class:`ConstantTransition`: the demand of each input place, and the
takes and gives of each written place) and the module's ``enum``, ``apply``,
``succ`` and ``explore`` run it.  They do what :mod:`cpn.emit` would write for
the same plan, operation for operation (the same dict updates in the same
order, the same hashes, the same interning order and memos), so the markings,
store ids and state-space node numbers are the same; the binding plan and
the generated source are still made on request (``net.binding_plan(t)``,
``net.source(t)``).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from .errors import CPNError, InscriptionError
from .flatten import FlatPlace, FlatTransition
from .inscriptions import Const, Copies
from .multiset import MultiSet, token_hash
from .runtime import explain, in_context
from .state import BindingElement, State

__all__ = ["ConstantTransition", "ConstantMemo", "constant_transition", "MEMO_LIMIT"]

MEMO_LIMIT = 1 << 17  # entries of one place's memo in explore(); emptied when full (as cpn.emit)

_tnew = tuple.__new__
_onew = object.__new__


class ConstantTransition:
    """The data of one constant transition instance (see the module docstring)."""

    __slots__ = ("where", "demands", "updates", "instance", "reads", "writes", "inputs", "outputs", "memo_places")

    def __init__(self, where: str, demands: tuple, updates: tuple, inputs: frozenset[int],
                 outputs: frozenset[int], writes: frozenset[int] | None = None) -> None:
        self.where = where
        #: per input place, sorted: (place, ((value, count), ...)) -- what its arcs take, summed by value
        self.demands = demands
        #: per written place, sorted: (place, takes ((value, count, hash), ...), gives (...)), in arc order
        self.updates = updates
        self.instance: Any = None
        self.inputs = inputs
        self.outputs = outputs
        self.reads = inputs
        self.writes = frozenset([u[0] for u in updates]) if writes is None else writes
        self.memo_places = self.writes  # untimed, no resets, constant terms: every written place

    @property
    def _ns(self) -> dict:
        """The namespace the messages of :mod:`cpn.runtime` read (made for an error only)."""
        return {"_labels": {}, "_src": []}

    # -- what the generated functions do ---------------------------------
    def enabled(self, M: tuple) -> bool:
        for p, dem in self.demands:
            d = M[p]._d
            if not d:
                return False
            for v, k in dem:
                if d.get(v, 0) < k:
                    return False
        return True

    def enum(self, M: tuple) -> Iterator[tuple]:
        if self.enabled(M):
            yield ()

    def apply(self, M: tuple, b: tuple, now: Any) -> tuple:
        try:
            L = list(M)
            for p, takes, gives in self.updates:
                L[p] = self._new_multiset(M[p], takes, gives)
            return tuple(L)
        except CPNError as e:
            raise in_context(e, {}, self.where, self._ns)
        except Exception as e:
            raise InscriptionError(explain(e, {}, self.where, self._ns)) from e

    def succ(self, M: tuple) -> Iterator[tuple]:
        if self.enabled(M):
            L = list(M)
            for p, takes, gives in self.updates:
                L[p] = self._new_multiset(M[p], takes, gives)
            yield _tnew(BindingElement, (self.instance, ())), _tnew(State, (tuple(L), 0))

    def explore(self, I: Any, X: dict, M: tuple, PK: tuple, O: list) -> None:
        if not self.enabled(M):
            return
        K = list(PK)
        for p, takes, gives in self.updates:
            memo = X[p]
            old = PK[p]
            j = memo.get(old)
            if j is None:
                d, h = _counts(M[p], takes, gives)
                j = I[p](d, h)
                if len(memo) >= MEMO_LIMIT:
                    memo.clear()
                memo[old] = j
            K[p] = j
        O.append(((self.instance, ()), tuple(K)))

    @staticmethod
    def _new_multiset(m: MultiSet, takes: tuple, gives: tuple) -> MultiSet:
        d, h = _counts(m, takes, gives)
        ms = _onew(MultiSet)
        ms._d = d
        ms._h = h
        ms._n = None
        return ms


def _counts(m: MultiSet, takes: tuple, gives: tuple) -> tuple[dict, int]:
    """The counts and hash of *m* after the takes and gives (as the generated code updates them)."""
    d = dict(m._d)
    h = m._h
    for v, k, th in takes:
        o = d[v]
        h -= k * th
        if o > k:
            d[v] = o - k
        elif o == k:
            del d[v]
        else:
            raise KeyError(v)
    for v, k, th in gives:
        d[v] = d.get(v, 0) + k
        h += k * th
    return d, h


def _constant_terms(inscription: Any) -> tuple[int, Any] | None:
    """``(count, value)`` of a constant inscription, or None."""
    t = type(inscription)
    if t is tuple and inscription == ():
        return 1, ()  # the default inscription: one unit token
    if t is Const:
        return 1, inscription.value
    if t is Copies and type(inscription.pattern) is Const:
        return inscription.count, inscription.pattern.value
    return None


class ConstantMemo:
    """What :func:`constant_transition` learns once per net: each inscription object's
    ``(value, count, token hash)`` (None: not constant), and the colour sets (and the places
    of the net's place list) found to hold ``()``."""

    __slots__ = ("terms", "checked", "singles", "_unit_places", "_places")

    def __init__(self) -> None:
        self.terms: dict[int, tuple[Any, tuple | None]] = {}   # id -> (the object, kept alive; its term)
        self.checked: set[tuple[int, Any]] = set()   # (id of a colour set, ()) found in it
        #: id of a term -> (its demand ``((value, count),)``, its takes or gives ``(term,)``): shared
        #: by the places with one arc (a P/T net's), not made again for each
        self.singles: dict[int, tuple[tuple, tuple]] = {}
        self._unit_places: set[int] = set()
        self._places: Any = None

    def unit_places(self, places: list) -> set[int]:
        """The indices of the places of *places* whose colour sets were found to hold ``()``."""
        if self._places is not places:
            self._places = places
            self._unit_places = set()
        return self._unit_places

    def term(self, inscription: Any) -> tuple | None:
        e = self.terms.get(id(inscription))
        if e is not None and e[0] is inscription:
            return e[1]
        kv = _constant_terms(inscription)
        term = None if kv is None else (kv[1], kv[0], token_hash(kv[1]))
        self.terms[id(inscription)] = (inscription, term)
        return term


def constant_transition(ft: FlatTransition, places: list[FlatPlace], timed_net: bool,
                        check_colours: bool, memo: ConstantMemo | None = None) -> ConstantTransition | None:
    """The data of *ft* when it is a constant transition (see the module docstring), else None.

    A net passes one *memo* for all its transitions."""
    tr = ft.decl
    if timed_net or tr.guard or tr.code is not None or tr.outputs or callable(tr.delay) or tr.delay:
        return None
    if memo is None:
        memo = ConstantMemo()
    known = memo.terms
    # place -> [(is input, term, inscription)], in arc order; and the nonzero output terms, in arc order
    by_place: dict[int, list] = {}
    unit = memo.unit_places(places) if check_colours else None
    unchecked = False  # an output token not known to be in its place's colour set
    # the places with a nonzero input (output) term, in the order of the first such arc: the
    # frozensets below are made from dicts of them, so they iterate in the same order as ever
    ins: dict[int, None] = {}
    outs: dict[int, None] = {}
    for arc in ft.arcs:
        kind = arc.kind
        if arc.delay is not None or (kind != "in" and kind != "out"):
            return None
        obj = arc.inscription
        e = known.get(id(obj))
        term = e[1] if e is not None and e[0] is obj else memo.term(obj)
        if term is None:
            return None
        p = arc.place
        entry = (kind == "in", term, obj)
        at = by_place.get(p)
        if at is None:
            by_place[p] = [entry]
        else:
            at.append(entry)
        if term[1]:
            if kind == "in":
                ins[p] = None
            else:
                outs[p] = None
                if unit is not None and not (p in unit and type(term[0]) is tuple and not term[0]):
                    unchecked = True
    if unchecked:
        _check_outputs(ft, places, memo)
    demands = []
    updates = []
    singles = memo.singles
    for p in sorted(by_place):
        at = by_place[p]
        if len(at) == 1:  # one arc on the place: P/T nets but for double arcs
            is_in, term, _ = at[0]
            if term[1]:
                one = singles.get(id(term))
                if one is None:  # (it holds the term: the id stays its own)
                    one = singles[id(term)] = (((term[0], term[1]),), (term,))
                if is_in:
                    demands.append((p, one[0]))
                    updates.append((p, one[1], ()))
                else:
                    updates.append((p, (), one[1]))
            continue
        takes = tuple([t for i, t, _ in at if i and t[1]])
        gives = tuple([t for i, t, _ in at if not i and t[1]])
        if takes:
            if len(takes) == 1:
                demands.append((p, ((takes[0][0], takes[0][1]),)))
            else:
                dem: dict = {}
                for v, k, _ in takes:
                    dem[v] = dem.get(v, 0) + k
                demands.append((p, tuple(dem.items())))
        if not takes and not gives:
            continue
        if _same_objects([o for i, _, o in at if i], [o for i, _, o in at if not i]):
            continue  # a pure read: the occurrence leaves the place alone
        updates.append((p, takes, gives))
    return ConstantTransition(f"transition {ft.name}", tuple(demands), tuple(updates), frozenset(ins),
                              frozenset(outs), frozenset([u[0] for u in updates]))


def _check_outputs(ft: FlatTransition, places: list[FlatPlace], memo: ConstantMemo) -> None:
    """Check the tokens the output arcs of *ft* produce against their places' colour sets;
    ``()`` is checked once per colour set (a P/T net's every arc), and the places found to
    hold it are noted in *memo* (``memo.unit_places``)."""
    unit = memo.unit_places(places)
    out_terms = [(a.place, t) for a in ft.arcs if a.kind == "out" and (t := memo.term(a.inscription))[1]]
    checked = memo.checked
    outs: dict[int, list] = {}  # per place in the order of its first arc, then in arc order
    for p, term in out_terms:
        outs.setdefault(p, []).append(term)
    for p, terms in outs.items():
        cs = places[p].colour_set
        for term in terms:
            v = term[0]
            key = (id(cs), v) if v == () and type(v) is tuple else None  # P/T nets: always ()
            if key is None or key not in checked:
                cs.check(v, f"transition {ft.name}, output arc to place {places[p].name}")
                if key is not None:
                    checked.add(key)
            if key is not None:
                unit.add(p)


def _same_objects(a: list, b: list) -> bool:
    """Whether the input inscriptions *a* are the output inscriptions *b* (the same objects)."""
    if len(a) != len(b):
        return False
    rest = list(b)
    for x in a:
        for i, y in enumerate(rest):
            if y is x:
                del rest[i]
                break
        else:
            return False
    return True
