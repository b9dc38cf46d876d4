"""The numba functions of :mod:`cpn.sim_kernel` (imported on first use: it imports numba).

Arrays are ``int64`` unless said otherwise.  The unfolded binding elements
of transition instance *j* are ``tr_lo[j] .. tr_lo[j] + tr_n[j] - 1``; the
enabled ones are ``en_list[tr_lo[j] : tr_lo[j] + en_cnt[j]]`` (``en_pos[u]`` is
*u*'s place there), in no particular order: a step picks the *k*-th by its
enumeration key (:func:`_select`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

_N = 624
_M = 397
_UPPER = 0x80000000
_LOWER = 0x7FFFFFFF
_MATRIX = 0x9908B0DF
_MASK = 0xFFFFFFFF


@njit(cache=True)
def _twist(mt):
    for kk in range(_N - _M):
        y = (mt[kk] & _UPPER) | (mt[kk + 1] & _LOWER)
        mt[kk] = mt[kk + _M] ^ (y >> 1) ^ (_MATRIX if y & 1 else 0)
    for kk in range(_N - _M, _N - 1):
        y = (mt[kk] & _UPPER) | (mt[kk + 1] & _LOWER)
        mt[kk] = mt[kk + _M - _N] ^ (y >> 1) ^ (_MATRIX if y & 1 else 0)
    y = (mt[_N - 1] & _UPPER) | (mt[0] & _LOWER)
    mt[_N - 1] = mt[_M - 1] ^ (y >> 1) ^ (_MATRIX if y & 1 else 0)


@njit(cache=True, inline="always")
def _genrand(mt, pos):
    i = pos[0]
    if i >= _N:
        _twist(mt)
        i = 0
    y = mt[i]
    pos[0] = i + 1
    y ^= y >> 11
    y ^= (y << 7) & 0x9D2C5680
    y ^= (y << 15) & 0xEFC60000
    y ^= y >> 18
    return y & _MASK


@njit(cache=True, inline="always")
def _random(mt, pos):
    """CPython's ``random.random()`` (``random_random`` in ``_randommodule.c``)."""
    a = _genrand(mt, pos) >> 5
    b = _genrand(mt, pos) >> 6
    return (a * 67108864.0 + b) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def mt_randoms(mt, pos, n):
    """*n* draws of :func:`_random` (to test it against CPython)."""
    out = np.empty(n, dtype=np.float64)
    for i in range(n):
        out[i] = _random(mt, pos)
    return out


@njit(cache=True, inline="always")
def _is_enabled(u, counts, pre_ptr, pre_slot, pre_count, inh_ptr, inh_lo, inh_hi, inh_weight):
    for a in range(pre_ptr[u], pre_ptr[u + 1]):
        if counts[pre_slot[a]] < pre_count[a]:
            return False
    for a in range(inh_ptr[u], inh_ptr[u + 1]):
        tot = 0
        for s in range(inh_lo[a], inh_hi[a]):
            tot += counts[s]
        if tot >= inh_weight[a]:
            return False
    return True


@njit(cache=True, inline="always")
def _set(u, on, enabled, en_list, en_pos, en_cnt, grp_cnt, tr_of, tr_lo, tr_group):
    j = tr_of[u]
    base = tr_lo[j]
    if on:
        k = en_cnt[j]
        en_list[base + k] = u
        en_pos[u] = k
        en_cnt[j] = k + 1
        grp_cnt[tr_group[j]] += 1
        enabled[u] = 1
    else:
        k = en_pos[u]
        last = en_cnt[j] - 1
        w = en_list[base + last]
        en_list[base + k] = w
        en_pos[w] = k
        en_cnt[j] = last
        grp_cnt[tr_group[j]] -= 1
        enabled[u] = 0


@njit(cache=True)
def _init_enabled(counts, enabled, en_list, en_pos, en_cnt, grp_cnt,
                 tr_of, tr_lo, tr_n, tr_group, grp_ptr, grp_tr,
                 pre_ptr, pre_slot, pre_count, inh_ptr, inh_lo, inh_hi, inh_weight,
                 rst_ptr, rst_lo, rst_hi, op_ptr, op_slot, op_delta,
                 dep_ptr, dep_u, nkey, key_slot, free_rank, slot_place):
    en_cnt[:] = 0
    grp_cnt[:] = 0
    enabled[:] = 0
    for u in range(len(tr_of)):
        if _is_enabled(u, counts, pre_ptr, pre_slot, pre_count, inh_ptr, inh_lo, inh_hi, inh_weight):
            _set(u, True, enabled, en_list, en_pos, en_cnt, grp_cnt, tr_of, tr_lo, tr_group)


@njit(cache=True, inline="always")
def _less(a, b, nk, stamps, key_slot, free_rank):
    """Whether unfolded binding element *a* comes before *b* in their transition's enumeration."""
    for i in range(nk):
        sa = stamps[key_slot[a, i]]
        sb = stamps[key_slot[b, i]]
        if sa != sb:
            return sa < sb
    return free_rank[a] < free_rank[b]


@njit(cache=True)
def _select(j, k, en_list, en_cnt, tr_lo, tmp, nkey, stamps, key_slot, free_rank):
    """The *k*-th (from 0) of the enabled binding elements of *j* in enumeration order
    (quickselect on a copy)."""
    n = en_cnt[j]
    base = tr_lo[j]
    if n == 1:
        return en_list[base]
    nk = nkey[j]
    for i in range(n):
        tmp[i] = en_list[base + i]
    lo = 0
    hi = n - 1
    while lo < hi:
        mid = (lo + hi) >> 1
        p = tmp[mid]
        tmp[mid] = tmp[hi]
        tmp[hi] = p
        store = lo
        for i in range(lo, hi):
            if _less(tmp[i], p, nk, stamps, key_slot, free_rank):
                x = tmp[i]
                tmp[i] = tmp[store]
                tmp[store] = x
                store += 1
        tmp[hi] = tmp[store]
        tmp[store] = p
        if store == k:
            return p
        if store < k:
            lo = store + 1
        else:
            hi = store - 1
    return tmp[lo]


@njit(cache=True)
def _run(counts, stamps, clock, enabled, en_list, en_pos, en_cnt, grp_cnt, mark, epoch, dirty, tmp,
        mt, pos, steps, by_transition, fast, stop_tr, trace,
        tr_of, tr_lo, tr_n, tr_group, grp_ptr, grp_tr,
        pre_ptr, pre_slot, pre_count, inh_ptr, inh_lo, inh_hi, inh_weight,
        rst_ptr, rst_lo, rst_hi, op_ptr, op_slot, op_delta,
        dep_ptr, dep_u, nkey, key_slot, free_rank, slot_place):
    """Up to *steps* steps; returns ``(done, status)``: 0 steps done, 1 dead, 2 stopped
    after a step of a transition with ``stop_tr``.  ``trace[i]`` is the unfolded
    binding element of step *i*."""
    # Long by design: the numba hot loop: choice, firing and dependency updates in one function so that nothing escapes to the heap.
    ngroups = len(grp_ptr) - 1
    done = 0
    cl = clock[0]
    ep = epoch[0]
    status = 0
    while done < steps:
        # -- choose (the choices of Simulator._loop_reference) ----------------
        g = 0
        while g < ngroups and grp_cnt[g] == 0:
            g += 1
        if g == ngroups:
            status = 1
            break
        j = -1
        k = 0
        if fast:
            r = np.int64(_random(mt, pos) * grp_cnt[g])
            for i in range(grp_ptr[g], grp_ptr[g + 1]):
                jj = grp_tr[i]
                c = en_cnt[jj]
                if r < c:
                    j = jj
                    k = r
                    break
                r -= c
        else:
            ncand = 0
            for i in range(grp_ptr[g], grp_ptr[g + 1]):
                if en_cnt[grp_tr[i]] > 0:
                    ncand += 1
            if by_transition or ncand == 1:
                pick = np.int64(_random(mt, pos) * ncand)
                for i in range(grp_ptr[g], grp_ptr[g + 1]):
                    jj = grp_tr[i]
                    if en_cnt[jj] > 0:
                        if pick == 0:
                            j = jj
                            break
                        pick -= 1
                k = np.int64(_random(mt, pos) * en_cnt[j])
            else:
                r = np.int64(_random(mt, pos) * grp_cnt[g])
                for i in range(grp_ptr[g], grp_ptr[g + 1]):
                    jj = grp_tr[i]
                    c = en_cnt[jj]
                    if r < c:
                        j = jj
                        k = r
                        break
                    r -= c
        u = _select(j, k, en_list, en_cnt, tr_lo, tmp, nkey, stamps, key_slot, free_rank)
        # -- occur: resets, then the sequence of changes, stamping new entries ----
        for a in range(rst_ptr[u], rst_ptr[u + 1]):
            for s in range(rst_lo[a], rst_hi[a]):
                counts[s] = 0
            if rst_hi[a] > rst_lo[a]:
                dirty[slot_place[rst_lo[a]]] = 1
        for a in range(op_ptr[u], op_ptr[u + 1]):
            s = op_slot[a]
            c = counts[s]
            if c == 0:
                stamps[s] = cl
                cl += 1
            counts[s] = c + op_delta[a]
            dirty[slot_place[s]] = 1
        # -- re-check what depends on the changed counters ------------------------
        ep += 1
        for a in range(rst_ptr[u], rst_ptr[u + 1]):
            for s in range(rst_lo[a], rst_hi[a]):
                for b in range(dep_ptr[s], dep_ptr[s + 1]):
                    w = dep_u[b]
                    if mark[w] != ep:
                        mark[w] = ep
                        on = _is_enabled(w, counts, pre_ptr, pre_slot, pre_count, inh_ptr, inh_lo, inh_hi, inh_weight)
                        if on != (enabled[w] == 1):
                            _set(w, on, enabled, en_list, en_pos, en_cnt, grp_cnt, tr_of, tr_lo, tr_group)
        for a in range(op_ptr[u], op_ptr[u + 1]):
            s = op_slot[a]
            for b in range(dep_ptr[s], dep_ptr[s + 1]):
                w = dep_u[b]
                if mark[w] != ep:
                    mark[w] = ep
                    on = _is_enabled(w, counts, pre_ptr, pre_slot, pre_count, inh_ptr, inh_lo, inh_hi, inh_weight)
                    if on != (enabled[w] == 1):
                        _set(w, on, enabled, en_list, en_pos, en_cnt, grp_cnt, tr_of, tr_lo, tr_group)
        trace[done] = u
        done += 1
        if stop_tr[j]:
            status = 2
            break
    clock[0] = cl
    epoch[0] = ep
    return done, status


# -- packed arguments: one call unboxes a few arrays, not forty -------------------
# The static arrays of a KernelNet are one int64 buffer S with offsets so
# (key_slot flattened, kw columns); the mutable ones of a KernelState are one
# int64 buffer D with offsets do.  STATIC and DYNAMIC name them in order.

STATIC = ("tr_of", "tr_lo", "tr_n", "tr_group", "grp_ptr", "grp_tr",
          "pre_ptr", "pre_slot", "pre_count", "inh_ptr", "inh_lo", "inh_hi", "inh_weight",
          "rst_ptr", "rst_lo", "rst_hi", "op_ptr", "op_slot", "op_delta",
          "dep_ptr", "dep_u", "nkey", "key_slot", "free_rank", "slot_place")
DYNAMIC = ("counts", "stamps", "clock", "enabled", "en_list", "en_pos", "en_cnt", "grp_cnt",
           "mark", "epoch", "dirty", "tmp")


@njit(cache=True)
def init_packed(S, so, kw, D, do):
    _init_enabled(D[do[0]:do[1]], D[do[3]:do[4]], D[do[4]:do[5]], D[do[5]:do[6]], D[do[6]:do[7]], D[do[7]:do[8]],
                  S[so[0]:so[1]], S[so[1]:so[2]], S[so[2]:so[3]], S[so[3]:so[4]], S[so[4]:so[5]], S[so[5]:so[6]],
                  S[so[6]:so[7]], S[so[7]:so[8]], S[so[8]:so[9]], S[so[9]:so[10]], S[so[10]:so[11]],
                  S[so[11]:so[12]], S[so[12]:so[13]], S[so[13]:so[14]], S[so[14]:so[15]], S[so[15]:so[16]],
                  S[so[16]:so[17]], S[so[17]:so[18]], S[so[18]:so[19]], S[so[19]:so[20]], S[so[20]:so[21]],
                  S[so[21]:so[22]], S[so[22]:so[23]].reshape((-1, kw)), S[so[23]:so[24]], S[so[24]:so[25]])


@njit(cache=True)
def run_packed(S, so, kw, D, do, mt, pos, steps, by_transition, fast, stop_tr, trace):
    return _run(D[do[0]:do[1]], D[do[1]:do[2]], D[do[2]:do[3]], D[do[3]:do[4]], D[do[4]:do[5]], D[do[5]:do[6]],
                D[do[6]:do[7]], D[do[7]:do[8]], D[do[8]:do[9]], D[do[9]:do[10]], D[do[10]:do[11]], D[do[11]:do[12]],
                mt, pos, steps, by_transition, fast, stop_tr, trace,
                S[so[0]:so[1]], S[so[1]:so[2]], S[so[2]:so[3]], S[so[3]:so[4]], S[so[4]:so[5]], S[so[5]:so[6]],
                S[so[6]:so[7]], S[so[7]:so[8]], S[so[8]:so[9]], S[so[9]:so[10]], S[so[10]:so[11]],
                S[so[11]:so[12]], S[so[12]:so[13]], S[so[13]:so[14]], S[so[14]:so[15]], S[so[15]:so[16]],
                S[so[16]:so[17]], S[so[17]:so[18]], S[so[18]:so[19]], S[so[19]:so[20]], S[so[20]:so[21]],
                S[so[21]:so[22]], S[so[22]:so[23]].reshape((-1, kw)), S[so[23]:so[24]], S[so[24]:so[25]])


@njit(cache=True)
def order_dirty(D, do, place_lo, oslot, ocnt, optr, places):
    """For each place marked dirty (then unmarked): its present counters in the order of
    their stamps (``oslot``, ``ocnt`` from ``optr[i]`` for the *i*-th such place,
    ``places[i]``).  Returns the number of such places."""
    counts = D[do[0]:do[1]]
    stamps = D[do[1]:do[2]]
    dirty = D[do[10]:do[11]]
    k = 0
    w = 0
    optr[0] = 0
    for p in range(len(dirty)):
        if dirty[p] == 0:
            continue
        dirty[p] = 0
        a = w
        for s in range(place_lo[p], place_lo[p + 1]):
            if counts[s] > 0:
                oslot[w] = s
                w += 1
        n = w - a
        if n > 32:
            seg = oslot[a:w].copy()
            order = np.argsort(stamps[seg])
            for i in range(n):
                oslot[a + i] = seg[order[i]]
        else:
            for i in range(a + 1, w):
                x = oslot[i]
                sx = stamps[x]
                q = i - 1
                while q >= a and stamps[oslot[q]] > sx:
                    oslot[q + 1] = oslot[q]
                    q -= 1
                oslot[q + 1] = x
        for i in range(a, w):
            ocnt[i] = counts[oslot[i]]
        places[k] = p
        k += 1
        optr[k] = w
    return k
