"""The hash table of packed rows, and the row hash (numba).

The compiled explorer finds a node from its packed row in an open-addressing
table with linear probing.  An entry is one ``uint64``, 0 = empty:

- the row hash's high 32 bits (a fingerprint) over the node number: only an
  entry whose fingerprint matches has its node's row compared, so a look-up
  reads 8 bytes of the table and, when the row is there, one row;
- or, for rows of one word and at most *kb* key bits (``kb > 0``), the row
  itself over the node in the other ``64 - kb`` bits: a look-up reads the
  table only.

Entries are added at the end of their probe run and removed newest first
(:func:`_unlink`), which restores a linear-probing table exactly.  The kernel
(:mod:`analysis.explore.compiled.kernel`) inlines these functions.

>>> rows = np.array([[5], [9], [7]], dtype=np.uint64)
>>> for kb in (0, 4):
...     table = np.zeros(16, dtype=np.uint64)
...     rebuild_table(rows, 1, 3, table, kb)
...     [int(find_packed(table, rows, 1, np.array([[v]], dtype=np.uint64), kb)) for v in (9, 7, 5, 6)]
[2, 3, 1, 0]
[2, 3, 1, 0]
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from llvmlite.binding import llvm_version_info
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_GOLD = np.uint64(0x9E3779B97F4A7C15)
_LO = np.uint64(0xFFFFFFFF)  # an entry's node (its low 32 bits)
# the intrinsic's name: mangled by the pointer type before LLVM's opaque pointers (LLVM 15)
_PREFETCH = "llvm.prefetch.p0" if llvm_version_info >= (15,) else "llvm.prefetch.p0i8"


@intrinsic
def _prefetch_row(typingctx, a, i):
    """Prefetch ``a[i, 0]`` (``a[i]`` of a 1-d array) into the caches (LLVM's
    ``prefetch``: a hint that neither waits for the memory nor can fault)."""
    sig = types.void(a, i)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        zero = context.get_constant(types.intp, 0)
        idx = builder.zext(args[1], ir.IntType(64)) if args[1].type.width < 64 else args[1]
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [idx] + [zero] * (aryty.ndim - 1),
                                       wraparound=False)
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fnty = ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32])
        fn = cgutils.get_or_insert_function(builder.module, fnty, _PREFETCH)
        # read (0), high locality (3), data cache (1)
        builder.call(fn, [builder.bitcast(ptr, i8p), ir.Constant(i32, 0), ir.Constant(i32, 3), ir.Constant(i32, 1)])
        return context.get_dummy_value()

    return sig, codegen


@njit(cache=True, inline="always")
def _mix(h):
    h ^= h >> np.uint64(30)
    h *= _M1
    h ^= h >> np.uint64(27)
    h *= _M2
    h ^= h >> np.uint64(31)
    return h


@njit(cache=True, inline="always")
def _hash_row(states, r, nwords):
    """The hash of row ``states[r]``, indexed in place rather than through a view (no
    reference counting): each word is multiplied in and folded (one multiplication a word,
    the fold keeping a difference in the top bits from cancelling out), and the result mixed
    once.  On the MCC nets its slots and fingerprints are as distinct as a random function's."""
    h = np.uint64(nwords)
    for w in range(nwords):
        h = (h ^ states[r, w]) * _GOLD
        h ^= h >> np.uint64(32)
    return _mix(h)


@njit(cache=True, inline="always")
def _entry(h, node):
    """The table entry of node *node* (from 1) whose row hashes to *h*: the
    hash's high 32 bits (a fingerprint) over the node, never 0."""
    return (h >> np.uint64(32) << np.uint64(32)) | np.uint64(node)


@njit(cache=True, inline="always")
def _node_bits(kb):
    """How many low bits of an entry hold its node: 32 (a fingerprint above), or
    ``64 - kb`` when the entry holds a one-word row of *kb* bits itself (*kb* > 0)."""
    return np.uint64(64 - kb) if kb else np.uint64(32)


@njit(cache=True, inline="always")
def _tag(h, row0, kb):
    """What an entry holds above its node: the row (*kb* > 0) or the hash's high 32 bits."""
    return row0 if kb else h >> np.uint64(32)


@njit(cache=True, inline="always")
def _probe(table, tmask, h, states, rows, q, nwords, kb):
    """The position of row ``rows[q]`` in the table (an entry whose tag matches
    and, for a fingerprint, whose node's row in *states* is equal), or of the
    empty entry that ends its probe run; *h* is the row's hash, *kb* the key
    bits of entries that hold their row (0: entries hold a fingerprint)."""
    i = h & tmask
    nb = _node_bits(kb)
    tag = _tag(h, rows[q, 0], kb)
    while True:
        e = table[i]
        if e == 0:
            return i
        if e >> nb == tag:
            if kb:
                return i
            r = np.int64(e & _LO) - 1
            same = True
            for w in range(nwords):
                if states[r, w] != rows[q, w]:
                    same = False
                    break
            if same:
                return i
        i = (i + np.uint64(1)) & tmask


@njit(cache=True)
def find_packed(table, states, nwords, row, kb):
    """The node (from 1) whose packed row equals *row* (a 1-row 2-d array), or 0."""
    i = _probe(table, np.uint64(len(table) - 1), _hash_row(row, 0, nwords), states, row, 0, nwords, kb)
    return np.int64(table[i] & ((np.uint64(1) << _node_bits(kb)) - np.uint64(1)))


_AHEAD = 16  # rows hashed, and their table entries prefetched, before they are placed or looked up


@njit(cache=True)
def _ahead_ring(rows, n, nwords, table, mask):
    """The hashes of rows ``0 .. _AHEAD-1``, their table entries prefetched: a ring that the
    caller's loop refills ``_AHEAD`` rows ahead of the row it places or looks up."""
    hs = np.empty(_AHEAD, dtype=np.uint64)
    for r in range(min(_AHEAD, n)):
        hs[r] = _hash_row(rows, r, nwords)
        _prefetch_row(table, hs[r] & mask)
    return hs


@njit(cache=True)
def rebuild_table(states, nwords, n_states, table, kb):
    """Fill an empty *table* with rows ``0 .. n_states-1`` (entries as :func:`_probe` reads them)."""
    nb = _node_bits(kb)
    mask = np.uint64(len(table) - 1)
    ahead = _AHEAD
    hs = _ahead_ring(states, n_states, nwords, table, mask)
    for r in range(n_states):
        h = hs[r % ahead]
        if r + ahead < n_states:
            hs[r % ahead] = _hash_row(states, r + ahead, nwords)
            _prefetch_row(table, hs[r % ahead] & mask)
        i = h & mask
        while table[i] != 0:
            i = (i + np.uint64(1)) & mask
        table[i] = (_tag(h, states[r, 0], kb) << nb) | np.uint64(r + 1)


@njit(cache=True)
def _unlink(states, nwords, table, r, kb):
    """Empty the table entry of row *r* (the last one added in its probe run)."""
    mask = np.uint64(len(table) - 1)
    nmask = (np.uint64(1) << _node_bits(kb)) - np.uint64(1)
    i = _hash_row(states, r, nwords) & mask
    while table[i] & nmask != np.uint64(r + 1):
        i = (i + np.uint64(1)) & mask
    table[i] = 0


@njit(cache=True)
def insert_rows(states, nwords, table, counts, rows, parent_arc):
    """Find or add each of *rows* (packed in this layout) as a node, in order;
    the new ones are appended (no parent arc).  The caller makes room first.
    Returns how many were new."""
    mask = np.uint64(len(table) - 1)
    n_states = counts[1]
    added = 0
    nq = rows.shape[0]
    ahead = _AHEAD
    hs = _ahead_ring(rows, nq, nwords, table, mask)
    # (the ring's refill is written out here as in rebuild_table: as a numba function of its
    # own, inlined or not, the loop took 0.54-0.70 s against 0.33-0.36 s on FMS-PT-00005's rows)
    for q in range(nq):
        h = hs[q % ahead]
        if q + ahead < nq:
            hs[q % ahead] = _hash_row(rows, q + ahead, nwords)
            _prefetch_row(table, hs[q % ahead] & mask)
        i = _probe(table, mask, h, states, rows, q, nwords, 0)
        if table[i] != 0:
            continue
        for w in range(nwords):
            states[n_states, w] = rows[q, w]
        table[i] = _entry(h, n_states + 1)
        parent_arc[n_states + 1] = 0
        n_states += 1
        added += 1
    counts[1] = n_states
    return added


@njit(cache=True)
def unlink_rows(states, nwords, table, lo, hi):
    """Empty the table entries of rows ``hi-1`` down to ``lo`` (the newest first,
    which restores a linear-probing table exactly)."""
    for r in range(hi - 1, lo - 1, -1):
        _unlink(states, nwords, table, r, 0)


@njit(cache=True, inline="always")
def _hash_row3(a, b, r, nwords):
    """:func:`_hash_row` of ``a[b, r]`` (a 3-d buffer), without making a view."""
    h = np.uint64(nwords)
    for w in range(nwords):
        h = (h ^ a[b, r, w]) * _GOLD
        h ^= h >> np.uint64(32)
    return _mix(h)
