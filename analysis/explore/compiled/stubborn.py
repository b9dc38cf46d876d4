"""Stubborn sets on the compiled backend: the kernel chooses a stubborn set per state.

:func:`expand_stubborn` is :func:`analysis.explore.compiled.kernel.expand`
with a choice between finding the enabled unfolded transitions and firing
them: per expanded state it computes the enabled ones, then a stubborn set
by closure over the dependency arrays of
:mod:`analysis.explore.compiled.stubborn_deps`, and fires only its enabled
members.  The search is the one of :class:`analysis.reduce.stubborn._Closure`
at the level of binding elements, step for step: the seeds are the enabled
elements by (cost, index), at most 64 of them, tried in that order within the
same work budget; the closure is a depth-first search with the same stack
order; the smallest set wins, and a set of one enabled element ends the
search.  So the graph is node for node the Python backend's stubborn-set
graph (``tests/analysis/test_reduce_compiled.py`` checks it).

With visible slots (formulas), a node is reduced only by a set that holds no
enabled visible element, and with the cycle proviso a node whose reduced
successors include a node found no later than itself (looked up in the
visited table before anything is added) is expanded fully.

:class:`StubbornExplorer` is :class:`~analysis.explore.compiled.explore.CompiledExplorer`
with this kernel; :func:`stubborn_state_space` runs it and returns an
ordinary :class:`analysis.StateSpace`.  Each node's expansion is a
transaction, as in ``kernel.expand``: if it cannot be finished, its rows,
table entries, arcs, ranks and statistics are undone.
"""

from __future__ import annotations

import time as _time
from typing import Any

import numpy as np
from numba import njit
from numba.cpython.unsafe.numbers import trailing_zeros

from .explore import CompiledExplorer
from .kernel import BATCH, DONE, GROW, LIMIT_ARCS, LIMIT_NODES, OVERFLOW, _LO, _entry, _hash_row, _probe, _undo
from .stubborn_deps import Dependencies, dependencies

__all__ = ["StubbornExplorer", "stubborn_state_space", "why_not_stubborn", "MAX_SEEDS"]

MAX_SEEDS = 64  # as analysis.reduce.stubborn._MAX_SEEDS


def why_not_stubborn(u: Any) -> str | None:
    """Why the compiled stubborn sets cannot reduce unfolding *u* (beyond ``compiled.why_not``), or ``None``."""
    groups = len(u.group_ptr) - 1
    if groups > 1:
        return f"net {u.net.name} has {groups} priority levels"
    return None


@njit(cache=True)
def _enabled(states, cur, U, S, pre_ptr, pre_word, pre_m, pre_t, inh_ptr, inh_lo, inh_hi, inh_weight,
             slot_word, slot_shift, slot_mask, trig_ptr, trig_u, always_u, use_triggers, cbits, cand):
    """The enabled unfolded transitions of row *cur*, ascending, into *cand*; their number."""
    nc = 0
    if use_triggers:
        for w in range(len(cbits)):
            cbits[w] = 0
        for s in range(S):
            if (states[cur, slot_word[s]] >> slot_shift[s]) & slot_mask[s]:
                for i in range(trig_ptr[s], trig_ptr[s + 1]):
                    t = trig_u[i]
                    cbits[t >> 6] |= np.uint64(1) << np.uint64(t & 63)
        for i in range(len(always_u)):
            t = always_u[i]
            cbits[t >> 6] |= np.uint64(1) << np.uint64(t & 63)
        for w in range(len(cbits)):
            bits = cbits[w]
            while bits:
                cand[nc] = (w << 6) + np.int64(trailing_zeros(bits))
                nc += 1
                bits &= bits - np.uint64(1)
    else:
        for u in range(U):
            cand[u] = u
        nc = U
    ne = 0
    for i in range(nc):
        u = cand[i]
        ok = True
        for j in range(pre_ptr[u], pre_ptr[u + 1]):
            if states[cur, pre_word[j]] & pre_m[j] < pre_t[j]:
                ok = False
                break
        if not ok:
            continue
        for j in range(inh_ptr[u], inh_ptr[u + 1]):
            if _inhibited(states, cur, inh_lo[j], inh_hi[j], inh_weight[j], slot_word, slot_shift, slot_mask):
                ok = False
                break
        if ok:
            cand[ne] = u
            ne += 1
    return ne


@njit(cache=True, inline="always")
def _inhibited(states, cur, lo, hi, weight, slot_word, slot_shift, slot_mask):
    tot = np.uint64(0)
    for s in range(lo, hi):
        tot += (states[cur, slot_word[s]] >> slot_shift[s]) & slot_mask[s]
        if tot >= weight:  # before a sum could wrap: each field < 2**63
            return True
    return False


@njit(cache=True)
def _close(seed, limit, k, states, cur, en_at, mem, tag, stack, found, conf_ptr, conf, inc_ptr, inc,
           ihc_ptr, ihc, is_vis, pre_ptr, pre_word, pre_m, pre_t, pre_slot, inh_ptr, inh_lo, inh_hi,
           inh_weight, slot_word, slot_shift, slot_mask):
    """The closure of *seed* (``_Closure._close``): ``(enabled members found, or -1 if at least
    *limit* or an element has no scapegoat; elements visited)``; the members in ``found``."""
    # Long by design: the depth-first closure with both kinds of members and the scapegoat choice inline, in the Python version's order.
    mem[seed] = tag
    stack[0] = seed
    sp = 1
    nmem = 1
    nfound = 0
    while sp > 0:
        sp -= 1
        e = stack[sp]
        if en_at[e] == k:
            if is_vis[e]:  # a proper set for formulas holds no enabled visible element (C2)
                return -1, nmem
            found[nfound] = e
            nfound += 1
            if nfound >= limit:
                return -1, nmem
            for i in range(conf_ptr[e], conf_ptr[e + 1]):
                x = conf[i]
                if mem[x] != tag:
                    mem[x] = tag
                    stack[sp] = x
                    sp += 1
                    nmem += 1
            continue
        # a disabled element: the producers of one unmet demand or the consumers of one inhibitor
        kind = -1
        which = 0
        best = 0
        for j in range(pre_ptr[e], pre_ptr[e + 1]):
            if states[cur, pre_word[j]] & pre_m[j] < pre_t[j]:
                s = pre_slot[j]
                n = inc_ptr[s + 1] - inc_ptr[s]
                if kind < 0 or n < best:
                    kind, which, best = 0, s, n
                    if n == 0:
                        break
        if not (kind == 0 and best == 0):
            for j in range(inh_ptr[e], inh_ptr[e + 1]):
                if _inhibited(states, cur, inh_lo[j], inh_hi[j], inh_weight[j], slot_word, slot_shift, slot_mask):
                    n = ihc_ptr[j + 1] - ihc_ptr[j]
                    if kind < 0 or n < best:
                        kind, which, best = 1, j, n
        if kind < 0:
            return -1, nmem
        if kind == 0:
            lo, hi, src = inc_ptr[which], inc_ptr[which + 1], inc
        else:
            lo, hi, src = ihc_ptr[which], ihc_ptr[which + 1], ihc
        for i in range(lo, hi):
            x = src[i]
            if mem[x] != tag:
                mem[x] = tag
                stack[sp] = x
                sp += 1
                nmem += 1
    return nfound, nmem


@njit(cache=True)
def _fire(states, cur, r, u, nwords, rst_ptr, rst_lo, rst_hi, eff_ptr, eff, eff_slot, slot_word, slot_shift,
          slot_mask, info):
    """Row *r* := row *cur* after unfolded transition *u*; ``OVERFLOW`` (slot in ``info[0]``) or 0.
    Row *j* of *eff* is an effect's word, increase, decrease and mask, as :func:`.kernel.expand` reads it."""
    for w in range(nwords):
        states[r, w] = states[cur, w]
    for j in range(rst_ptr[u], rst_ptr[u + 1]):
        for s in range(rst_lo[j], rst_hi[j]):
            states[r, slot_word[s]] &= ~(slot_mask[s] << slot_shift[s])
    for j in range(eff_ptr[u], eff_ptr[u + 1]):
        w = np.int64(eff[j, 0])
        add = eff[j, 1]
        m = eff[j, 3]
        x = states[r, w]
        if x & m > m - add:  # the field would pass its mask (never when add is 0)
            info[0] = eff_slot[j]
            return OVERFLOW
        states[r, w] = x + add - eff[j, 2]  # never below 0: the demand is there
    return 0


@njit(cache=True)
def expand_stubborn(states, nwords, table, counts, out_start, parent_arc, arc_dst, arc_bid, rank, elems,
                    pre_ptr, pre_word, pre_m, pre_t, pre_slot,
                    eff_ptr, eff, eff_slot,
                    inh_ptr, inh_lo, inh_hi, inh_weight, rst_ptr, rst_lo, rst_hi,
                    slot_word, slot_shift, slot_mask, trig_ptr, trig_u, always_u, use_triggers,
                    conf_ptr, conf, inc_ptr, inc, ihc_ptr, ihc, seed_order, seed_rank, is_vis, vis,
                    proviso, limit_nodes, limit_arcs, max_nodes_in_batch, info, stats):
    """Expand nodes from ``counts[0]`` on, each by the enabled members of a stubborn set.

    The arguments are those of ``kernel.expand`` (one priority group, no
    partitions), ``pre_slot`` (the slot of each demand), the dependency
    arrays (:class:`~analysis.explore.compiled.stubborn_deps.Dependencies`),
    *proviso* and ``stats`` = [nodes reduced, nodes fully expanded (no proper
    stubborn set), fully expanded by the proviso], updated per finished node.
    Returns a status code of :mod:`~analysis.explore.compiled.kernel`.
    """
    # Long by design: the compiled hot loop (numba), kernel.expand's per-node transaction with the stubborn-set choice between enabling and firing.
    k = counts[0]
    n_states = counts[1]
    n_arcs = counts[2]
    n_elems = counts[3]
    U = len(pre_ptr) - 1
    S = len(slot_word)
    # (the least room of the arrays that grow together: one may have grown in a growth that failed)
    cap_rows = min(states.shape[0], len(out_start) - 2, len(parent_arc) - 2)
    cap_arcs = min(len(arc_dst), len(arc_bid))
    tmask = np.uint64(len(table) - 1)
    m = max(U, 1)
    cand = np.empty(m, dtype=np.int64)
    fire = np.empty(m, dtype=np.int64)
    hs = np.empty(m, dtype=np.uint64)
    cbits = np.zeros((U + 63) // 64 if use_triggers else 1, dtype=np.uint64)
    en_at = np.zeros(m, dtype=np.int64)      # en_at[u] == k: u is enabled at node k
    mem = np.zeros(m, dtype=np.int64)        # mem[u] == tag: u is in the closure being made
    stack = np.empty(m, dtype=np.int64)
    found = np.empty(m, dtype=np.int64)
    best = np.empty(m, dtype=np.int64)
    keys = np.empty(m, dtype=np.int64)
    tag = 0
    done = 0
    status = BATCH
    while True:
        if k > n_states:
            status = DONE
            break
        if done >= max_nodes_in_batch:
            status = BATCH
            break
        if n_states + U + 1 > cap_rows or n_arcs + U > cap_arcs or (n_states + U + 1) * 4 > len(table) * 3:
            status = GROW
            break
        cur = k - 1
        ne = _enabled(states, cur, U, S, pre_ptr, pre_word, pre_m, pre_t, inh_ptr, inh_lo, inh_hi, inh_weight,
                      slot_word, slot_shift, slot_mask, trig_ptr, trig_u, always_u, use_triggers, cbits, cand)
        # -- the stubborn set: the smallest closure over the seeds tried -----------------
        nb = -1
        kind = -1  # -1: fewer than two enabled; 0 full; 1 reduced; 2 full by the proviso
        if ne >= 2:
            for i in range(ne):
                en_at[cand[i]] = k
                keys[i] = seed_rank[cand[i]]
            seeds = np.sort(keys[:ne])
            limit = ne
            work = 0
            budget = 2 * U + 64 + 16 * ne
            for i in range(min(ne, MAX_SEEDS)):
                if work > budget:
                    break
                tag += 1
                got, seen = _close(seed_order[seeds[i]], limit, k, states, cur, en_at, mem, tag, stack, found,
                                   conf_ptr, conf, inc_ptr, inc, ihc_ptr, ihc, is_vis, pre_ptr, pre_word,
                                   pre_m, pre_t, pre_slot, inh_ptr, inh_lo, inh_hi, inh_weight,
                                   slot_word, slot_shift, slot_mask)
                work += seen
                if got >= 0 and got < limit:
                    best[:got] = found[:got]
                    nb = got
                    limit = got
                    if limit == 1:
                        break
            kind = 0 if nb < 0 else 1
        nf = ne
        if kind == 1:
            sel = np.sort(best[:nb])
            nf = nb
            for i in range(nb):
                fire[i] = sel[i]
        else:
            for i in range(ne):
                fire[i] = cand[i]
        # -- fire into scratch rows and hash; the proviso looks the reduced successors up ---
        stop = 0
        for rnd in range(2):
            for i in range(nf):
                stop = _fire(states, cur, n_states + i, fire[i], nwords, rst_ptr, rst_lo, rst_hi, eff_ptr,
                             eff, eff_slot, slot_word, slot_shift, slot_mask, info)
                if stop:
                    break
                hs[i] = _hash_row(states, n_states + i, nwords)
            if stop or not (proviso and kind == 1):
                break
            back = False
            for i in range(nf):
                n = np.int64(table[_probe(table, tmask, hs[i], states, states, n_states + i, nwords, 0)] & _LO)
                if n != 0 and n <= k:
                    back = True
                    break
            if not back:
                break
            kind = 2
            nf = ne
            for i in range(ne):
                fire[i] = cand[i]
        if stop:
            status = stop
            break
        # -- find or add, in order (kernel.expand) ---------------------------------------
        s0 = n_states
        a0 = n_arcs
        e0 = n_elems
        for i in range(nf):
            u = fire[i]
            src = s0 + i
            h = hs[i]
            p = _probe(table, tmask, h, states, states, src, nwords, 0)
            dst = np.int64(table[p] & _LO)
            if dst == 0:
                if n_states == limit_nodes:
                    stop = LIMIT_NODES
                    break
                r = n_states
                if r != src:
                    for w in range(nwords):
                        states[r, w] = states[src, w]
                table[p] = _entry(h, r + 1)
                n_states += 1
                dst = r + 1
                parent_arc[dst] = n_arcs + 1
            b = rank[u]
            if b < 0:
                b = n_elems
                rank[u] = b
                elems[b] = u
                n_elems += 1
            arc_dst[n_arcs] = dst
            arc_bid[n_arcs] = b
            n_arcs += 1
        if stop == 0 and limit_arcs >= 0 and n_arcs > limit_arcs:
            stop = LIMIT_ARCS
        if stop:
            _undo(states, nwords, table, parent_arc, s0, n_states, rank, elems, e0, n_elems, 0)
            n_states = s0
            n_arcs = a0
            n_elems = e0
            status = stop
            break
        if kind == 1:
            stats[0] += 1
        elif kind == 0:
            stats[1] += 1
        elif kind == 2:
            stats[2] += 1
        out_start[k + 1] = n_arcs
        k += 1
        done += 1
    counts[0] = k
    counts[1] = n_states
    counts[2] = n_arcs
    counts[3] = n_elems
    return status


class StubbornExplorer(CompiledExplorer):
    """:class:`CompiledExplorer` whose kernel fires the enabled members of a stubborn set per node.

    Parameters
    ----------
    unfolding : cpn.unfold.Unfolding
        With one priority group (:func:`why_not_stubborn`).
    visible_slots : iterable of int, optional
        Slots whose counts the formulas read (``None``: dead markings only).
    proviso : bool
        The cycle proviso.
    deps : Dependencies, optional
        Built from the unfolding when not given
        (:func:`~analysis.explore.compiled.stubborn_deps.dependencies`, which may raise
        :class:`~analysis.explore.compiled.stubborn_deps.TooManyDependencies`).

    Attributes
    ----------
    stats : ndarray
        [nodes reduced, fully expanded (no proper stubborn set), fully expanded by the proviso].
    """

    def __init__(self, unfolding: Any, visible_slots: Any = None, proviso: bool = False,
                 deps: Dependencies | None = None) -> None:
        why = why_not_stubborn(unfolding)
        if why is not None:
            raise ValueError(why)
        self.deps = deps if deps is not None else dependencies(unfolding, visible_slots)
        self.proviso = bool(proviso)
        self.stats = np.zeros(3, dtype=np.int64)
        super().__init__(unfolding)

    def _expand(self, limit_nodes: int, limit_arcs: int, batch: int) -> int:
        u, lay, d = self.u, self.layout, self.deps
        return expand_stubborn(
            self.states, lay.nwords, self.table, self.counts, self.out_start, self.parent_arc,
            self.arc_dst, self.arc_bid, self.rank, self.elems,
            u.pre_ptr, *self._pre, u.pre_slot, u.eff_ptr, self._eff_rows, u.eff_slot,
            u.inh_ptr, u.inh_lo, u.inh_hi, self._inh_weight, u.rst_ptr, u.rst_lo, u.rst_hi,
            lay.word, lay.shift, lay.mask, *self._triggers,
            d.conf_ptr, d.conf, d.inc_ptr, d.inc, d.ihc_ptr, d.ihc, d.seed_order, d.seed_rank, d.is_vis, d.vis,
            self.proviso, limit_nodes, limit_arcs, batch, self.info, self.stats)

    def partition(self, nparts: int, me: int, cache: int = 0) -> None:
        raise NotImplementedError("stubborn sets run in one process (the cycle proviso needs every node)")


def stubborn_state_space(net: Any, unfolding: Any, *, visible_slots: Any = None, proviso: bool = False,
                         deps: Dependencies | None = None, max_nodes: int | None = None,
                         max_arcs: int | None = None, max_seconds: float | None = None,
                         progress: bool | None = None) -> tuple[Any, np.ndarray]:
    """Explore *net*'s stubborn-set graph with the compiled kernel: ``(StateSpace, stats)``
    (``stats`` as :attr:`StubbornExplorer.stats`)."""
    from ..statespace import StateSpace

    t0 = _time.perf_counter()
    ex = StubbornExplorer(unfolding, visible_slots, proviso, deps)
    t_deps = _time.perf_counter() - t0
    stop_reason = ex.run(max_nodes=max_nodes, max_arcs=max_arcs, max_seconds=max_seconds, progress=progress)
    store, arcs, out_start, parent_arc = ex.result()
    if len(store) == 0:
        out_start, parent_arc = np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64)
    status = "Full" if stop_reason is None else "Partial"
    ss = StateSpace(net, store, arcs, out_start, parent_arc, status, stop_reason, _time.perf_counter() - t0, False)
    ss.backend = "compiled"
    ss.backend_info = {"slots": unfolding.num_slots, "binding elements": unfolding.num_transitions,
                       "words per state": ex.layout.nwords, "widenings": ex.widenings,
                       "bytes for dependencies": ex.deps.nbytes, "seconds for dependencies": round(t_deps, 6)}
    return ss, ex.stats.copy()

