"""The unfolding in a layout's terms: what the compiled kernel reads of the net.

:class:`~.explore.CompiledExplorer` turns its unfolding's demands and effects
into arrays over the packed rows of its :class:`~.layout.Layout`, again after
every re-layout:

- each demand as a range of its field, in place (:func:`_demand_ranges`): at
  least a count for a slot of its own, exactly the code for a member of a
  group of exclusive slots;
- each firing's changes per field (:func:`_field_effects`): a group's members'
  changes summed into one change of its index;
- the trigger lists of the enabling scan (:func:`_triggers`) with the
  candidates' demands in their order (:func:`_trigger_demands`), the
  exact-value demands on one word merged into one read (:func:`_merged_demands`);
- the slot of each bit (:func:`_bit_slots`) and the members of each group's
  field (:func:`_group_tables`).
"""

from __future__ import annotations

import numpy as np

from cpn.unfold import Unfolding

from .layout import Layout

def _bit_slots(lay: Layout) -> np.ndarray:
    """The slot of each bit of a packed row (``64 * word + bit``; 0 for bits no field uses;
    a group's field: its first member's)."""
    out = np.zeros(64 * lay.nwords, dtype=np.uint64)  # (unsigned: the kernel indexes with it)
    for s in np.flatnonzero(lay.lead == np.arange(len(lay.lead))).tolist():
        lo = 64 * int(lay.word[s]) + int(lay.shift[s])
        out[lo:lo + int(lay.widths[s])] = s
    return out


def _group_tables(lay: Layout) -> tuple[np.ndarray, np.ndarray]:
    """``(grp_base, grp_slot)``: per slot, 0 or (a group's first member) where its
    members start in *grp_slot*, which lists them by code after two 0s (empty
    without groups), so that ``grp_slot[grp_base[s] + value]`` is the member a
    group's field marks.  Unsigned, as the kernel indexes with them.

    >>> [a.tolist() for a in _group_tables(Layout([1] * 5, groups=[(1, 3), (0, 2, 4)]))]
    [[3, 1, 0, 0, 0], [0, 0, 1, 3, 0, 2, 4]]
    """
    base = np.zeros(len(lay.lead), dtype=np.uint64)
    table: list[int] = [0, 0] if lay.groups else []
    for g in lay.groups:
        base[g[0]] = len(table) - 1  # (code 1 is the first member)
        table.extend(g)
    return base, np.array(table, dtype=np.uint64)


def _demand_ranges(lay: Layout, slot: np.ndarray, count: np.ndarray) -> tuple[np.ndarray, ...]:
    """``(word, mask, lo, span)`` of each demand (*count* tokens on *slot*), in place:
    met when ``(row[word] & mask) - lo <= span`` (unsigned).  A slot of its own:
    at least *count*; a group's member: its code, for a demand of one token; a
    demand no field value meets: *lo* past the mask.

    >>> lay = Layout([2, 1, 1], groups=[(1, 2)])  # slot 0: bits 0-1; slots 1, 2: codes 1, 2 in bits 2-3
    >>> [a.tolist() for a in _demand_ranges(lay, np.array([0, 2, 2, 0]), np.array([1, 1, 2, 4]))]
    [[0, 0, 0, 0], [3, 12, 12, 3], [1, 8, 13, 4], [2, 0, 0, 0]]
    """
    c = count.astype(np.uint64)
    m = lay.mask[slot]
    code = lay.code[slot]
    sh = lay.shift[slot].astype(np.uint64)
    own = code == 0
    never = np.where(own, c > m, c > 1)
    need = np.where(own, c, code)
    m_in = m << sh
    lo = np.where(never, m_in + np.uint64(1), np.where(never, 0, need) << sh)
    span = np.where(never | ~own, np.uint64(0), m_in - lo)
    return lay.word[slot], m_in, lo.astype(np.uint64), span.astype(np.uint64)


def _field_effects(u: Unfolding, lay: Layout) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(eff_ptr, eff_slot, delta)``: each unfolded transition's changes per field (the
    unfolding's own without groups; a group's members' changes summed into its
    field's, times their codes, under its first member: a move from one member to
    another is one change of the index)."""
    if not lay.groups or len(u.eff_slot) == 0:
        return u.eff_ptr, u.eff_slot, u.eff_delta
    U = len(u.eff_ptr) - 1
    owner = np.repeat(np.arange(U, dtype=np.int64), np.diff(u.eff_ptr))
    lead = lay.lead[u.eff_slot]
    fd = np.where(lay.code[u.eff_slot] == 0, u.eff_delta, u.eff_delta * lay.code[u.eff_slot].astype(np.int64))
    key = owner * len(lay.lead) + lead
    uniq, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    total = np.zeros(len(uniq), dtype=np.int64)
    np.add.at(total, inverse.reshape(-1), fd)
    order = np.argsort(first, kind="stable")  # each transition's fields in the order first met
    keep = order[total[order] != 0]
    slot = lead[first[keep]]
    ptr = np.zeros(U + 1, dtype=np.int64)
    np.cumsum(np.bincount(owner[first[keep]], minlength=U), out=ptr[1:])
    return ptr, slot.astype(np.int64), total[keep]


def _triggers(u: Unfolding, marked: np.ndarray | None = None) -> tuple:
    """``(trig_ptr, trig_u, always_u, use)``: each unfolded transition listed
    under one slot it demands, those demanding nothing apart.

    The slot is the least often marked one: by *marked* (per slot, the share
    of the states found so far that mark it) when given, else the one whose
    place has the most colours.  Triggers are used when they are expected to
    leave fewer than half of the unfolded transitions to check (with
    *marked*), else when there are more than twice as many unfolded
    transitions as slots.  They change which transitions are checked, never
    which are enabled nor their order."""
    S, U = u.num_slots, u.num_transitions
    sampled = marked is not None
    if marked is None:
        marked = 1.0 / np.maximum(1, np.diff(u.place_lo)[u.slot_place]) if S else np.zeros(0)
    trig = np.full(U, -1, dtype=np.int64)
    counts = np.diff(u.pre_ptr)
    has = np.flatnonzero(counts > 0)
    if len(has):
        # per transition, its pre slot of least share (the first of equals): a segmented arg-min
        share = marked[u.pre_slot]
        owner = np.repeat(np.arange(U), counts)
        order = np.lexsort((np.arange(len(share)), share, owner))
        firsts = order[np.searchsorted(owner[order], has)]
        trig[has] = u.pre_slot[firsts]
    listed = np.flatnonzero(trig >= 0)
    order = listed[np.argsort(trig[listed], kind="stable")]
    trig_u = order.astype(np.int64)
    trig_ptr = np.searchsorted(trig[order], np.arange(S + 1)).astype(np.int64)
    always = np.flatnonzero(trig < 0).astype(np.int64)
    if sampled and len(listed):
        use = float(marked[trig[listed]].sum()) + len(always) < U / 2
    else:
        use = U > 2 * S
    return trig_ptr, trig_u, always, bool(use)


def _trigger_demands(u: Unfolding, triggers: tuple, pre_word: np.ndarray, pre_m: np.ndarray,
                     pre_t: np.ndarray, pre_span: np.ndarray,
                     pre_field: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(trig_rec, tdem_ptr, tdem)``: the demands of the listed transitions in
    the order of ``trig_u``, so that the kernel checks the candidates of a
    marked slot in one sequential read.  A demand of one token on the trigger
    slot itself is left out (the slot is marked when its candidates are
    checked).  Row *i* of ``trig_rec`` is ``(u << 32 | word, mask, lo, span)``:
    the transition at position *i* of ``trig_u`` and its first demand left, as a
    range in place (as ``pre_word``, ``pre_m``, ``pre_t``, ``pre_span``, see
    :func:`_demand_ranges`; word, mask, lo and span 0, always met, when none is left);
    rows ``tdem_ptr[i] .. tdem_ptr[i + 1] - 1`` of ``tdem`` are its other
    demands, ``(word, mask, lo, span)`` each.  All ``uint64``.

    >>> import cpn
    >>> from cpn.unfold import unfold
    >>> top = cpn.Module("M")
    >>> p = top.place("p", cpn.UNIT, init=[()])
    >>> q = top.place("q", cpn.UNIT, init=[(), ()])
    >>> t = top.transition("t"); _ = top.arc(p, t, ()), top.arc(q, t, cpn.ms((), ()))
    >>> u = unfold(cpn.Net(top))
    >>> [int(s) for s in u.pre_slot], [int(c) for c in u.pre_count]
    ([0, 1], [1, 2])
    >>> trig = _triggers(u)  # t listed under slot 0 (p)
    >>> rec, ptr, dem = _trigger_demands(u, trig, np.array([0, 0]), np.array([1, 6], dtype=np.uint64),
    ...                                  np.array([1, 4], dtype=np.uint64), np.array([0, 2], dtype=np.uint64))
    >>> rec.tolist(), [int(x) for x in ptr], dem.tolist()  # q's demand of 2 (4 to 6 under mask 6) is left
    ([[0, 6, 4, 2]], [0, 0], [])
    """
    trig_ptr, trig_u = triggers[0], triggers[1]
    counts = np.diff(u.pre_ptr)
    slot_of = np.repeat(np.arange(len(trig_ptr) - 1), np.diff(trig_ptr))  # trigger slot per position
    # the pre rows of each listed transition, in trig_u order
    lens = counts[trig_u]
    starts = np.repeat(u.pre_ptr[trig_u], lens)
    offs = np.arange(int(lens.sum())) - np.repeat(np.cumsum(lens) - lens, lens)
    rows = starts + offs
    pos = np.repeat(np.arange(len(trig_u)), lens)
    keep = ~((u.pre_slot[rows] == slot_of[pos]) & (u.pre_count[rows] == 1))
    rows, pos = rows[keep], pos[keep]
    pos, dw, dm, dl, ds = _merged_demands(pos, pre_word[rows], pre_m[rows], pre_t[rows], pre_span[rows],
                                          None if pre_field is None else pre_field[rows])
    first = np.ones(len(pos), dtype=bool)
    first[1:] = pos[1:] != pos[:-1]
    rec = np.zeros((len(trig_u), 4), dtype=np.uint64)
    rec[:, 0] = trig_u.astype(np.uint64) << np.uint64(32)
    rec[pos[first], 0] |= dw[first].astype(np.uint64)
    for col, a in enumerate((dm, dl, ds), start=1):
        rec[pos[first], col] = a[first]
    rest = ~first
    ptr = np.searchsorted(pos[rest], np.arange(len(trig_u) + 1)).astype(np.uint64)
    dem = np.empty((int(rest.sum()), 4), dtype=np.uint64)
    for col, a in enumerate((dw, dm, dl, ds)):
        dem[:, col] = a[rest]
    return rec, ptr, dem


def _merged_demands(pos: np.ndarray, word: np.ndarray, mask: np.ndarray, lo: np.ndarray, span: np.ndarray,
                    field: np.ndarray | None) -> tuple[np.ndarray, ...]:
    """The demands ``(pos, word, mask, lo, span)`` (ranges, :func:`_demand_ranges`) with the
    exact-value ones (span 0) of one position and one word merged into one: the field
    values side by side, checked in one read, ``row & mask == lo``.  Two on one field
    (*field*: per demand, the slot whose field it reads) or one that no value meets
    make the merged one never met (mask 0, lo 1).  Sorted by position (stable).

    >>> a = lambda *x: np.array(x, dtype=np.uint64)
    >>> out = _merged_demands(np.array([0, 0, 0]), np.array([0, 0, 0]), a(3, 12, 48), a(1, 8, 16), a(2, 0, 0), None)
    >>> [x.tolist() for x in out]   # the demands on bits 2-3 and 4-5 merged; the range kept
    [[0, 0], [0, 0], [3, 60], [1, 24], [2, 0]]
    """
    eq = span == 0
    if len(np.unique(pos[eq])) == int(eq.sum()):  # no position has two: nothing to merge
        order = np.argsort(pos, kind="stable")
        return pos[order], word[order], mask[order], lo[order], span[order]
    ep, ew, em, el = pos[eq], word[eq], mask[eq], lo[eq]
    order = np.lexsort((ew, ep))
    ep, ew, em, el = ep[order], ew[order], em[order], el[order]
    start = np.ones(len(ep), dtype=bool)
    start[1:] = (ep[1:] != ep[:-1]) | (ew[1:] != ew[:-1])
    idx = np.flatnonzero(start)
    gm = np.bitwise_or.reduceat(em, idx) if len(idx) else em[:0]
    gl = np.bitwise_or.reduceat(el, idx) if len(idx) else el[:0]
    group = np.cumsum(start) - 1
    bad = (el & ~em) != 0  # a value past its field's mask: never met
    if field is not None:
        ef = field[eq][order]
        fo = np.lexsort((ef, ep))
        same = np.zeros(len(ep), dtype=bool)
        same[fo[1:]] = (ep[fo][1:] == ep[fo][:-1]) & (ef[fo][1:] == ef[fo][:-1])
        bad |= same
    never = np.zeros(len(idx), dtype=bool)
    np.logical_or.at(never, group, bad)
    gm[never] = 0
    gl[never] = 1
    out_pos = np.concatenate([pos[~eq], ep[idx]])
    cols = (np.concatenate([word[~eq], ew[idx]]), np.concatenate([mask[~eq], gm]),
            np.concatenate([lo[~eq], gl]), np.concatenate([span[~eq], np.zeros(len(idx), dtype=np.uint64)]))
    order = np.argsort(out_pos, kind="stable")
    return (out_pos[order],) + tuple(c[order] for c in cols)
