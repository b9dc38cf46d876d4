"""The numba functions of :mod:`cpn.timed_kernel` (imported on first use: it imports numba).

Arrays are ``int64``.  An *element* is a transition instance's binding
without its free variables (a prefix of :mod:`cpn.sim_index`); its
``mult`` combinations of free-variable values are its *effects*
``eff_base[e] .. eff_base[e] + mult - 1``, each a sequence of counter changes
``(op_slot, op_delta, op_toff)``: a negative delta takes the earliest tokens,
a positive one puts tokens stamped *now* + ``op_toff``.  The timestamps of
slot *s* are ``ts[s * cap : s * cap + counts[s]]``, sorted.  Slots and
elements are numbered in the order the unfolding met them; element *e* belongs
to transition ``el_tr[e]``, whose enabled elements are ``en_list[tr_lo[j] :
tr_lo[j] + en_cnt[j]]`` (room for its ``tr_n[j]``) in no particular order,
with their ready times ``rt``.  The slots of place *p* are
``place_slot[place_ptr[p] : place_ptr[p + 1]]``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._sim_jit import _random

#: the names of the static arrays (one int64 buffer) and the dynamic ones, in order
STATIC = ("tr_lo", "tr_n", "tr_prio", "tr_mult", "tr_nkey", "pre_ptr", "pre_slot", "pre_count", "pre_early",
          "key_slot", "eff_base", "op_ptr", "op_slot", "op_delta", "op_toff", "eff_esc",
          "dep_ptr", "dep_e", "slot_timed", "slot_new", "slot_place", "el_tr", "place_ptr", "place_slot")
DYNAMIC = ("counts", "stamps", "enabled", "en_list", "en_pos", "en_cnt", "rt", "mark", "dirty", "tmp",
           "tmin", "rj", "rc", "scal")
#: ``scal``: the stamp clock, the re-check epoch, the model time
SCALARS = 3
_BIG = np.int64(0x7FFFFFFFFFFFFFFF)
_LIMIT = np.int64(1 << 61)  # the latest time a token may get here (cpn.timed_unfold.MAX_TIME)


@njit(cache=True, inline="always")
def _ready(e, counts, ts, cap, pre_ptr, pre_slot, pre_count, pre_early, slot_timed):
    """The ready time of element *e* (the latest of its demanded tokens, at least 0), or -1
    when the counters do not cover its demand."""
    r = np.int64(0)
    for a in range(pre_ptr[e], pre_ptr[e + 1]):
        s = pre_slot[a]
        n = pre_count[a]
        if counts[s] < n:
            return np.int64(-1)
        if slot_timed[s]:
            x = ts[s * cap + n - 1] - pre_early[a]
            r = max(r, x)
    return r


@njit(cache=True, inline="always")
def _set(e, j, on, enabled, en_list, en_pos, en_cnt, tr_lo):
    base = tr_lo[j]
    if on:
        k = en_cnt[j]
        en_list[base + k] = e
        en_pos[e] = k
        en_cnt[j] = k + 1
        enabled[e] = 1
    else:
        k = en_pos[e]
        last = en_cnt[j] - 1
        w = en_list[base + last]
        en_list[base + k] = w
        en_pos[w] = k
        en_cnt[j] = last
        enabled[e] = 0


@njit(cache=True, inline="always")
def _less(a, b, nk, kw, stamps, key_slot):
    """Whether element *a* comes before *b* in their transition's enumeration: loop by
    loop, the stamps of the slots their token loops match (a negative key entry is an
    enumerated value's rank, compared as it is)."""
    for i in range(nk):
        ka = key_slot[a * kw + i]
        kb = key_slot[b * kw + i]
        sa = stamps[ka] if ka >= 0 else ka
        sb = stamps[kb] if kb >= 0 else kb
        if sa != sb:
            return sa < sb
    return False


@njit(cache=True)
def _select(tmp, n, k, nk, kw, stamps, key_slot):
    """The *k*-th (from 0) of ``tmp[:n]`` in enumeration order (quickselect, in place)."""
    lo = 0
    hi = n - 1
    while lo < hi:
        mid = (lo + hi) >> 1
        p = tmp[mid]
        tmp[mid] = tmp[hi]
        tmp[hi] = p
        store = lo
        for i in range(lo, hi):
            if _less(tmp[i], p, nk, kw, stamps, key_slot):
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
def init(S, so, D, do, ts, cap):
    """Mark the enabled elements of the counters and their ready times."""
    tr_lo = S[so[0]:so[1]]
    pre_ptr, pre_slot, pre_count, pre_early = S[so[5]:so[6]], S[so[6]:so[7]], S[so[7]:so[8]], S[so[8]:so[9]]
    slot_timed, el_tr = S[so[18]:so[19]], S[so[21]:so[22]]
    counts = D[do[0]:do[1]]
    enabled, en_list, en_pos, en_cnt, rt = D[do[2]:do[3]], D[do[3]:do[4]], D[do[4]:do[5]], D[do[5]:do[6]], D[do[6]:do[7]]
    en_cnt[:] = 0
    enabled[:] = 0
    for e in range(len(el_tr)):
        r = _ready(e, counts, ts, cap, pre_ptr, pre_slot, pre_count, pre_early, slot_timed)
        if r >= 0:
            rt[e] = r
            _set(e, el_tr[e], True, enabled, en_list, en_pos, en_cnt, tr_lo)


@njit(cache=True)
def run(S, so, kw, D, do, ts, cap, mt, pos, steps, by_transition, ngroups, has_until, until, stop_tr,
        trace_e, trace_c, trace_t, out):
    """Up to *steps* steps (the choices of ``Simulator._loop_python``, timed branch).
    Returns ``(done, status)``: 0 steps done, 1 dead, 2 stopped after a step of a
    transition with ``stop_tr``, 3 the next step is after *until*, 4 the chosen step
    is left to Python (not made: ``out`` = element, combination, time: its effect
    is Python's, or it would overfill a slot's timestamps or pass ``_LIMIT``), 5 stopped
    after a step that put a token on a slot marked new (whatever ``stop_tr`` says)."""
    # Long by design: the numba hot loop: choice, occurrence and re-checks in one function so that nothing escapes to the heap.
    tr_lo, tr_prio, tr_mult, tr_nkey = S[so[0]:so[1]], S[so[2]:so[3]], S[so[3]:so[4]], S[so[4]:so[5]]
    pre_ptr, pre_slot, pre_count, pre_early = S[so[5]:so[6]], S[so[6]:so[7]], S[so[7]:so[8]], S[so[8]:so[9]]
    key_slot, eff_base = S[so[9]:so[10]], S[so[10]:so[11]]
    op_ptr, op_slot, op_delta, op_toff, eff_esc = (S[so[11]:so[12]], S[so[12]:so[13]], S[so[13]:so[14]],
                                                   S[so[14]:so[15]], S[so[15]:so[16]])
    dep_ptr, dep_e = S[so[16]:so[17]], S[so[17]:so[18]]
    slot_timed, slot_new, slot_place, el_tr = S[so[18]:so[19]], S[so[19]:so[20]], S[so[20]:so[21]], S[so[21]:so[22]]
    counts, stamps, enabled, en_list = D[do[0]:do[1]], D[do[1]:do[2]], D[do[2]:do[3]], D[do[3]:do[4]]
    en_pos, en_cnt, rt, mark, dirty = D[do[4]:do[5]], D[do[5]:do[6]], D[do[6]:do[7]], D[do[7]:do[8]], D[do[8]:do[9]]
    tmp, tmin, rj, rc, scal = D[do[9]:do[10]], D[do[10]:do[11]], D[do[11]:do[12]], D[do[12]:do[13]], D[do[13]:do[14]]
    ntr = len(tr_lo)
    clock = scal[0]
    ep = scal[1]
    now = scal[2]
    done = 0
    status = 0
    while done < steps:
        # -- the earliest ready time, per transition and over all ----------------
        tm = _BIG
        for j in range(ntr):
            n = en_cnt[j]
            if n == 0:
                continue
            base = tr_lo[j]
            m = rt[en_list[base]]
            for i in range(1, n):
                x = rt[en_list[base + i]]
                m = min(m, x)
            tmin[j] = m
            tm = min(tm, m)
        if tm == _BIG:
            status = 1
            break
        t = max(now, tm)
        if has_until and t > until:
            status = 3
            break
        best = _BIG
        if ngroups > 1:
            for j in range(ntr):
                if en_cnt[j] and tmin[j] <= t and tr_prio[j] < best:
                    best = tr_prio[j]
        # -- the ready bindings, counted per transition ----------------------
        nready = 0
        csum = 0
        for j in range(ntr):
            n = en_cnt[j]
            if n == 0 or tmin[j] > t:
                continue
            if ngroups > 1 and tr_prio[j] != best:
                continue
            base = tr_lo[j]
            c = 0
            for i in range(n):
                if rt[en_list[base + i]] <= t:
                    c += 1
            c *= tr_mult[j]
            rj[nready] = j
            rc[nready] = c
            nready += 1
            csum += c
        if by_transition or nready == 1:
            i = np.int64(_random(mt, pos) * nready)
            j = rj[i]
            k = np.int64(_random(mt, pos) * rc[i])
        else:
            r = np.int64(_random(mt, pos) * csum)
            i = 0
            while r >= rc[i]:
                r -= rc[i]
                i += 1
            j = rj[i]
            k = r
        mu = tr_mult[j]
        kp = k // mu
        kc = k - kp * mu
        base = tr_lo[j]
        n = 0
        for i in range(en_cnt[j]):
            e = en_list[base + i]
            if rt[e] <= t:
                tmp[n] = e
                n += 1
        e = tmp[0] if n == 1 else _select(tmp, n, kp, tr_nkey[j], kw, stamps, key_slot)
        f = eff_base[e] + kc
        hand = eff_esc[f] != 0
        if not hand:  # room for what the puts add to each slot, and times below _LIMIT
            for a in range(op_ptr[f], op_ptr[f + 1]):
                s = op_slot[a]
                if op_delta[a] > 0 and slot_timed[s]:
                    if op_toff[a] > _LIMIT - t:
                        hand = True
                    add = 0
                    for b in range(op_ptr[f], op_ptr[f + 1]):
                        if op_slot[b] == s and op_delta[b] > 0:
                            add += op_delta[b]
                    if counts[s] + add > cap:
                        hand = True
        if hand:
            out[0] = e
            out[1] = kc
            out[2] = t
            status = 4
            break
        # -- occur: per slot, take the earliest tokens or put stamped ones ------------
        fresh = False
        for a in range(op_ptr[f], op_ptr[f + 1]):
            s = op_slot[a]
            d = op_delta[a]
            c = counts[s]
            if d < 0:
                if slot_timed[s]:
                    b0 = s * cap
                    for q in range(c + d):
                        ts[b0 + q] = ts[b0 + q - d]
                counts[s] = c + d
            else:
                if c == 0:
                    stamps[s] = clock
                    clock += 1
                if slot_timed[s]:
                    tt = t + op_toff[a]
                    b0 = s * cap
                    q = c - 1
                    while q >= 0 and ts[b0 + q] > tt:
                        ts[b0 + q + d] = ts[b0 + q]
                        q -= 1
                    for z in range(d):
                        ts[b0 + q + 1 + z] = tt
                counts[s] = c + d
                if slot_new[s]:
                    fresh = True
            dirty[slot_place[s]] = 1
        # -- re-check the elements that demand a changed slot ---------------------------
        ep += 1
        for a in range(op_ptr[f], op_ptr[f + 1]):
            s = op_slot[a]
            for b in range(dep_ptr[s], dep_ptr[s + 1]):
                w = dep_e[b]
                if mark[w] != ep:
                    mark[w] = ep
                    r = _ready(w, counts, ts, cap, pre_ptr, pre_slot, pre_count, pre_early, slot_timed)
                    on = r >= 0
                    if on:
                        rt[w] = r
                    if on != (enabled[w] == 1):
                        _set(w, el_tr[w], on, enabled, en_list, en_pos, en_cnt, tr_lo)
        now = t
        trace_e[done] = e
        trace_c[done] = kc
        trace_t[done] = t
        done += 1
        if fresh:
            status = 5
            break
        if stop_tr[j]:
            status = 2
            break
    scal[0] = clock
    scal[1] = ep
    scal[2] = now
    return done, status


@njit(cache=True)
def order_dirty(S, so, D, do, oslot, optr, places):
    """For each place marked dirty (then unmarked): its occupied slots in the order of
    their stamps (``oslot`` from ``optr[i]`` for the *i*-th such place, ``places[i]``).
    Returns the number of such places."""
    place_ptr, place_slot = S[so[22]:so[23]], S[so[23]:so[24]]
    counts = D[do[0]:do[1]]
    stamps = D[do[1]:do[2]]
    dirty = D[do[8]:do[9]]
    k = 0
    w = 0
    optr[0] = 0
    for p in range(len(dirty)):
        if dirty[p] == 0:
            continue
        dirty[p] = 0
        a = w
        for i in range(place_ptr[p], place_ptr[p + 1]):
            s = place_slot[i]
            if counts[s] > 0:
                oslot[w] = s
                w += 1
        for i in range(a + 1, w):
            x = oslot[i]
            sx = stamps[x]
            q = i - 1
            while q >= a and stamps[oslot[q]] > sx:
                oslot[q + 1] = oslot[q]
                q -= 1
            oslot[q + 1] = x
        places[k] = p
        k += 1
        optr[k] = w
    return k
