"""The compiled explorer's growable arrays (analysis.explore.compiled.buffers): content kept
across growing and shrinking, views alive elsewhere left intact, and an exploration that grows
its arrays in place rather than by copies once they are large."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from analysis.explore.compiled.buffers import MAP_FROM, Growable

MCC = Path(__file__).resolve().parents[1] / "data" / "mcc"
LINUX = sys.platform.startswith("linux")
GROWING = ("states", "out_start", "parent_arc", "arc_dst", "arc_bid")  # a one-process run's (no outbox)


@pytest.mark.parametrize("shape, dtype", [((3000,), np.int32), ((5000, 3), np.uint64), ((10,), np.int64)])
def test_growing_and_shrinking_keep_the_first_rows_and_zero_the_new(shape, dtype):
    g = Growable(shape, dtype)
    rng = np.random.default_rng(1)
    data = rng.integers(0, 1 << 30, size=shape).astype(dtype)
    g.array[...] = data
    n = prev = shape[0]
    for size in (2 * n, 7 * n, 64 * n + 5):
        a = g.resize(size)
        assert a.shape == (size,) + shape[1:] and a.dtype == dtype
        assert np.array_equal(a[:n], data)
        assert (a[n:prev] == 3).all() and not a[prev:].any()
        a[prev:] = 3  # rows written beyond the data ...
        prev = size
        del a
    a = g.resize(n // 2)  # ... and a shrink keeps the first rows
    assert np.array_equal(a, data[: n // 2])
    del a
    a = g.resize(n)  # growing again: the rows given up come back as zeros
    assert np.array_equal(a[: n // 2], data[: n // 2]) and not a[n // 2:].any()


def test_a_view_alive_elsewhere_keeps_its_memory_and_the_array_copies():
    g = Growable((MAP_FROM,), np.uint8)
    g.array[:] = 9
    outside = g.array[:100]  # a state space of a partial run reading the rows
    before = g.copies
    a = g.resize(4 * MAP_FROM)
    assert g.copies == before + 1  # the mapping could not move under the view
    a[:] = 1
    assert (outside == 9).all()  # the view still reads its own, valid memory
    del a
    b = g.resize(8 * MAP_FROM)  # no view of the new mapping: in place where mremap exists
    assert g.copies == before + 1 + (0 if g.mapped else 1)
    assert (b[: 4 * MAP_FROM] == 1).all() and not b[4 * MAP_FROM:].any()


def test_a_shrink_leaves_a_view_alive_elsewhere_intact_and_regrown_rows_are_zero():
    rows = MAP_FROM // 8 + 1000  # a mapping (on Linux), of int64 rows
    g = Growable((rows,), np.int64)
    g.array[:] = np.arange(1, rows + 1)
    view = g.array[: rows // 2]
    a = g.resize(rows // 3)  # cannot move under the view: copied
    assert np.array_equal(view, np.arange(1, rows // 2 + 1))  # not a row of the view zeroed
    assert np.array_equal(a, np.arange(1, rows // 3 + 1))
    del view, a
    n = rows // 3 - 7  # a shrink in place to a size inside a page, then a growth past it
    g.resize(n)
    b = g.resize(rows)
    assert np.array_equal(b[:n], np.arange(1, n + 1)) and not b[n:].any()


def test_a_growth_that_fails_half_way_leaves_an_explorer_that_can_go_on(monkeypatch):
    """An allocation that fails after some of the arrays grew (out of memory) leaves them
    of different sizes: the kernel must go by the least room, and the next growth mend it."""
    from cpn import pnml
    from cpn.unfold import unfold
    from analysis.explore.compiled import buffers
    from analysis.explore.compiled.explore import CompiledExplorer

    net = pnml.load(MCC / "Philosophers-PT-000010" / "model.pnml")
    ex = CompiledExplorer(unfold(net))
    real = buffers.Growable.resize
    calls = {"n": 0}

    def flaky(self, n):
        calls["n"] += 1
        if calls["n"] == 2:  # the second array of the first growth
            raise MemoryError("no room (test)")
        return real(self, n)

    monkeypatch.setattr(buffers.Growable, "resize", flaky)
    with pytest.raises(MemoryError):
        ex.run(progress=False)
    sizes = {name: getattr(ex, name).shape[0] for name in GROWING}
    assert len(set(sizes.values())) > 1  # grown unevenly
    assert ex.run(progress=False) is None  # goes on where it stopped
    ref = CompiledExplorer(unfold(net))
    ref.run(progress=False)
    assert ex.num_nodes == ref.num_nodes == 59_049 and ex.num_arcs == ref.num_arcs
    n, a = ex.num_nodes, ex.num_arcs
    assert np.array_equal(ex.states[:n], ref.states[:n]) and np.array_equal(ex.arc_dst[:a], ref.arc_dst[:a])


@pytest.mark.skipif(not LINUX, reason="mremap (in-place growth) is Linux's")
def test_an_exploration_grows_its_arrays_in_place_once_they_are_large(monkeypatch):
    from analysis.explore.compiled import buffers
    from cpn import pnml
    from cpn.unfold import unfold
    from analysis.explore.compiled.explore import CompiledExplorer

    monkeypatch.setattr(buffers, "MAP_FROM", 1 << 16)  # mappings from 64 kB: this net's arrays grow past it
    net = pnml.load(MCC / "Philosophers-PT-000010" / "model.pnml")
    ex = CompiledExplorer(unfold(net))
    sizes = {name: ex._bufs[name].array.shape[0] for name in GROWING}
    assert ex.run(progress=False) is None
    assert ex.num_nodes == 59_049  # the published figure (expected.json)
    for name in GROWING:
        buf = ex._bufs[name]
        assert buf.mapped, name
        assert buf.array.shape[0] >= 16 * sizes[name], name  # at least four doublings ...
        # ... and only the small array's were copies (geometric: below 2 * MAP_FROM bytes in all)
        assert buf.copied_bytes < 2 * buffers.MAP_FROM < buf.array.nbytes, (name, buf.copied_bytes)
    before = {name: ex._bufs[name].copied_bytes for name in GROWING}
    store, arcs, out_start, parent = ex.result()  # shrunk in place: no copy either
    assert {name: ex._bufs[name].copied_bytes for name in GROWING} == before
    assert len(out_start) == ex.num_expanded + 2 == 59_051 and store.rows.shape[0] == 59_049


@pytest.mark.parametrize("can_map, realloc", [(False, True), (False, False), (True, False)])
def test_every_growth_path_gives_the_same_space(monkeypatch, can_map, realloc):
    """Without mappings (macOS, Windows), without numpy's realloc (Python 3.14 before numpy
    2.4), or both: the space is the one of the default path, row for row and arc for arc."""
    from cpn import pnml
    from cpn.unfold import unfold
    from analysis.explore.compiled import buffers
    from analysis.explore.compiled.explore import CompiledExplorer

    net = pnml.load(MCC / "Philosophers-PT-000010" / "model.pnml")
    ref = CompiledExplorer(unfold(net))
    ref.run(progress=False)
    monkeypatch.setattr(buffers, "_CAN_MAP", can_map)
    monkeypatch.setattr(buffers, "_REALLOC_SAFE", realloc)
    monkeypatch.setattr(buffers, "MAP_FROM", 1 << 16)
    ex = CompiledExplorer(unfold(net))
    assert ex.run(progress=False) is None
    assert all(ex._bufs[name].mapped == can_map for name in GROWING)
    got, want = ex.result(), ref.result()
    assert np.array_equal(got[0].rows, want[0].rows)
    assert np.array_equal(got[2], want[2]) and np.array_equal(got[3], want[3])  # out_start, parent_arc
    assert np.array_equal(ex.arc_dst, ref.arc_dst) and np.array_equal(ex.arc_bid, ref.arc_bid)
