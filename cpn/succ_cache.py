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
  held, so the cache keeps that *delta*, and per place and delta a table
  ("sums") maps the old id to the new one.

The generated code keeps memos of its own (``explore(I, X, M, PK, O)``: per
place, old id -> values moved -> new id, :class:`cpn.emit.PlaceMemo`), which
the cache holds too, one set per store.

Each transition is first on *trial*: for its first thousand look-ups the
cache is filled with the generated code's raw answers, made entries (deltas
and all) only when hit.  Then it is judged.  A transition whose cache hit
fewer than a third of them stops being cached, so a model whose input
places rarely repeat pays little for trying.  The others get a replay
written for them (:func:`_replay_source`): their entries unpacked into
locals and the successor key written as one tuple display.  The results are
those of the generated code, in its order: the cache only replays them.
"""

from __future__ import annotations

from functools import partial
from operator import itemgetter
from typing import Any

from .emit import KEY_TUPLE_PLACES, PlaceMemo
from .multiset import token_hash

__all__ = ["SuccessorCache"]

_NONE = object()
_REPLAY_CODE: dict[str, Any] = {}  # replay source -> its code object, shared by all caches

_TRIAL = 1000        # look-ups before a transition's hit rate is judged
_MIN_HIT_RATE = 1 / 3
_MAX_ENTRIES = 1 << 18  # per transition; the cache of one that fills up is emptied


class SuccessorCache:
    """Successors of a net's transition instances, for one store.

    ``fns[i](marking, key, out)`` appends transition instance *i*'s
    ``((transition, values), successor key)`` pairs to the list *out*: from the cache keyed by
    its input places' ids, or straight from the generated code.
    """

    __slots__ = ("store", "memos", "fns", "_net", "_direct", "_meta", "_tables", "_stats", "_sums", "_deltas",
                 "_delta_list", "_compiled", "_sum_entries")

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
        self._sums: list[list[dict]] = [[] for _ in net.places]  # per place, per delta id: old id -> new id
        self._sum_entries = 0                                     # entries of all those dicts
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

    def _cached(self, i: int, marking: tuple, key: tuple, out: list) -> None:
        """The trial of transition *i*: replay from the cache (or fill it), counting the hits."""
        get, absolute, added = self._meta[i] or self._meta_of(i)
        k = get(key)
        entry = self._tables[i].get(k)
        st = self._stats[i]
        st[1] += 1
        if st[1] == _TRIAL:  # judged: from now on straight to the generated code, or a generated replay
            if st[0] < _TRIAL * _MIN_HIT_RATE:
                fn = self.fns[i] = self._direct_fn(i)
                self._tables[i].clear()
                fn(marking, key, out)
                return
            self.fns[i] = self._replay_fn(i)
            table = self._tables[i]
            for kk, e in table.items():
                if e.__class__ is tuple:
                    table[kk] = self._record(*e, absolute, added)
            entry = table.get(k)
        if entry is None:
            self._miss(i, marking, key, out, k, raw=st[1] < _TRIAL)
            return
        if entry.__class__ is tuple:  # recorded raw in the trial, hit for the first time
            entry = self._tables[i][k] = self._record(*entry, absolute, added)
        app = out.append
        na = len(absolute)
        hit = True
        for e in entry:  # (label, the absolute places' ids, then (delta id, sums) per added place)
            K = list(key)
            for x, p in enumerate(absolute):
                K[p] = e[1 + x]
            for x, p in enumerate(added):
                d, sums = e[1 + na + 2 * x], e[2 + na + 2 * x]  # sums: place p's old id -> its id plus delta d
                j = sums.get(key[p])
                if j is None:
                    j = self._add(p, key[p], d, sums)
                    hit = False
                K[p] = j
            app((e[0], tuple(K)))
        if hit:  # a look-up counts as a hit only if the output places' sums were known too
            st[0] += 1

    def _miss(self, i: int, marking: tuple, key: tuple, out: list, k: Any = _NONE, raw: bool = False) -> None:
        """Transition *i*'s successors from the generated code, recorded in its cache under *k*
        (its input places' ids); *raw* (in the trial) as the tuple ``(successors, marking, key)``,
        made an entry only if it is hit (a transition that never hits pays no deltas)."""
        get, absolute, added = self._meta[i] or self._meta_of(i)
        if k is _NONE:
            k = get(key)
        res: list = []
        self._direct_fn(i)(marking, key, res)
        table = self._tables[i]
        if len(table) >= _MAX_ENTRIES:
            table.clear()
        table[k] = (res, marking, key) if raw else self._record(res, marking, key, absolute, added)
        out.extend(res)

    def _replay_fn(self, i: int) -> Any:
        """Transition *i*'s cache as generated code (:func:`_replay_source`): its
        entries unpacked and the successor key written as one tuple display."""
        _, absolute, added = self._meta[i] or self._meta_of(i)
        ins = tuple(sorted(self._net.transitions[i].reads))
        src = _replay_source(ins, absolute, added, len(self._net.places))
        code = _REPLAY_CODE.get(src)
        if code is None:
            code = compile(src, "<transition cache replay>", "exec")  # (shared by transitions of one shape)
            if len(_REPLAY_CODE) < 4096:
                _REPLAY_CODE[src] = code
        ns = {"_get": self._tables[i].get, "_miss": partial(self._miss, i), "_add": self._add}
        exec(code, ns)
        return ns["replay"]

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
        """The cache entry of *out*: per successor ``(label, the absolute places' ids,
        then (delta id, sums) per added place)``."""
        tables = self.store.tables
        entry = []
        for label, K in out:
            e = [label]
            e.extend(K[p] for p in absolute)
            for p in added:
                old, now = marking[p]._d, tables[p][K[p]]._d
                delta = tuple((v, n - old.get(v, 0)) for v, n in now.items() if n != old.get(v, 0))
                ids = self._deltas[p]
                d = ids.get(delta)
                if d is None:
                    d = ids[delta] = len(ids)
                    self._delta_list[p].append(delta)
                    self._sums[p].append({})
                sums = self._sums[p][d]
                self._count_sum(sums)
                sums[key[p]] = K[p]
                e.append(d)
                e.append(sums)
            entry.append(tuple(e))
        return entry

    def _add(self, p: int, old: int, d: int, sums: dict) -> int:
        """The id of place *p*'s multiset *old* plus delta *d* (interned), kept in *sums*."""
        base = self.store.tables[p][old]
        counts = dict(base._d)
        h = base._h
        for v, n in self._delta_list[p][d]:
            counts[v] = counts.get(v, 0) + n
            h += n * token_hash(v)
        j = self.store.tables[p].intern_counts(counts, h)
        self._count_sum(sums)
        sums[old] = j
        return j

    def _count_sum(self, sums: dict) -> None:
        """Count one more entry of the sums (old id -> id plus a delta); when they
        reach their bound, empty them all (each dict object stays where the
        cache's entries hold it)."""
        self._sum_entries += 1
        if self._sum_entries > 4 * _MAX_ENTRIES:
            for per_place in self._sums:
                for d in per_place:
                    d.clear()
            self._sum_entries = 1


def _replay_source(ins: tuple, absolute: tuple, added: tuple, places: int) -> str:
    """The source of a transition's cache replay: look its input places' ids up
    (``_get``; ``_miss`` when absent), then per entry unpack the absolute places'
    ids and the added places' (delta id, sums), and append the successor.

    >>> print(_replay_source((2,), (2,), (0,), 3), end='')
    def replay(marking, key, out):
        entry = _get(key[2])
        if entry is None:
            _miss(marking, key, out)
            return
        app = out.append
        for _l, _j2, _d0, _s0 in entry:
            _n0 = _s0.get(key[0])
            if _n0 is None: _n0 = _add(0, key[0], _d0, _s0)
            app((_l, (_n0, key[1], _j2, key[3])))
    """
    if len(ins) == 1:  # the key the trial's itemgetter gives: the id itself, or a tuple
        kexpr = f"key[{ins[0]}]"
    else:
        kexpr = "(" + "".join(f"key[{p}], " for p in ins) + ")"
    fields = ["_l"] + [f"_j{p}" for p in absolute] + [x for p in added for x in (f"_d{p}", f"_s{p}")]
    lines = ["def replay(marking, key, out):",
             f"    entry = _get({kexpr})",
             "    if entry is None:",
             "        _miss(marking, key, out)",
             "        return",
             "    app = out.append",
             f"    for {', '.join(fields)}{',' if len(fields) == 1 else ''} in entry:"]
    new = {p: f"_j{p}" for p in absolute}
    for p in added:
        lines.append(f"        _n{p} = _s{p}.get(key[{p}])")
        lines.append(f"        if _n{p} is None: _n{p} = _add({p}, key[{p}], _d{p}, _s{p})")
        new[p] = f"_n{p}"
    if 0 < places <= KEY_TUPLE_PLACES:  # (as cpn.emit: a net of no places keeps the list, whose key is (time,))
        ids = [new.get(p, f"key[{p}]") for p in range(places)] + [f"key[{places}]"]
        lines.append(f"        app((_l, ({', '.join(ids)})))")
    else:
        lines.append("        K = list(key)")
        lines.extend(f"        K[{p}] = {v}" for p, v in sorted(new.items()))
        lines.append("        app((_l, tuple(K)))")
    return "\n".join(lines) + "\n"
