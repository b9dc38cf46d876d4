"""A transition cache for successors in store terms (LTSmin's PINS cache).

What an occurrence of a transition instance yields -- its enabled bindings
and the multisets it leaves on the places it writes -- depends only on the
multisets of the places it reads (input and inhibitor arcs): the generated
code reads nothing else, and inscriptions are functions of the binding.  In
store terms (:class:`analysis.explore.store.StateStore`) those multisets are small
integer ids, so the answer for one tuple of input ids serves every state
that has them.  :class:`SuccessorCache` keeps it, per transition instance:

* places the transition reads and writes, and places a reset arc empties,
  get their new id straight from the cache;
* places it only writes (output places) gain the same tokens whatever they
  held, so the cache keeps that *delta*, and a second table maps (old id,
  delta) to the new id.

The generated code keeps memos of its own (``explore(I, X, M, PK)``: per
place, old id -> values moved -> new id, :class:`cpn.emit.PlaceMemo`), which
the cache holds too, one set per store.

A transition whose cache hits too rarely (fewer than a third of the first
thousand look-ups) stops being cached, so a model whose input places rarely
repeat pays little for trying.  The results are those of the generated code,
in its order: the cache only replays them.
"""

from __future__ import annotations

from functools import partial
from operator import itemgetter
from typing import Any

from .emit import PlaceMemo
from .multiset import token_hash

__all__ = ["SuccessorCache"]

_TRIAL = 1000        # look-ups before a transition's hit rate is judged
_MIN_HIT_RATE = 1 / 3
_MAX_ENTRIES = 1 << 18  # per transition; the cache of one that fills up is emptied


class SuccessorCache:
    """Successors of a net's transition instances, for one store.

    ``fns[i](marking, key)`` gives transition instance *i*'s
    ``((transition, values), successor key)`` pairs: from the cache keyed by
    its input places' ids, or straight from the generated code.
    """

    __slots__ = ("store", "memos", "fns", "_net", "_direct", "_meta", "_tables", "_stats", "_adds", "_deltas",
                 "_delta_list", "_compiled")

    def __init__(self, net: Any, store: Any) -> None:
        n = len(net.transitions)
        self.store = store
        self._net = net
        # per transition, made on its first use (a net of 92k transitions uses few per state):
        # the memo dicts its generated explore() keeps per place (X), its compiled code (see
        # _direct_fn), and what its cache keys on (see _meta_of)
        self.memos: list = [None] * n
        self._compiled = net._compiled
        self._direct: list = [None] * n
        self._meta: list = [None] * n
        self.fns: list = [partial(self._cached, i) for i in range(n)]
        self._tables: list[dict] = [{} for _ in range(n)]
        self._stats = [[0, 0] for _ in range(n)]  # hits, look-ups
        self._adds: dict[tuple, int] = {}                      # (place, old id, delta id) -> new id
        self._deltas: list[dict] = [{} for _ in net.places]    # per place: delta -> delta id
        self._delta_list: list[list] = [[] for _ in net.places]  # per place: delta id -> delta

    def _meta_of(self, i: int) -> tuple:
        """``(input ids getter, places given absolutely, places only added to)`` of transition *i*."""
        net = self._net
        t = net.transitions[i]
        ins = tuple(sorted(t.reads))
        resets = {a.place for a in net._flat.transitions[i].arcs if a.kind == "reset"}
        writes = set(t.writes)
        absolute = tuple(sorted((writes & set(ins)) | resets))
        added = tuple(sorted(writes - set(absolute)))  # places it only outputs to
        get = itemgetter(*ins) if ins else (lambda key: ())
        meta = self._meta[i] = (get, absolute, added)
        return meta

    def _cached(self, i: int, marking: tuple, key: tuple) -> list:
        get, absolute, added = self._meta[i] or self._meta_of(i)
        k = get(key)
        table = self._tables[i]
        entry = table.get(k)
        st = self._stats[i]
        st[1] += 1
        if st[1] == _TRIAL and st[0] < _TRIAL * _MIN_HIT_RATE:
            self.fns[i] = self._direct_fn(i)  # from now on, straight to the generated code
            table.clear()
        if entry is None:
            out = list(self._direct_fn(i)(marking, key))
            if len(table) >= _MAX_ENTRIES:
                table.clear()
            table[k] = self._record(out, marking, key, absolute, added)
            return out
        res = []
        if not added:
            st[0] += 1
            for label, new in entry:
                K = list(key)
                for p, j in new:
                    K[p] = j
                res.append((label, tuple(K)))
            return res
        adds = self._adds
        hit = True
        for label, new, plus in entry:
            K = list(key)
            for p, j in new:
                K[p] = j
            for p, d in plus:
                old = key[p]
                j = adds.get((p, old, d))
                if j is None:
                    j = self._add(p, old, d)
                    hit = False
                K[p] = j
            res.append((label, tuple(K)))
        if hit:  # a look-up counts as a hit only if the output places' sums were known too
            st[0] += 1
        return res

    def _direct_fn(self, i: int) -> Any:
        """Transition instance *i*'s generated ``explore`` with this store's interners and its memos."""
        fn = self._direct[i]
        if fn is None:
            c = self._compiled[i]
            # (a constant transition's explore keeps a flat old id -> new id per place)
            memos = self.memos[i] = {p: PlaceMemo() if c.constant is None else {} for p in c.memo_places}
            fn = self._direct[i] = partial(self._compiled[i].explore, self.store.interners, memos)
        return fn

    def _record(self, out: list, marking: tuple, key: tuple, absolute: tuple, added: tuple) -> list:
        tables = self.store.tables
        entry = []
        for label, K in out:
            new = tuple((p, K[p]) for p in absolute)
            if not added:
                entry.append((label, new))
                continue
            plus = []
            for p in added:
                old, now = marking[p]._d, tables[p][K[p]]._d
                delta = tuple((v, n - old.get(v, 0)) for v, n in now.items() if n != old.get(v, 0))
                ids = self._deltas[p]
                d = ids.get(delta)
                if d is None:
                    d = ids[delta] = len(ids)
                    self._delta_list[p].append(delta)
                self._adds[(p, key[p], d)] = K[p]
                plus.append((p, d))
            entry.append((label, new, tuple(plus)))
        return entry

    def _add(self, p: int, old: int, d: int) -> int:
        """The id of place *p*'s multiset *old* plus delta *d* (interned)."""
        base = self.store.tables[p][old]
        counts = dict(base._d)
        h = base._h
        for v, n in self._delta_list[p][d]:
            counts[v] = counts.get(v, 0) + n
            h += n * token_hash(v)
        j = self.store.tables[p].intern_counts(counts, h)
        if len(self._adds) >= 4 * _MAX_ENTRIES:
            self._adds.clear()
        self._adds[(p, old, d)] = j
        return j
