"""One partition on the compiled kernel: packed rows in, packed rows out.

:class:`CompiledPartitionWorker` has :class:`~.worker.PartitionWorker`'s round
methods (``seed``, ``expand``, ``take_outboxes``, ``receive``, ``commit``,
``abort``, ``summary``, ``gather``) over a
:class:`analysis.explore.compiled.explore.CompiledExplorer` in partition mode:
the kernel expands the level's nodes, finds or adds the successors this
partition owns in its table and writes the others' packed rows to an outbox
with their owners (:mod:`analysis.explore.compiled.partition`: a fixed hash
of the counts read from the packed words).  A batch for another partition is
``(widths, rows)``: the layout's field widths (``int64``) and the rows
(``uint64``, one row of ``nwords`` words per state), or, from
``take_outboxes(shared=True)`` (the processes backend), the reference to a
shared-memory segment that holds the rows (:mod:`.shared_boxes`); a receiver
whose layout differs re-lays the rows, or widens its own first.
"""

from __future__ import annotations

import os
import resource
import time as _time
from typing import Any

import numpy as np

from cpn.errors import CPNError

from ..compiled import kernel as K
from ..compiled import packing
from ..compiled.explore import CompiledExplorer
from ..compiled.layout import Layout
from .shared_boxes import BoxReader, BoxWriter, is_shared
from .spec import ModelSpec

__all__ = ["CompiledPartitionWorker"]

#: entries of the cache of rows sent before (a power of two, or 0: none; see
#: :meth:`CompiledExplorer.partition`).  Off: on FMS-PT-00005 with 2 partitions a cache of
#: 2**16 (2**20) rows halved (thirded) the exchange, 64 -> 32 (21) bytes/state, but cost
#: more CPU in the kernel than it saved in the receivers (9.7 s -> 11.1 s (11.8 s) in all).
#: Worth it where the link, not the CPU, is the bottleneck (a cluster).
CACHE_ROWS = 0


class CompiledPartitionWorker:
    """The states owned by one partition, explored by the compiled kernel."""

    explorer = "compiled"

    def __init__(self, spec: ModelSpec, index: int, partitions: int, keep: str = "states",
                 condense: bool = False) -> None:
        from cpn.unfold import unfold

        self.net = spec.build()
        self.index = index
        self.partitions = partitions
        self.keep = keep
        self.condense = False
        self.u = unfold(self.net)
        self.ex = CompiledExplorer(self.u)
        if partitions > 1:
            # arcs kept: every remote target must be sent, so no cache of rows sent before
            self.ex.partition(partitions, index, 0 if keep == "graph" else CACHE_ROWS)
        self.level_start: list[int] = [0]
        self.arcs = 0
        self.dead: list[int] = []
        self.n_dead = 0
        self.sent_bytes = 0
        self.sent_rows = 0
        self.graph: list[tuple] = []          # per level: (src local ids, unfolded transitions, targets)
        self.graph_extra: list[np.ndarray] = []  # counts of arc targets stored elsewhere
        self._n_extra = 0
        self._level_out: tuple | None = None
        self._mark: tuple[int, int] | None = None
        self._writer: BoxWriter | None = None  # shared out-boxes (the processes backend)
        self._reader: BoxReader | None = None

    # -- rounds -------------------------------------------------------------
    @property
    def expanded(self) -> int:
        return int(self.ex.counts[0]) - 1

    def seed(self) -> int:
        ex = self.ex
        ex._add_initial()
        mine = 1
        if self.partitions > 1:
            o = np.zeros(1, dtype=np.int64)
            lay = ex.layout
            K.row_owners(ex.states, 1, lay.word, lay.shift, lay.mask, ex.own_r, self.partitions, o)
            if int(o[0]) != self.index:
                K.unlink_rows(ex.states, lay.nwords, ex.table, 0, 1)
                ex.counts[1] = 0
                mine = 0
        self.level_start.append(int(ex.counts[1]))
        return mine

    def expand(self, seconds: float | None = None) -> tuple[int, int, bool]:
        ex = self.ex
        deadline = None if seconds is None else _time.perf_counter() + seconds
        end = self.level_start[-1]                      # the committed nodes
        k0, n0 = int(ex.counts[0]), int(ex.counts[1])
        self._mark = (k0, n0)
        ex.counts[2] = 0                                # arcs are counted per level (kept per level in graph mode)
        ex.out_start[k0] = 0
        ex.out_n[0] = 0
        batch = 64
        while int(ex.counts[0]) - 1 < end:
            t = _time.perf_counter()
            status = ex._expand(K.MAX_NODES, -1, min(batch, end - int(ex.counts[0]) + 1))
            if status == K.LIMIT_NODES:
                raise _capacity_error(self.index)
            if status == K.GROW:
                ex._grow()
                continue
            if status == K.OVERFLOW:
                ex._widen(int(ex.info[0]))
                continue
            now = _time.perf_counter()
            if now - t < 0.05 and batch < 1 << 24:
                batch *= 4
            if deadline is not None and now >= deadline and int(ex.counts[0]) - 1 < end:
                return int(ex.counts[2]), int(ex.counts[0]) - k0, False
        return int(ex.counts[2]), int(ex.counts[0]) - k0, True

    def take_outboxes(self, encode: bool = True, shared: bool = False) -> tuple:
        """Per partition, the batch ``(widths, rows)`` of this level's successors it owns
        (``None`` for this one); with *shared*, the rows are in a shared-memory segment
        and the batch holds its reference (:mod:`.shared_boxes`)."""
        ex = self.ex
        n = int(ex.out_n[0])
        widths = ex.layout.widths.copy()
        rows, owner = ex.out_rows[:n], ex.out_owner[:n]
        if self.keep == "graph":
            self._level_out = (widths, rows.copy())
        P = self.partitions
        if P == 2:  # one other partition: the outbox is its batch (a copy unless it goes to shared memory)
            parts = {1 - self.index: rows if shared else rows.copy()}
        else:
            order = np.argsort(owner, kind="stable")
            ends = np.searchsorted(owner[order], np.arange(P + 1))
            srt = rows[order]
            parts = {j: srt[ends[j]:ends[j + 1]] for j in range(P) if j != self.index}
        out = []
        for j in range(P):
            if j == self.index:
                out.append(None)
                continue
            b = parts[j]
            self.sent_bytes += b.nbytes
            self.sent_rows += len(b)
            ref = None
            if shared and len(b):
                if self._writer is None:
                    self._writer = BoxWriter()
                ref = self._writer.put(j, b)  # None: no room in the shared memory, so by the pipe
            out.append((widths, b if ref is None else ref))
        ex.out_n[0] = 0
        return tuple(out)

    def receive(self, *batches: Any) -> int:
        """Store the new states of the batches (``batches[i]`` from partition *i*)."""
        ex = self.ex
        for source, batch in enumerate(batches):
            if batch is None:
                continue
            widths, rows = batch
            if is_shared(rows):
                if self._reader is None:
                    self._reader = BoxReader()
                rows = self._reader.get(source, rows)
            if len(rows) == 0:
                continue
            widths = np.asarray(widths, dtype=np.int64)
            if not np.array_equal(widths, ex.layout.widths):
                union = np.maximum(widths, ex.layout.widths)
                if not np.array_equal(union, ex.layout.widths):
                    ex.relayout(Layout(union))
                if not np.array_equal(widths, ex.layout.widths):
                    src, dst = Layout(widths), ex.layout
                    re = np.zeros((len(rows), dst.nwords), dtype=np.uint64)
                    packing.repack(rows, len(rows), src.word, src.shift, src.mask, src.code, re, dst.word, dst.shift,
                                   dst.code)
                    rows = re
            if int(ex.counts[1]) + len(rows) > K.MAX_NODES:
                raise _capacity_error(self.index)
            ex.reserve(len(rows))
            K.insert_rows(ex.states, ex.layout.nwords, ex.table, ex.counts, np.ascontiguousarray(rows),
                          ex.parent_arc)
            del rows  # a view of a shared segment must not outlive the round
        return int(ex.counts[1]) - self.level_start[-1]

    def release(self) -> None:
        """Release the shared segments (at the end of an exploration, and when the host
        drops this worker); a later exchange makes new ones."""
        if self._reader is not None:
            self._reader.close()
        if self._writer is not None:
            self._writer.close()
        self._reader = self._writer = None

    def commit(self) -> int:
        ex = self.ex
        k0, _ = self._mark
        k1 = int(ex.counts[0])
        a = int(ex.counts[2])
        self.arcs += a
        per = np.diff(ex.out_start[k0:k1 + 1])
        dead = np.flatnonzero(per == 0)
        self.n_dead += len(dead)
        if self.keep != "counts":
            self.dead.extend((dead + k0 - 1).tolist())
        if self.keep == "graph":
            src = np.repeat(np.arange(k0 - 1, k1 - 1, dtype=np.int64), per)
            us = ex.elems[ex.arc_bid[:a]].astype(np.int64)
            dst = ex.arc_dst[:a].astype(np.int64)
            tgt = np.where(dst > 0, dst - 1, 0)
            remote = dst < 0
            if remote.any():
                widths, rows = self._level_out
                lay = Layout(widths)
                cnt = np.zeros((len(rows), len(lay.widths)), dtype=np.int64)
                packing.unpack_rows(rows, 0, len(rows), lay.word, lay.shift, lay.mask, lay.code, 0, len(lay.widths), cnt)
                self.graph_extra.append(cnt)
                tgt[remote] = -(self._n_extra + (-dst[remote] - 1)) - 1
                self._n_extra += len(rows)
            self.graph.append((src, us, tgt))
        self._level_out = None
        self._mark = None
        self.level_start.append(int(ex.counts[1]))
        return int(ex.counts[1])

    def abort(self) -> int:
        ex = self.ex
        if self._mark is not None:
            k0, n0 = self._mark
            n = int(ex.counts[1])
            K.unlink_rows(ex.states, ex.layout.nwords, ex.table, n0, n)
            ex.counts[0], ex.counts[1], ex.counts[2] = k0, n0, 0
            ex.out_n[0] = 0
            ex.clear_cache()
        self._mark = None
        self._level_out = None
        return int(ex.counts[1])

    # -- results --------------------------------------------------------------
    def summary(self) -> dict[str, Any]:
        return {
            "nodes": int(self.ex.counts[1]),
            "arcs": self.arcs,
            "expanded": self.expanded,
            "dead": self.n_dead,
            "peak_rss_kb": (ru := resource.getrusage(resource.RUSAGE_SELF)).ru_maxrss,
            "cpu_seconds": ru.ru_utime + ru.ru_stime,
            "pid": os.getpid(),
            "explorer": "compiled",
            "sent_bytes": self.sent_bytes,
            "sent_rows": self.sent_rows,
        }

    def gather(self) -> dict[str, Any]:
        """The stored rows (packed, with the layout's widths) and, with
        ``keep="graph"``, the arcs as ``(src, transition, values, target)``
        where a target at or past ``count`` is row ``target - count`` of
        ``extra`` (counts of states stored by other partitions)."""
        ex = self.ex
        n = int(ex.counts[1])
        out: dict[str, Any] = {"count": n, "level_start": list(self.level_start), "expanded": self.expanded,
                               "dead": self.dead, "widths": ex.layout.widths.copy(),
                               "rows": np.ascontiguousarray(ex.states[:n])}
        if self.keep == "graph":
            labels = self.u.labels
            ti_of = {id(t): i for i, t in enumerate(self.net.transitions)}
            graph = []
            for src, us, tgt in self.graph:
                for k, uu, d in zip(src.tolist(), us.tolist(), tgt.tolist()):
                    be = labels[uu]
                    graph.append((k, ti_of[id(be.transition)], tuple(be.values), d if d >= 0 else n + (-d - 1)))
            out["graph"] = graph
            out["extra"] = (np.concatenate(self.graph_extra) if self.graph_extra
                            else np.zeros((0, self.u.num_slots), dtype=np.int64))
        return out

    def ping(self) -> int:
        return self.index


def _capacity_error(index: int) -> CPNError:
    return CPNError(f"partition {index}: the compiled kernel stores at most {K.MAX_NODES:,} nodes per "
                    f"partition (arcs and table entries name them in 32 bits); use more partitions")
