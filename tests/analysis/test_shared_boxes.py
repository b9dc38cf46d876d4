"""Out-boxes in shared memory (analysis.explore.partitioned.shared_boxes): rows read
back as written, a segment replaced when a batch outgrows it, nothing left behind;
and the processes backend's runs through them equal the compiled backend."""

from __future__ import annotations

import os
from multiprocessing import shared_memory

import numpy as np
import pytest

from analysis import partitioned_state_space, state_space
from analysis.explore.partitioned import ModelSpec, ProcessBackend, shared_boxes
from analysis.explore.partitioned.backends import InlineBackend
from analysis.explore.partitioned.shared_boxes import BoxReader, BoxWriter, is_shared


def _exists(name: str) -> bool:
    try:
        shm = shared_memory.SharedMemory(name=name)
    except FileNotFoundError:
        return False
    shm.close()
    return True


def test_rows_round_trip_and_a_larger_batch_gets_a_new_segment():
    w, r = BoxWriter(), BoxReader()
    small = np.arange(10, dtype=np.uint64).reshape(5, 2)
    ref1 = w.put(3, small)
    assert is_shared(ref1) and not is_shared(small) and ref1[2] == (5, 2)
    got = r.get(0, ref1)
    assert got.tolist() == small.tolist()
    del got
    ref2 = w.put(3, small[:2] + np.uint64(7))  # fits: the same segment, rewritten
    assert ref2[1] == ref1[1]
    got = r.get(0, ref2)
    assert got.tolist() == [[7, 8], [9, 10]]
    del got
    big = np.arange(3 * 10_000, dtype=np.uint64).reshape(10_000, 3)  # 240 kB: past the first segment
    ref3 = w.put(3, big)
    assert ref3[1] != ref1[1] and not _exists(ref1[1])  # the old one is unlinked
    got = r.get(0, ref3)
    assert np.array_equal(got, big)
    del got
    r.close()
    w.close()
    assert not _exists(ref3[1])


def test_a_writer_collected_unlinks_its_segments():
    w = BoxWriter()
    ref = w.put(0, np.ones((4, 1), dtype=np.uint64))
    assert _exists(ref[1])
    del w
    assert not _exists(ref[1])


@pytest.mark.skipif(not os.path.isdir("/dev/shm"), reason="no /dev/shm to list")
def test_processes_runs_through_shared_boxes_leave_nothing_behind():
    before = set(os.listdir("/dev/shm"))
    spec = ModelSpec("models.classic.philosophers:coloured", {"n": 6})
    ref = state_space(spec.build(), backend="compiled")
    want = {ref.state(n) for n in ref.nodes()}
    during: list[set] = []  # the segments present after each level

    def level(info):
        during.append(set(os.listdir("/dev/shm")) - before)

    with ProcessBackend() as be:
        for partitions in (2, 3):
            during.clear()
            r = partitioned_state_space(spec, partitions=partitions, backend=be, keep="states", on_level=level)
            assert (r.explorer, r.status, r.nodes, r.arcs) == ("compiled", "Full", ref.num_nodes, ref.num_arcs)
            assert set(r.states) == want and r.exchange_rows > 0
            # the batches went through segments (one per sender and destination at most) ...
            assert 0 < max(len(s) for s in during) <= partitions * (partitions - 1)
            # ... which the pool, still open, no longer holds
            assert set(os.listdir("/dev/shm")) - before == set()
        g = partitioned_state_space(spec, partitions=2, backend=be, keep="graph").state_space()
        assert (g.num_nodes, g.num_arcs, len(g.dead_markings())) == (ref.num_nodes, ref.num_arcs,
                                                                     len(ref.dead_markings()))
    assert set(os.listdir("/dev/shm")) - before == set()


def _no_room(fd, offset, size):
    raise OSError(28, "No space left on device")


def test_no_room_in_shared_memory_answers_none_and_leaves_nothing(monkeypatch):
    if not hasattr(os, "posix_fallocate"):
        pytest.skip("no posix_fallocate here: the segment's memory is not reserved")
    before = set(os.listdir("/dev/shm")) if os.path.isdir("/dev/shm") else set()
    monkeypatch.setattr(shared_boxes.os, "posix_fallocate", _no_room)
    w = BoxWriter()
    assert w.put(1, np.ones((100, 2), dtype=np.uint64)) is None
    w.close()
    if os.path.isdir("/dev/shm"):
        assert set(os.listdir("/dev/shm")) - before == set()


class _SharedInline(InlineBackend):
    """Inline partitions exchanging as the processes backend's compiled workers do."""

    def exchange(self):
        boxes = self.call("take_outboxes", [(True, True)] * self.partitions)
        self.refs = getattr(self, "refs", 0) + sum(1 for b in boxes for x in b if x is not None and is_shared(x[1]))
        return self._route(boxes)


@pytest.mark.parametrize("room", [True, False])
def test_shared_exchange_and_its_pipe_fallback_give_the_same_space(room, monkeypatch):
    if not room:
        if not hasattr(os, "posix_fallocate"):
            pytest.skip("no posix_fallocate here")
        monkeypatch.setattr(shared_boxes.os, "posix_fallocate", _no_room)
    spec = ModelSpec("models.classic.philosophers:coloured", {"n": 6})
    ref = state_space(spec.build(), backend="compiled")
    be = _SharedInline()
    r = partitioned_state_space(spec, partitions=3, backend=be, keep="states")
    assert (r.explorer, r.nodes, r.arcs) == ("compiled", ref.num_nodes, ref.num_arcs)
    assert set(r.states) == {ref.state(n) for n in ref.nodes()}
    assert (be.refs > 0) == room  # the batches: in shared memory, or none there when it has no room
    be.close()
