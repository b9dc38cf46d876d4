"""The compiled backend's explorer: the kernel driven in batches.

:class:`CompiledExplorer` explores the unfolding of a net
(:func:`cpn.unfold.unfold`) breadth-first with the machine-code kernel of
:mod:`analysis.explore.compiled.kernel`, and keeps the semantics of
:meth:`analysis.explore.bfs.BreadthFirst.run` exactly: nodes and arcs numbered
from 1 in the order found (the same order as the Python backend's, so the
same numbers), stop options that end the run at a node boundary (a node
whose expansion would pass ``max_nodes`` / ``max_arcs`` is undone),
``max_seconds``, a progress bar, and Ctrl-C between batches.

What it stores: per node its packed row (``8 * nwords`` bytes), its first
out arc and the arc that found it (8 bytes each), and its share of the
open-addressing table (8-byte entries, a fingerprint and the node, or a row
of at most :data:`KEY_BITS` bits and the node, at most 75 % full and at least
37.5 % after a doubling: 10.7-21.3 bytes); per arc its target node and
binding element (4 bytes each).

A *compact* explorer (what :func:`~analysis.explore.compiled.compiled_state_space`
makes) packs rows tighter: slots that no reachable marking marks twice (a
place invariant proves it, :mod:`.exclusive`) share a field holding which one
is marked, and a row short enough is held by its table entry itself.  Explorers
with symmetry or partitions use the plain layout (one field per slot), which
their row images and owner hashes read.  :class:`~.store.CompiledStore` and
:class:`~.store.CompiledArcs` (in :mod:`.store`) give these to :class:`analysis.StateSpace` with the
interface of the Python backend's store and arcs, mapping every node back
to a :class:`cpn.State` and every arc to a :class:`cpn.BindingElement`.
"""

from __future__ import annotations

import time as _time
import warnings

import numpy as np

from cpn.errors import CPNError
from cpn.unfold import Unfolding

from . import kernel as K
from . import packing
from .buffers import Growable
from .symmetry import canonical_rows, stabilisers
from .demands import _bit_slots, _demand_ranges, _field_effects, _group_tables, _trigger_demands, _triggers
from .exclusive import exclusive_groups
from .layout import Layout
from .store import CompiledArcs, CompiledStore

__all__ = ["CompiledExplorer", "CompiledStore", "CompiledArcs", "CountOverflow"]

_BATCH_SECONDS = 0.1
#: the longest row (in bits) that table entries hold themselves, leaving 20 bits for the node
KEY_BITS = 44
_TUNE_AFTER = 4096  # states found before the triggers are chosen from how often each slot is marked

class CountOverflow(CPNError, OverflowError):
    """A token count the compiled backend cannot hold (more than 2**63 - 1)."""


# the arrays that grow together, as ``(name, extra)``: each holds its entries plus *extra*
_NODE_ARRAYS = (("states", 0), ("out_start", 2), ("parent_arc", 2))
_ARC_ARRAYS = (("arc_dst", 0), ("arc_bid", 0))
_OUTBOX_ARRAYS = (("out_rows", 0), ("out_owner", 0))


class CompiledExplorer:
    """Breadth-first exploration of an :class:`~cpn.unfold.Unfolding` in machine code."""

    def __init__(self, unfolding: Unfolding, compact: bool = False) -> None:
        self.u = unfolding
        U = unfolding.num_transitions
        # every field holds its initial count and the largest increase of one firing
        most = np.array(unfolding.initial, dtype=np.int64)
        up = unfolding.eff_delta > 0
        np.maximum.at(most, unfolding.eff_slot[up], unfolding.eff_delta[up])
        # compact: mutually exclusive slots share a field (the kernel's inhibitor code reads counts)
        groups = exclusive_groups(unfolding) if compact and not len(unfolding.inh_lo) else []
        lay = Layout.for_counts(most, groups)
        # (compact: a row that entries can hold stays so: see _key_bits)
        self.layout = lay.filled(KEY_BITS) if compact and lay.bits <= KEY_BITS else lay.filled()
        self.compact = compact
        self.kb = 0  # the key bits of table entries that hold their row (0: a fingerprint; see _key_bits)
        rows = max(1024, 2 * U + 2)
        # the arrays that grow with the space: in place where they can (buffers.Growable)
        self._bufs: dict[str, Growable] = {}
        self._alloc("states", (rows, self.layout.nwords), np.uint64)
        self.table = _table(_pow2(rows * 2))
        self._alloc("out_start", (rows + 2,), np.int64)
        self._alloc("parent_arc", (rows + 2,), np.int64)
        arcs = max(4096, 2 * U)
        self._alloc("arc_dst", (arcs,), np.int32)
        self._alloc("arc_bid", (arcs,), np.int32)
        self.rank = np.full(max(1, U), -1, dtype=np.int32)
        self.elems = np.zeros(max(1, U), dtype=np.int32)
        self.counts = np.array([1, 0, 0, 0], dtype=np.int64)  # next node, states, arcs, elements
        self.info = np.zeros(2, dtype=np.int64)
        self.widenings = 0
        self._tuned = False
        # partitions (see :meth:`partition`): one by default, and empty outbox arrays
        self.nparts, self.me = 1, 0
        self.own_r = np.zeros(0, dtype=np.uint64)
        self.own_d = np.zeros(0, dtype=np.uint64)
        self._alloc("out_rows", (0, self.layout.nwords), np.uint64)
        self._alloc("out_owner", (0,), np.int64)
        self.out_n = np.zeros(1, dtype=np.int64)
        self.cache_size = 0
        self.out_cache = np.zeros((0, self.layout.nwords + 1), dtype=np.uint64)
        # symmetry (see :meth:`symmetric`): none by default
        self.sym_map = np.zeros((0, max(1, unfolding.num_slots)), dtype=np.int64)
        self.sym_order = 1
        self.sym_orbit: np.ndarray | None = None
        self._net_arrays()

    # -- the unfolding in the layout's terms ------------------------------------
    def _net_arrays(self) -> None:
        u, lay = self.u, self.layout
        if not hasattr(self, "_triggers"):
            self._group_of = np.repeat(np.arange(len(u.group_ptr) - 1), np.diff(u.group_ptr)).astype(np.int64)
            self._inh_weight = u.inh_weight.astype(np.uint64)  # below 2**62 (cpn.unfold)
            self._triggers = _triggers(u)
        self._bit_slot = _bit_slots(lay)
        grp_base, self._grp_slot = _group_tables(lay)
        self._bit_gbase = grp_base[self._bit_slot]  # per bit, as the kernel's scan reads them
        self._bit_fmask = (lay.mask << lay.shift)[self._bit_slot]
        pre = _demand_ranges(lay, u.pre_slot, u.pre_count)
        self._pre, self._pre_span = pre[:3], pre[3]
        self._pre_field = lay.lead[u.pre_slot]
        self._tdem = _trigger_demands(u, self._triggers, *pre, self._pre_field)
        self._eff_ptr, self._eff_slot, d = _field_effects(u, lay)
        sh = lay.shift[self._eff_slot].astype(np.uint64)
        up = np.where(d > 0, d, 0).astype(np.uint64)
        down = np.where(d < 0, -d, 0).astype(np.uint64)
        # the kernels read an effect's word, increase, decrease and mask together: one row each
        self._eff_rows = np.stack([lay.word[self._eff_slot].astype(np.uint64), up << sh, down << sh,
                                   lay.mask[self._eff_slot] << sh], axis=1) if len(d) else np.zeros((0, 4), np.uint64)

    def tune_triggers(self, sample: int = 1 << 16) -> None:
        """Choose each unfolded transition's trigger slot (see :func:`_triggers`)
        from how often each slot is marked in the first *sample* states found.
        Which transitions are enabled, and their order, do not change."""
        n = min(int(self.counts[1]), sample)
        self._tuned = True
        if n == 0 or self.u.num_slots == 0:
            return
        lay = self.layout
        counts = np.zeros((n, self.u.num_slots), dtype=np.int64)
        packing.unpack_rows(self.states, 0, n, lay.word, lay.shift, lay.mask, lay.code, 0, self.u.num_slots, counts)
        self._triggers = _triggers(self.u, (counts > 0).mean(axis=0))
        self._tdem = _trigger_demands(self.u, self._triggers, *self._pre, self._pre_span, self._pre_field)

    def _expand(self, limit_nodes: int, limit_arcs: int, batch: int) -> int:
        u, lay = self.u, self.layout
        return K.expand(
            self.states, lay.nwords, self.table, self.counts, self.out_start, self.parent_arc,
            self.arc_dst, self.arc_bid, self.rank, self.elems,
            self._group_of, u.pre_ptr, *self._pre, self._pre_span, self._eff_ptr, self._eff_rows, self._eff_slot,
            u.inh_ptr, u.inh_lo, u.inh_hi, self._inh_weight, u.rst_ptr, u.rst_lo, u.rst_hi,
            lay.word, lay.shift, lay.mask, *self._triggers, *self._tdem, self._bit_slot, self._bit_fmask,
            self._bit_gbase, self._grp_slot, self.kb, limit_nodes, limit_arcs, batch, self.info,
            self.nparts, self.me, self.own_r, self.own_d, self.out_rows, self.out_owner, self.out_n,
            self.out_cache, self.sym_map)

    def symmetric(self, maps: np.ndarray) -> None:
        """Explore the quotient by a group of slot permutations: row *g* of *maps*
        is the image of each slot under the group's *g*-th element, for every element
        of the group (a row equal to the identity is dropped).  Every successor is replaced by its least image,
        so nodes are orbits' representatives; :meth:`orbit_sizes` gives each orbit's
        size.  The initial marking must be invariant, and nothing may be explored yet."""
        if int(self.counts[1]):
            raise RuntimeError("symmetric() must be called before the exploration starts")
        if self.layout.groups:
            raise RuntimeError("symmetric() needs a layout without groups (an explorer made with compact=False)")
        maps = np.asarray(maps, dtype=np.int64).reshape(-1, self.u.num_slots)
        ident = np.arange(self.u.num_slots)
        self.sym_order = len(maps) + (0 if any((m == ident).all() for m in maps) else 1)
        self.sym_map = np.ascontiguousarray(maps[~(maps == ident).all(axis=1)])
        # the orbit of each slot, labelled by its least member: the maps are the whole group,
        # so the orbit of s is {g(s)} over them
        self.sym_orbit = np.minimum(ident, self.sym_map.min(axis=0)) if len(self.sym_map) else ident
        self._relayout_to(self._orbit_uniform(self.layout))

    def _orbit_uniform(self, lay: Layout) -> Layout:
        """*lay* with the fields of each orbit of slots as wide as its widest."""
        if self.sym_orbit is None:
            return lay
        widest = np.zeros(len(lay.widths), dtype=np.int64)
        np.maximum.at(widest, self.sym_orbit, lay.widths)
        return Layout(widest[self.sym_orbit])

    def _relayout_to(self, new: Layout) -> None:
        if new.nwords == self.layout.nwords and (new.widths == self.layout.widths).all():
            return
        self.relayout(new, widening=False)  # the symmetry's layout, not a count outgrowing its field

    def orbit_sizes(self) -> np.ndarray:
        """Per node (from 1, index 0 unused) the size of its orbit under the group of
        :meth:`symmetric` (all 1 without one)."""
        n = int(self.counts[1])
        out = np.ones(n + 1, dtype=np.int64)
        if len(self.sym_map):
            stab = np.zeros(n, dtype=np.int64)
            lay = self.layout
            stabilisers(self.states, n, lay.nwords, self.sym_map, lay.word, lay.shift, lay.mask, self._bit_slot, stab)
            out[1:] = self.sym_order // stab
        return out

    def partition(self, nparts: int, me: int, cache: int = 0) -> None:
        """Explore as partition *me* of *nparts*: successors owned by another
        partition go to the outbox (``out_rows[:out_n[0]]``, their owners in
        ``out_owner``) instead of the table (see :mod:`.partition`); with
        *cache* > 0 (a power of two), a direct-mapped cache of that many rows
        sent before keeps most duplicates out of the outbox."""
        from .partition import owner_arrays

        if self.layout.groups:
            raise RuntimeError("partition() needs a layout without groups (an explorer made with compact=False)")
        self.nparts, self.me = nparts, me
        self.cache_size = cache
        self.clear_cache()
        self.own_r, self.own_d = owner_arrays(self.u)
        self._alloc("out_rows", (max(1024, 4 * self.u.num_transitions), self.layout.nwords), np.uint64)
        self._alloc("out_owner", (self.out_rows.shape[0],), np.int64)

    # -- growing ------------------------------------------------------------------
    def _alloc(self, name: str, shape: tuple[int, ...], dtype: type) -> None:
        """Attribute *name*: a zero array of *shape* that :meth:`_resize` can grow."""
        self._bufs[name] = g = Growable(shape, dtype)
        setattr(self, name, g.array)

    def _resize(self, name: str, n: int) -> None:
        """Give array *name* *n* rows, its first ones kept (in place when nothing
        else holds a view of it)."""
        buf = self._bufs[name]
        setattr(self, name, None)  # this reference too must go for the memory to move
        try:
            buf.resize(n)
        finally:
            setattr(self, name, buf.array)  # the old one if it failed

    def _room(self, group: tuple[tuple[str, int], ...], need: int) -> None:
        """Room for *need* entries in each array of *group* (``(name, extra)``: the array
        holds ``entries + extra``), all doubled when too few."""
        cap = min(getattr(self, name).shape[0] - extra for name, extra in group)
        if need > cap:
            cap = max(2 * cap, need)
            for name, extra in group:
                if getattr(self, name).shape[0] < cap + extra:  # (one may have grown in a growth that failed)
                    self._resize(name, cap + extra)

    def _grow(self) -> None:
        U = self.u.num_transitions
        n, arcs = int(self.counts[1]), int(self.counts[2])
        self._room(_NODE_ARRAYS, n + U + 2)
        self._room(_ARC_ARRAYS, arcs + U)
        if (n + U + 1) * 4 > len(self.table) * 3:
            self._rehash(_pow2((n + U + 1) * 2))
        elif self.kb and n + U + 1 > (1 << (64 - self.kb)) - 1:
            self._rehash(len(self.table))  # too many nodes for entries that hold their row
        if self.nparts > 1:
            self._room(_OUTBOX_ARRAYS, int(self.out_n[0]) + U)

    def clear_cache(self) -> None:
        """Forget the rows sent before (after a re-layout, or a level undone)."""
        self.out_cache = np.zeros((self.cache_size, self.layout.nwords + 1), dtype=np.uint64)

    def reserve(self, rows: int) -> None:
        """Room for *rows* more nodes (rows and table) besides a node's worst case."""
        U = self.u.num_transitions
        n = int(self.counts[1]) + rows
        self._room(_NODE_ARRAYS, n + U + 2)
        if (n + U + 1) * 4 > len(self.table) * 3:
            self._rehash(_pow2((n + U + 1) * 2))

    def _rehash(self, size: int) -> None:
        self.table = np.zeros(0, dtype=np.uint64)  # let the old table go before the new one is made
        table = _table(size)
        n = int(self.counts[1])
        self.kb = self._key_bits(n + self.u.num_transitions + 1)
        K.rebuild_table(self.states, self.layout.nwords, n, table, self.kb)
        self.table = table

    def _key_bits(self, nodes: int) -> int:
        """The key bits of table entries that hold their row itself, or 0 for entries
        that hold a fingerprint of it.  An entry holds its row when the explorer is
        *compact*, rows are one word of *kb* bits and the other ``64 - kb`` bits
        (at least 20, :data:`KEY_BITS`) name *nodes*: a look-up then reads no row."""
        lay = self.layout
        if not self.compact or lay.nwords != 1:
            return 0
        kb = max(1, lay.bits)
        return kb if kb <= KEY_BITS and nodes < (1 << (64 - kb)) - 1 else 0

    def _widen(self, slot: int) -> None:
        """Give *slot* a wider field and re-lay every stored row into it."""
        old = self.layout
        k = int(self.counts[0])
        # the count it must hold: the row being expanded plus the largest increase of the slot
        row = self.states[k - 1:k]
        cur = np.zeros((1, 1), dtype=np.int64)
        packing.unpack_rows(row, 0, 1, old.word, old.shift, old.mask, old.code, slot, slot + 1, cur)
        inc = self.u.eff_delta[self.u.eff_slot == slot]
        need = int(cur[0, 0]) + int(inc.max() if len(inc) else 1)
        try:
            new = old.widen(slot, max(need, int(old.mask[slot]) + 1))
        except OverflowError:
            raise CountOverflow(
                f"place {self._slot_name(slot)} would hold {need} tokens, more than the compiled backend "
                f"counts (2**63 - 1); backend='python' counts without bound") from None
        new = new.filled() if new.nwords > old.nwords else new
        self.relayout(self._orbit_uniform(new))

    def relayout(self, new: Layout, widening: bool = True) -> None:
        """Re-lay every stored row (and the outbox's) into the wider layout *new*
        (counted in :attr:`widenings` when a count outgrew its field)."""
        old = self.layout
        n = int(self.counts[1])
        rows = self.states
        self._alloc("states", (rows.shape[0], new.nwords), np.uint64)
        packing.repack(rows, n, old.word, old.shift, old.mask, old.code, self.states, new.word, new.shift, new.code)
        del rows
        if self.nparts > 1:
            rows = self.out_rows
            self._alloc("out_rows", (rows.shape[0], new.nwords), np.uint64)
            packing.repack(rows, int(self.out_n[0]), old.word, old.shift, old.mask, old.code, self.out_rows, new.word,
                           new.shift, new.code)
            del rows
        self.layout = new
        self.clear_cache()
        self._net_arrays()
        if len(self.sym_map):
            # the stored representatives were the least rows in the old layout's order: make
            # them the least in the new one, or an orbit met again would get a second node
            canonical_rows(self.states, n, new.nwords, self.sym_map, new.word, new.shift, new.mask,
                           self._bit_slot)
        self._rehash(len(self.table))
        self.widenings += widening

    def _slot_name(self, slot: int) -> str:
        p = self.u.net.places[int(self.u.slot_place[slot])]
        v = self.u.slot_value[slot]
        return f"{p.name} (colour {p.colour_set.show(v)})"

    # -- the run -----------------------------------------------------------------
    def run(self, *, max_nodes: int | None = None, max_arcs: int | None = None,
            max_seconds: float | None = None, progress: bool | None = None) -> str | None:
        """Explore; the stop reason as :meth:`analysis.explore.bfs.BreadthFirst.run` gives it."""
        from ..bfs import _make_bar, _progress_start

        t0 = _time.perf_counter()
        if int(self.counts[1]) == 0:
            if max_nodes == 0:
                return "max_nodes"
            self._add_initial()
        # the kernel's capacity bounds the node limit (arcs name nodes in int32); a limit of
        # arcs no int64 count reaches is no limit
        limit_nodes = K.MAX_NODES if max_nodes is None or max_nodes > K.MAX_NODES else max_nodes
        limit_arcs = -1 if max_arcs is None or max_arcs >= 1 << 62 else max_arcs
        deadline = None if max_seconds is None else t0 + max_seconds
        show_after = _progress_start(progress, t0)
        bar = None
        batch = 1  # doubling: a deadline is checked after the first node, as the Python backend does
        stop_reason: str | None = None
        try:
            while True:
                t = _time.perf_counter()
                if not self._tuned and int(self.counts[1]) >= _TUNE_AFTER:
                    self.tune_triggers()
                status = self._expand(limit_nodes, limit_arcs, batch)
                dt = _time.perf_counter() - t
                if status == K.DONE:
                    break
                if status == K.GROW:
                    self._grow()
                    continue
                if status == K.OVERFLOW:
                    self._widen(int(self.info[0]))
                    continue
                if status == K.LIMIT_NODES:
                    stop_reason = "max_nodes"
                    if limit_nodes == K.MAX_NODES and max_nodes != K.MAX_NODES:
                        warnings.warn(f"the compiled backend stores at most {K.MAX_NODES:,} nodes (arcs name "
                                      f"them in 32 bits): the state space is Partial", RuntimeWarning,
                                      stacklevel=3)
                    break
                if status == K.LIMIT_ARCS:
                    stop_reason = "max_arcs"
                    break
                # a batch done: adapt its size to about _BATCH_SECONDS
                if dt < _BATCH_SECONDS / 2 and batch < 1 << 24:
                    batch *= 4 if batch < 256 else 2
                elif dt > _BATCH_SECONDS * 2 and batch > 1:
                    batch //= 2
                now = _time.perf_counter()
                if deadline is not None and now >= deadline:
                    stop_reason = "max_seconds"
                    break
                if show_after is not None and now >= show_after:
                    if bar is None:
                        bar = _make_bar(self.u.net, self.num_expanded, progress)
                        show_after = now if bar is not None else None
                    if bar is not None:
                        bar.n = self.num_expanded
                        bar.set_postfix_str(f"{self.num_nodes} found, {self.num_arcs} arcs", refresh=True)
        except KeyboardInterrupt:
            stop_reason = "interrupted"
        finally:
            if bar is not None:
                bar.n = self.num_expanded
                bar.close()
        return stop_reason

    def _add_initial(self) -> None:
        counts = self.u.initial.reshape(1, -1).astype(np.int64)
        packing.pack_rows(counts, self.states[:1], self.layout.word, self.layout.shift, self.layout.code)
        self.kb = self._key_bits(self.u.num_transitions + 2)
        K.rebuild_table(self.states, self.layout.nwords, 1, self.table, self.kb)
        self.counts[1] = 1

    @property
    def num_nodes(self) -> int:
        return int(self.counts[1])

    @property
    def num_arcs(self) -> int:
        return int(self.counts[2])

    @property
    def num_expanded(self) -> int:
        return int(self.counts[0]) - 1

    # -- the result ---------------------------------------------------------------
    def result(self) -> tuple["CompiledStore", "CompiledArcs", np.ndarray, np.ndarray]:
        """``(store, arcs, out_start, parent_arc)`` for :class:`analysis.StateSpace`,
        trimmed to what was found (the buffers are released)."""
        n, a, e = self.num_nodes, self.num_arcs, int(self.counts[3])
        k = self.num_expanded
        for name, size in (("states", n), ("out_start", k + 2), ("parent_arc", n + 1), ("arc_dst", a),
                           ("arc_bid", a)):
            self._resize(name, size)  # shrunk in place: no copy at the peak
        labels = self.u.labels
        elements = [labels[i] for i in self.elems[:e].tolist()]
        arcs = CompiledArcs(self.arc_dst, self.arc_bid, elements, self.out_start)
        store = CompiledStore(self.u, self.layout, self.states, self.table, self.kb)
        return store, arcs, self.out_start, self.parent_arc

    def nbytes(self) -> dict[str, int]:
        """Bytes held for nodes and for arcs (buffers' capacity included)."""
        nodes = self.states.nbytes + self.table.nbytes + self.out_start.nbytes + self.parent_arc.nbytes
        return {"nodes": nodes, "arcs": self.arc_dst.nbytes + self.arc_bid.nbytes}


def _table(size: int) -> np.ndarray:
    """An empty hash table of *size* entries (8 bytes each: a fingerprint of
    the row and its node, see :func:`.kernel._entry`), on transparent huge
    pages where the system allows (fewer TLB misses on its random reads),
    starting at a cache line (a large allocation starts 16 bytes into its
    page)."""
    raw = np.zeros(size + 8, dtype=np.uint64)
    skip = (-raw.ctypes.data % 64) // 8
    t = raw[skip:skip + size]
    if t.nbytes >= 1 << 22:
        _huge_pages(t)
    return t


def _huge_pages(a: np.ndarray) -> None:
    try:
        import ctypes
        import mmap

        advice = getattr(mmap, "MADV_HUGEPAGE", None)
        if advice is None:
            return
        libc = ctypes.CDLL(None, use_errno=True)
        page = mmap.PAGESIZE
        start = a.ctypes.data
        lo = (start + page - 1) // page * page
        hi = (start + a.nbytes) // page * page
        if hi > lo:
            libc.madvise(ctypes.c_void_p(lo), ctypes.c_size_t(hi - lo), ctypes.c_int(advice))
    except Exception:  # noqa: BLE001 -- an optimisation only
        pass


def _pow2(n: int) -> int:
    return 1 << max(10, int(n - 1).bit_length())
