"""The dependency arrays of stubborn sets over an unfolding, built once (numpy and numba).

Elements are the unfolded transitions (binding elements) of a
:class:`cpn.unfold.Unfolding`.  The relations are those of
:class:`analysis.reduce.stubborn._Bindings`, in the same order, so that the
compiled search (:mod:`analysis.explore.compiled.stubborn`) visits elements as
the Python one does:

* ``conf_ptr, conf``: for each element, the elements in conflict with it
  (one may disable the other, or their effects do not commute), ascending,
  itself left out; ``len`` of a row is the element's *cost* as a seed;
* ``inc_ptr, inc``: for each slot, its producers (the elements that increase
  or reset it), ascending: the enablers of an element whose demand on the
  slot is not met;
* ``ihc_ptr, ihc``: for each inhibitor arc (entry of ``u.inh_ptr``), the
  elements that decrease or reset one of its slots, ascending: the enablers
  of an element that the inhibitor blocks;
* ``seed_order``: the elements by (cost, index), and ``seed_rank`` its inverse;
* ``is_vis``, ``vis``: with visible slots, the elements that change one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from cpn.errors import CPNError

__all__ = ["Dependencies", "TooManyDependencies", "dependencies", "MAX_CONFLICTS"]

#: the most conflict entries (over all elements) the compiled stubborn sets keep (4 bytes each)
MAX_CONFLICTS = 1 << 26


class TooManyDependencies(CPNError):
    """The conflict relation of an unfolding is too large to keep as arrays."""


@dataclass(frozen=True)
class Dependencies:
    """The arrays (see the module docstring): pointers ``int64``, the lists of elements ``int32``
    (``conf``, ``inc``, ``ihc``), ``is_vis`` ``bool``."""

    conf_ptr: np.ndarray
    conf: np.ndarray
    inc_ptr: np.ndarray
    inc: np.ndarray
    ihc_ptr: np.ndarray
    ihc: np.ndarray
    seed_order: np.ndarray
    seed_rank: np.ndarray
    is_vis: np.ndarray
    vis: np.ndarray

    @property
    def nbytes(self) -> int:
        return sum(getattr(self, f).nbytes for f in self.__dataclass_fields__)


def _range_pairs(ptr: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(element, slot)`` for every slot of every range ``lo[j] .. hi[j]-1`` of the CSR *ptr*."""
    e_of = np.repeat(np.arange(len(ptr) - 1, dtype=np.int64), np.diff(ptr))
    lens = (hi - lo).astype(np.int64)
    total = int(lens.sum())
    if total == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    before = np.concatenate([[0], np.cumsum(lens)[:-1]])
    slots = np.repeat(lo.astype(np.int64) - before, lens) + np.arange(total, dtype=np.int64)
    return np.repeat(e_of, lens), slots


def _csr(rows: np.ndarray, cols: np.ndarray, n_rows: int, n_cols: int) -> tuple[np.ndarray, np.ndarray]:
    """The CSR of the set of pairs ``(rows[i], cols[i])``: each row's columns ascending, once."""
    keys = np.unique(rows.astype(np.int64) * max(n_cols, 1) + cols.astype(np.int64))
    r = keys // max(n_cols, 1)
    ptr = np.searchsorted(r, np.arange(n_rows + 1)).astype(np.int64)
    return ptr, (keys - r * max(n_cols, 1)).astype(np.int64)


def _both(e: np.ndarray, s: np.ndarray, U: int, S: int) -> tuple[tuple, tuple]:
    """The element -> slots CSR of the pairs and its transpose slot -> elements."""
    return _csr(e, s, U, S), _csr(s, e, S, U)


def dependencies(u: Any, visible_slots: Any = None, max_conflicts: int = MAX_CONFLICTS) -> Dependencies:
    """The :class:`Dependencies` of unfolding *u* (*visible_slots*: slot indices, or ``None``).

    Raises :class:`TooManyDependencies` when the conflict relation has more
    than *max_conflicts* entries."""
    U, S = u.num_transitions, u.num_slots
    pre_e = np.repeat(np.arange(U, dtype=np.int64), np.diff(u.pre_ptr))
    pre_s = u.pre_slot.astype(np.int64)
    eff_e = np.repeat(np.arange(U, dtype=np.int64), np.diff(u.eff_ptr))
    eff_s = u.eff_slot.astype(np.int64)
    neg = u.eff_delta < 0
    rst_e, rst_s = _range_pairs(u.rst_ptr, u.rst_lo, u.rst_hi)
    inh_e, inh_s = _range_pairs(u.inh_ptr, u.inh_lo, u.inh_hi)
    cat = np.concatenate
    pre = _both(pre_e, pre_s, U, S)                                                     # readers
    dr = _both(cat([eff_e[neg], rst_e]), cat([eff_s[neg], rst_s]), U, S)                # decreasers
    ir = _both(cat([eff_e[~neg], rst_e]), cat([eff_s[~neg], rst_s]), U, S)              # increasers
    inh = _both(inh_e, inh_s, U, S)                                                     # inhibited
    chg = _both(cat([eff_e, rst_e]), cat([eff_s, rst_s]), U, S)                         # changers
    rst = _both(rst_e, rst_s, U, S)                                                     # resetters
    di = _both(eff_e, eff_s, U, S)
    # conflicts(e), as _Bindings.conflicts: each relation is (e's slots of one kind, their elements of another)
    rel = (pre[0] + dr[1], dr[0] + pre[1], inh[0] + ir[1], ir[0] + inh[1], rst[0] + chg[1], di[0] + rst[1])
    args = tuple(a for r in rel for a in r)
    counts = np.zeros(U + 1, dtype=np.int64)
    _conflicts(U, counts, np.zeros(0, np.int32), False, *args)
    conf_ptr = np.concatenate([[0], np.cumsum(counts[:U])]).astype(np.int64)
    if conf_ptr[-1] > max_conflicts:
        raise TooManyDependencies(
            f"net {u.net.name}: the conflict relation of its {U} binding elements has {int(conf_ptr[-1])} "
            f"entries, more than the {max_conflicts} the compiled stubborn sets keep as arrays")
    conf = np.zeros(int(conf_ptr[-1]), dtype=np.int32)
    _conflicts(U, conf_ptr, conf, True, *args)
    ihc_ptr, ihc = _inhibitor_consumers(u.inh_lo.astype(np.int64), u.inh_hi.astype(np.int64), *dr[1], U)
    cost = np.diff(conf_ptr)
    seed_order = np.lexsort((np.arange(U), cost)).astype(np.int64)
    seed_rank = np.empty(U, dtype=np.int64)
    seed_rank[seed_order] = np.arange(U)
    is_vis = np.zeros(U, dtype=np.bool_)
    if visible_slots is not None:
        vs = np.zeros(S, dtype=np.bool_)
        vs[np.asarray(sorted(visible_slots), dtype=np.int64)] = True
        cp, cs = chg[0]
        if len(cs):
            hit = vs[cs]
            is_vis[np.unique(np.repeat(np.arange(U), np.diff(cp))[hit])] = True
    return Dependencies(conf_ptr, conf, ir[1][0], ir[1][1].astype(np.int32), ihc_ptr,
                        ihc.astype(np.int32), seed_order, seed_rank, is_vis,
                        np.flatnonzero(is_vis).astype(np.int64))


@njit(cache=True, inline="always")
def _gather(e, eptr, eidx, sptr, sidx, stamp, tag, buf, n):
    for j in range(eptr[e], eptr[e + 1]):
        s = eidx[j]
        for i in range(sptr[s], sptr[s + 1]):
            x = sidx[i]
            if stamp[x] != tag:
                stamp[x] = tag
                buf[n] = x
                n += 1
    return n


@njit(cache=True)
def _conflicts(U, ptr, out, fill, a0, a1, a2, a3, b0, b1, b2, b3, c0, c1, c2, c3, d0, d1, d2, d3,
               e0, e1, e2, e3, f0, f1, f2, f3):
    """Count (``fill`` false: into ``ptr[e]``) or write (into ``out[ptr[e]:]``, ascending) the
    conflicts of every element: the union of the six relations, the element itself left out."""
    stamp = np.zeros(max(U, 1), dtype=np.int64)
    buf = np.zeros(max(U, 1), dtype=np.int64)
    for e in range(U):
        tag = e + 1
        stamp[e] = tag
        n = 0
        n = _gather(e, a0, a1, a2, a3, stamp, tag, buf, n)
        n = _gather(e, b0, b1, b2, b3, stamp, tag, buf, n)
        n = _gather(e, c0, c1, c2, c3, stamp, tag, buf, n)
        n = _gather(e, d0, d1, d2, d3, stamp, tag, buf, n)
        n = _gather(e, e0, e1, e2, e3, stamp, tag, buf, n)
        n = _gather(e, f0, f1, f2, f3, stamp, tag, buf, n)
        if fill:
            row = np.sort(buf[:n])
            out[ptr[e]:ptr[e] + n] = row
        else:
            ptr[e] = n


@njit(cache=True)
def _inhibitor_consumers(inh_lo, inh_hi, dec_ptr, dec, U):
    """For each inhibitor arc, the elements decreasing one of its slots, ascending (CSR)."""
    J = len(inh_lo)
    stamp = np.zeros(max(U, 1), dtype=np.int64)
    buf = np.zeros(max(U, 1), dtype=np.int64)
    ptr = np.zeros(J + 1, dtype=np.int64)
    for rnd in range(2):
        total = 0
        out = np.zeros(ptr[J] if rnd else 0, dtype=np.int64)
        for j in range(J):
            tag = rnd * J + j + 1
            n = 0
            for s in range(inh_lo[j], inh_hi[j]):
                for i in range(dec_ptr[s], dec_ptr[s + 1]):
                    x = dec[i]
                    if stamp[x] != tag:
                        stamp[x] = tag
                        buf[n] = x
                        n += 1
            if rnd:
                out[ptr[j]:ptr[j] + n] = np.sort(buf[:n])
            total += n
            ptr[j + 1] = total
        if rnd:
            return ptr, out
    return ptr, np.zeros(0, dtype=np.int64)  # pragma: no cover
