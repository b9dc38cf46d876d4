"""The machine-code kernel of the compiled backend (numba).

States are rows of ``uint64`` words; each slot (a place and colour of the
unfolding) is a bit field of its own width inside one word, or shares one
with the slots of its group of exclusive slots (see
:mod:`analysis.explore.compiled.layout`).  The kernel expands nodes breadth-first:
for each unfolded transition of the first priority group with an enabled
one, it checks the demand, fires into a scratch row, hashes the row and
finds or adds it in the open-addressing table of
:mod:`analysis.explore.compiled.table` (an entry: a fingerprint or, for a
short one-word row, the row itself, over the node).  Two nodes are in
flight: the successors of the next node are made, and their table entries
prefetched, before this node's are looked up, so that the table's memory
reads overlap with work.  It stops at a node boundary when a buffer would
overflow, a limit is reached or a count would not fit its field, and says
which; the driver (:mod:`analysis.explore.compiled.explore`) grows the buffers,
widens the fields or ends the run.

The hottest loops index with unsigned integers: numba then emits no
wrap-around code for negative indices.

Each node's expansion is a transaction: if it cannot be finished, the rows,
table entries, arcs and binding-element ranks it added are undone (table
entries in the reverse order they were made, which restores a
linear-probing table exactly).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.cpython.unsafe.numbers import trailing_zeros

from .symmetry import _least_image
from .table import (  # noqa: F401 -- the table's functions, used here and by the kernel's callers
    _GOLD, _LO, _M1, _M2, _entry, _hash_row, _hash_row3, _mix, _node_bits, _prefetch_row, _probe, _tag, _unlink,
    find_packed, insert_rows, rebuild_table, unlink_rows)

# status codes of expand()
DONE = 0          # the frontier is empty: the space is complete
BATCH = 1         # the batch of nodes is done; more remain
GROW = 2          # a buffer (rows, arcs or table) needs room for the next node
LIMIT_NODES = 3   # the next node would store more nodes than allowed
LIMIT_ARCS = 4    # ... more arcs than allowed
OVERFLOW = 5      # a count would not fit its field: info[0] is the slot

MAX_NODES = (1 << 31) - 1    # the most nodes: arcs name them in int32, table entries in 32 bits


@njit(cache=True, inline="always")
def _row_lin(states, r, slot_word, slot_shift, slot_mask, own_r):
    """The linear part of the owner hash of ``states[r]``: the sum of each
    slot's count times its constant ``own_r[s]`` (wrapping, mod 2**64), so it
    does not depend on the bit layout."""
    lin = np.uint64(0)
    for s in range(len(slot_word)):
        lin += ((states[r, slot_word[s]] >> slot_shift[s]) & slot_mask[s]) * own_r[s]
    return lin


@njit(cache=True)
def row_owners(states, n, slot_word, slot_shift, slot_mask, own_r, nparts, out):
    """The partition (``0 .. nparts-1``) of rows ``0 .. n-1`` into *out*
    (``mix(lin) mod nparts``; the same in every process and on every platform,
    see :func:`analysis.explore.compiled.partition.owner_of_counts`)."""
    for r in range(n):
        out[r] = np.int64(_mix(_row_lin(states, r, slot_word, slot_shift, slot_mask, own_r)) % np.uint64(nparts))


@njit(cache=True, inline="always")
def _row_lin3(a, b, r, slot_word, slot_shift, slot_mask, own_r):
    """:func:`_row_lin` of ``a[b, r]`` (a 3-d buffer)."""
    lin = np.uint64(0)
    for s in range(len(slot_word)):
        lin += ((a[b, r, slot_word[s]] >> slot_shift[s]) & slot_mask[s]) * own_r[s]
    return lin


@njit(cache=True)
def _undo(states, nwords, table, parent_arc, s0, n_states, rank, elems, e0, n_elems, kb):
    """Undo a node's rows ``s0 ..`` and table entries (newest first: the table is restored
    exactly) and the ranks ``e0 ..`` it gave."""
    for r in range(n_states - 1, s0 - 1, -1):
        _unlink(states, nwords, table, r, kb)
        parent_arc[r + 1] = 0
    for e in range(e0, n_elems):
        rank[elems[e]] = -1


@njit(cache=True, inline="always")
def _read_back(cbits, w, cand, qb, nc):
    """Append the members of word *w* of bit set *cbits* to ``cand[qb, nc:]``,
    ascending, and clear the word; returns the new count."""
    bits = cbits[w]
    cbits[w] = 0
    while bits:
        cand[qb, nc] = (w << 6) + np.int64(trailing_zeros(bits))
        nc += 1
        bits &= bits - np.uint64(1)
    return nc


@njit(cache=True)
def expand(states, nwords, table, counts, out_start, parent_arc, arc_dst, arc_bid, rank, elems,
           group_of, pre_ptr, pre_word, pre_m, pre_t, pre_span,
           eff_ptr, eff, eff_slot,
           inh_ptr, inh_lo, inh_hi, inh_weight, rst_ptr, rst_lo, rst_hi,
           slot_word, slot_shift, slot_mask, trig_ptr, trig_u, always_u, use_triggers, trig_rec, tdem_ptr, tdem,
           bit_slot, bit_fmask, bit_gbase, grp_slot, kb, limit_nodes, limit_arcs, max_nodes_in_batch, info,
           nparts, me, own_r, own_d, out_rows, out_owner, out_n, out_cache, sym_map):
    """Expand nodes from ``counts[0]`` (the next node, from 1) on.

    ``counts`` = [next node, states, arcs, elements]; ``out_start[k]`` is the
    first arc (0-based) of node *k*; ``parent_arc[k]`` the arc (from 1) that
    found node *k*; arcs store the target node and the binding element's rank
    in order of first appearance (``rank[u]``, ``elems`` the inverse).  Table
    entries: :mod:`.table` (*kb* > 0: entries hold their row).

    Enabling: with *use_triggers*, only the unfolded transitions listed under
    a marked slot (``trig_u[trig_ptr[s]:trig_ptr[s+1]]``, each under one slot
    it demands) and those demanding nothing (*always_u*) are checked; else
    all are.  The marked slots are read from the row's set bits
    (``bit_slot[64 * word + bit]`` is the slot of a bit), so the scan costs
    the marked slots, not all of them.  A marked slot's candidates are
    checked in one sequential read of ``trig_rec`` (per position of
    ``trig_u``: the transition and its first demand left, the trigger's own
    demand of one token being met) and, for the few with more, ``tdem``
    (:mod:`.demands`); the enabled ones go into a bit set over *u*, read
    back in ascending order.  The enabled ones of the best priority group
    (``group_of[u]``, ascending) occur, in order of *u*.  A
    node's successors are built and hashed, and their table entries
    prefetched, before any is looked up; and the next node's are made (into
    the other of two scratch buffers) before this node's are looked up, so
    the memory reads overlap with work.

    Demands and effects come in place: a demand is met when its field lies in
    a range, ``(row & pre_m) - pre_t <= pre_span`` unsigned (as do ``trig_rec``
    and ``tdem``: :mod:`.demands`); a group's field, found under its first
    member, marks member ``grp_slot[bit_gbase[bit] + value]`` (``bit_fmask[bit]``:
    the field of a bit, in place).  Row *j* of ``eff`` is an effect's word, its
    increase and decrease shifted likewise (one of them 0) and the field's
    mask, read together; every increase fits its field's mask (the driver
    widens first).

    Partitions (*nparts* > 1; the single-process run passes 1 and empty
    arrays, and pays one test of a constant per node and per successor): a
    successor whose owner (:func:`row_owners`; computed from the parent's
    linear sum plus ``own_d[u]``, the firing's change to it, or in full when
    ``own_d[u]`` is the flag 0 of a transition with resets) is not *me* is
    not looked up: its row goes to ``out_rows[out_n[0]]`` with its owner in
    ``out_owner``, and its arc's target is ``-(position + 1)``.  With a
    non-empty *out_cache* (a direct-mapped cache of rows sent before: words,
    then 1 when used), a row found there is not sent again (its arc's target
    is then -1: only for runs that keep no arcs).

    Symmetry (*sym_map* not empty: row *g* maps each slot to its image under
    the *g*-th permutation of a group, the identity left out): each successor
    is replaced by its least image under the group (:func:`_least_image`)
    before it is hashed, so the nodes are the orbits' representatives.  The
    fields of the slots of one orbit must be equally wide.

    Returns a status code; ``info[0]`` carries the slot of an overflow.
    """
    # Long by design: the compiled hot loop (numba): the look-ups, the node's transaction and the pipeline of two nodes in one function so that nothing escapes to the heap.
    k = counts[0]
    n_states = counts[1]
    n_arcs = counts[2]
    n_elems = counts[3]
    U = len(pre_ptr) - 1
    W = max(U, 1)
    # (the least room of the arrays that grow together: one may have grown in a growth that failed)
    cap_rows = min(states.shape[0], len(out_start) - 2, len(parent_arc) - 2)
    cap_arcs = min(len(arc_dst), len(arc_bid))
    tmask = np.uint64(len(table) - 1)
    parted = nparts > 1
    cand = np.empty((2, W), dtype=np.int64)
    hs = np.empty((2, W), dtype=np.uint64)
    own = np.ones((2, W if parted else 1), dtype=np.int64)  # 1: look up here; 0: to the outbox
    scratch = np.empty((2, W, nwords), dtype=np.uint64)
    cbits = np.zeros((U + 63) // 64 if use_triggers else 1, dtype=np.uint64)
    few_words = len(cbits) <= 64
    grouped = len(grp_slot) > 0
    more = len(tdem) > 0  # some candidate has demands past its first (merged) one
    nb = _node_bits(kb)
    nmask = (np.uint64(1) << nb) - np.uint64(1)
    # entries that hold their row name at most nmask nodes (the driver then turns to fingerprints)
    node_cap = min(limit_nodes, np.int64(nmask)) if kb else limit_nodes
    plain = len(inh_lo) == 0 and (U == 0 or group_of[U - 1] == group_of[0])  # (group_of ascends)
    resets = len(rst_lo) > 0
    sym_img = np.zeros((2, nwords), dtype=np.uint64)
    unparts = np.uint64(max(nparts, 1))
    n_out = out_n[0]
    done = 0
    status = BATCH
    b = 0          # the buffer of node k
    ahead = 0      # 1 when node k's successors are made (in buffer b) and not yet looked up
    ne = 0         # how many node k has
    nq = 0
    plin = np.uint64(0)
    while True:
        if k > n_states:
            status = DONE
            break
        if done >= max_nodes_in_batch:
            status = BATCH
            break
        # room for the worst case: every unfolded transition gives a new node
        if n_states + U + 1 > cap_rows or n_arcs + U > cap_arcs or (n_states + U + 1) * 4 > len(table) * 3:
            status = GROW
            break
        if parted and n_out + U > out_rows.shape[0]:
            status = GROW
            break
        if node_cap < limit_nodes and n_states + U + 1 > node_cap:
            status = GROW  # entries that hold their row would name too many nodes
            break
        # -- make the successors of node q = k + ahead into buffer qb: those of node k
        # first, then (ahead = 1) those of the next node, before node k's are looked up, so
        # that the memory reads of one overlap the work of the other (node q's row exists
        # and look-ups only append rows); an overflow of the next node is met again as its own
        q = k + ahead
        qb = (b + ahead) & 1
        made = False
        if q <= n_states and done + ahead < max_nodes_in_batch:
            cur = q - 1
            # the enabled unfolded transitions, in order
            nc = 0
            if use_triggers:
                # the enabled candidates as a bit set over u, read back in ascending order; the
                # candidates of a marked slot are checked in one sequential read of their demands
                # (tdem: in trig_u's order, a demand of one token on the marked slot left out)
                # (cbits is all 0 here: read back, each word is cleared; with at most 64 words,
                # summ has a bit per word that may be set, so only those are read back)
                summ = np.uint64(0)
                # the marked slots from the set bits of the row: a field's bits are cleared once seen
                for w in range(nwords):
                    bits = states[cur, w]
                    while bits:
                        pos = (np.uint64(w) << np.uint64(6)) + trailing_zeros(bits)
                        fm = bit_fmask[pos]  # (the next bit found waits on this load only)
                        bits &= ~fm
                        s = bit_slot[pos]
                        if grouped:
                            g = bit_gbase[pos]
                            if g:  # a group's field: its value names the marked member
                                s = grp_slot[g + ((states[cur, w] & fm) >> slot_shift[s])]
                        for i in range(np.uint64(trig_ptr[s]), np.uint64(trig_ptr[s + np.uint64(1)])):
                            # (unsigned indices: no wrap-around code) the first demand without a
                            # branch, the others (rare) after it
                            rec = trig_rec[i, 0]
                            ok = (states[cur, rec & _LO] & trig_rec[i, 1]) - trig_rec[i, 2] <= trig_rec[i, 3]
                            if more and tdem_ptr[i] != tdem_ptr[i + np.uint64(1)]:
                                for j in range(np.uint64(tdem_ptr[i]), np.uint64(tdem_ptr[i + np.uint64(1)])):
                                    if (states[cur, tdem[j, 0]] & tdem[j, 1]) - tdem[j, 2] > tdem[j, 3]:
                                        ok = False
                            t = rec >> np.uint64(32)
                            cw = t >> np.uint64(6)
                            cbits[cw] |= np.uint64(ok) << (t & np.uint64(63))
                            summ |= np.uint64(ok) << (cw & np.uint64(63))
                for i in range(len(always_u)):  # they demand nothing
                    t = always_u[i]
                    cbits[t >> 6] |= np.uint64(1) << np.uint64(t & 63)
                    summ |= np.uint64(1) << np.uint64((t >> 6) & 63)
                if few_words:
                    while summ:
                        w = np.int64(trailing_zeros(summ))
                        summ &= summ - np.uint64(1)
                        nc = _read_back(cbits, w, cand, qb, nc)
                else:
                    for w in range(len(cbits)):
                        if cbits[w]:
                            nc = _read_back(cbits, w, cand, qb, nc)
            else:
                for u in range(U):
                    cand[qb, u] = u
                nc = U
            nq = 0
            best = -1
            if use_triggers and plain:
                nq = nc  # one priority group, no inhibitor arcs: every candidate read back is enabled
            else:
                for i in range(nc):
                    u = cand[qb, i]
                    if best >= 0 and group_of[u] != best:
                        break  # a worse priority group: the best one has enabled transitions
                    ok = True
                    if not use_triggers:  # (with triggers, the demands are met already)
                        for j in range(pre_ptr[u], pre_ptr[u + 1]):
                            if (states[cur, pre_word[j]] & pre_m[j]) - pre_t[j] > pre_span[j]:  # outside the range
                                ok = False
                                break
                        if not ok:
                            continue
                    for j in range(inh_ptr[u], inh_ptr[u + 1]):
                        tot = np.uint64(0)
                        for s in range(inh_lo[j], inh_hi[j]):
                            tot += (states[cur, slot_word[s]] >> slot_shift[s]) & slot_mask[s]
                            if tot >= inh_weight[j]:  # before a sum could wrap: each field < 2**63
                                break
                        if tot >= inh_weight[j]:
                            ok = False
                            break
                    if not ok:
                        continue
                    best = group_of[u]
                    cand[qb, nq] = u
                    nq += 1
            # fire each into a scratch row, hash it and prefetch its table entry
            made = True
            if parted:
                plin = _row_lin(states, cur, slot_word, slot_shift, slot_mask, own_r)
            for i in range(nq):
                u = cand[qb, i]
                for w in range(nwords):
                    scratch[qb, i, w] = states[cur, w]
                if resets:
                    for j in range(rst_ptr[u], rst_ptr[u + 1]):
                        for s in range(rst_lo[j], rst_hi[j]):
                            scratch[qb, i, slot_word[s]] &= ~(slot_mask[s] << slot_shift[s])
                for j in range(eff_ptr[u], eff_ptr[u + 1]):
                    # an increase or a decrease (the other is 0): no branch on which
                    w = np.int64(eff[j, 0])
                    add = eff[j, 1]
                    m = eff[j, 3]
                    x = scratch[qb, i, w]
                    if x & m > m - add:  # the field would pass its mask (never when add is 0)
                        info[0] = eff_slot[j]
                        made = False
                        break
                    scratch[qb, i, w] = x + add - eff[j, 2]  # never below 0: the demand is there
                if not made:
                    break
                if len(sym_map):
                    _least_image(scratch, qb, i, nwords, sym_map, slot_word, slot_shift, slot_mask, bit_slot, sym_img)
                if parted:
                    d = own_d[u]
                    # (in full after a transition with resets, or when the row was replaced by its least image)
                    lin = plin + d if d and not len(sym_map) else _row_lin3(scratch, qb, i, slot_word, slot_shift,
                                                                             slot_mask, own_r)
                    o = np.int64(_mix(lin) % unparts)
                    if o != me:
                        own[qb, i] = 0
                        hs[qb, i] = np.uint64(o)
                        continue
                    own[qb, i] = 1
                h = _hash_row3(scratch, qb, i, nwords)
                hs[qb, i] = h
                _prefetch_row(table, h & tmask)
            if not made and ahead == 0:
                status = OVERFLOW
                break
        if ahead == 0:
            # node k's successors are made: loop again to make the next node's, then look up
            ne = nq
            ahead = 1
            continue
        ne_next = nq
        # -- find or add node k's successors, in order --------------------------------
        stop = 0
        s0 = n_states
        a0 = n_arcs
        e0 = n_elems
        o0 = n_out
        for i in range(ne):
            u = cand[b, i]
            h = hs[b, i]
            dst = 0
            if parted and own[b, i] == 0:
                dst = -1
                send = True
                if len(out_cache):
                    c = _hash_row3(scratch, b, i, nwords) & np.uint64(len(out_cache) - 1)
                    if out_cache[c, nwords] != 0:
                        send = False
                        for w in range(nwords):
                            if out_cache[c, w] != scratch[b, i, w]:
                                send = True
                                break
                    if send:
                        for w in range(nwords):
                            out_cache[c, w] = scratch[b, i, w]
                        out_cache[c, nwords] = 1
                if send:
                    for w in range(nwords):
                        out_rows[n_out, w] = scratch[b, i, w]
                    out_owner[n_out] = np.int64(h)
                    n_out += 1
                    dst = -n_out
            p = h & tmask
            tag = _tag(h, scratch[b, i, 0], kb)
            while dst == 0:
                e = table[p]
                if e == 0:
                    break
                if e >> nb == tag:
                    r = np.int64(e & nmask) - 1
                    same = True
                    if not kb:  # a fingerprint: the row itself is compared
                        for w in range(nwords):
                            if states[r, w] != scratch[b, i, w]:
                                same = False
                                break
                    if same:
                        dst = r + 1
                        break
                p = (p + np.uint64(1)) & tmask
            if dst == 0:
                if n_states == node_cap:
                    stop = LIMIT_NODES if node_cap == limit_nodes else GROW
                    break
                r = n_states
                for w in range(nwords):
                    states[r, w] = scratch[b, i, w]
                table[p] = (tag << nb) | np.uint64(r + 1)
                n_states += 1
                dst = r + 1
                parent_arc[dst] = n_arcs + 1
            e = rank[u]
            if e < 0:
                e = n_elems
                rank[u] = e
                elems[e] = u
                n_elems += 1
            arc_dst[n_arcs] = dst
            arc_bid[n_arcs] = e
            n_arcs += 1
        if stop == 0 and limit_arcs >= 0 and n_arcs > limit_arcs:
            stop = LIMIT_ARCS
        if stop:
            _undo(states, nwords, table, parent_arc, s0, n_states, rank, elems, e0, n_elems, kb)
            n_states = s0
            n_arcs = a0
            n_out = o0
            n_elems = e0
            status = stop
            break
        out_start[k + 1] = n_arcs
        k += 1
        done += 1
        b ^= 1
        ne = ne_next
        ahead = 1 if made else 0
    counts[0] = k
    counts[1] = n_states
    counts[2] = n_arcs
    counts[3] = n_elems
    out_n[0] = n_out
    return status
