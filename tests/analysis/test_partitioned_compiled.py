"""Partitioned runs on the compiled kernel (issue 11, part 3): the same figures as
``state_space(net, backend="compiled")`` for every partition count, packed rows
exchanged, the owner a fixed hash of the counts, and the Python path kept for
nets that do not unfold."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from analysis import partitioned_state_space, state_space
from analysis.explore.compiled import kernel as K
from analysis.explore.compiled import packing
from analysis.explore.compiled.layout import Layout
from analysis.explore.compiled.partition import owner_of_counts, slot_constants
from analysis.explore.partitioned import ModelSpec, ProcessBackend
from cpn import pnml
from cpn.errors import CPNError

MCC = Path(__file__).resolve().parents[1] / "data" / "mcc"
NETS = ["FMS-PT-00002", "SharedMemory-PT-000005", "Philosophers-COL-000005", "DatabaseWithMutex-COL-02"]
CLASSIC = ModelSpec("models.classic.philosophers:coloured", {"n": 6})

_REF: dict = {}


def _spec(name: str) -> ModelSpec:
    return CLASSIC if name == "classic" else ModelSpec(str(MCC / name / "model.pnml"))


def _reference(name: str) -> tuple[int, int, set]:
    if name not in _REF:
        net = _spec(name).build()
        ss = state_space(net, backend="compiled", progress=False)
        dead = {tuple(repr(m) for m in ss.state(n).marking) for n in ss.dead_markings()}
        _REF[name] = (ss.num_nodes, ss.num_arcs, dead)
    return _REF[name]


@pytest.mark.parametrize("name", NETS + ["classic"])
def test_inline_counts_and_dead_markings_equal_the_compiled_backend(name):
    nodes, arcs, dead = _reference(name)
    for partitions in (1, 2, 3):
        keep = "states" if partitions == 2 else "counts"  # decoding every state is the slow part
        r = partitioned_state_space(_spec(name), partitions=partitions, backend="inline", keep=keep)
        assert r.explorer == "compiled" and r.explorer_note is None
        assert (r.status, r.nodes, r.arcs, r.dead) == ("Full", nodes, arcs, len(dead)), partitions
        if keep == "states":
            assert {tuple(repr(m) for m in s.marking) for s in r.dead_states} == dead
            assert len(r.states) == nodes and len(set(r.states)) == nodes
        if partitions > 1:
            assert r.exchange_rows > 0 and r.exchange_bytes % 8 == 0


def test_processes_equal_the_compiled_backend():
    with ProcessBackend() as be:  # one pool of worker processes for every run
        for name, counts in (("FMS-PT-00002", (2, 3)), ("classic", (1, 2, 3))):
            nodes, arcs, dead = _reference(name)
            for partitions in counts:
                r = partitioned_state_space(_spec(name), partitions=partitions, backend=be, keep="counts")
                assert (r.explorer, r.nodes, r.arcs, r.dead) == ("compiled", nodes, arcs, len(dead)), (name, partitions)
                assert sum(r.partition_nodes) == nodes
                if partitions > 1:
                    assert min(r.partition_nodes) > 0


def test_graph_kept_gives_the_same_state_space():
    ref = state_space(CLASSIC.build(), backend="compiled")
    r = partitioned_state_space(CLASSIC, partitions=3, backend="inline", keep="graph")
    ss = r.state_space()
    assert (ss.num_nodes, ss.num_arcs, len(ss.dead_markings())) == (ref.num_nodes, ref.num_arcs,
                                                                     len(ref.dead_markings()))
    assert set(r.states) == {ref.state(n) for n in ref.nodes()}
    assert sorted(repr(ss.arc(a)[2]) for a in ss.out_arcs(1)) == sorted(repr(ref.arc(a)[2]) for a in ref.out_arcs(1))


def test_partial_with_max_nodes():
    nodes, _, _ = _reference("FMS-PT-00002")
    for partitions in (1, 2):
        r = partitioned_state_space(_spec("FMS-PT-00002"), partitions=partitions, backend="inline", max_nodes=300)
        assert r.explorer == "compiled"
        assert (r.status, r.stop_reason) == ("Partial", "max_nodes")
        assert 0 < r.nodes <= 300 < nodes and r.expanded < r.nodes
        assert len(r.states) == r.nodes and len(set(r.states)) == r.nodes
        if partitions == 2:
            assert sum(r.partition_nodes) == r.nodes


def test_a_net_that_does_not_unfold_runs_on_python_with_the_reason():
    r = partitioned_state_space("models.classic.limit_protocol:net", {"limit": 1, "packets": 2}, partitions=2,
                                backend="inline", keep="counts")
    ref = state_space(ModelSpec("models.classic.limit_protocol:net", {"limit": 1, "packets": 2}).build())
    assert r.explorer == "python" and r.explorer_note and "NOxDATA" in r.explorer_note
    assert (r.nodes, r.arcs) == (ref.num_nodes, ref.num_arcs)
    with pytest.raises(CPNError, match="explorer='compiled' cannot explore"):
        partitioned_state_space("models.classic.limit_protocol:net", {"limit": 1, "packets": 2}, partitions=2,
                                backend="inline", explorer="compiled")


def test_explorer_python_forces_the_python_path():
    nodes, arcs, dead = _reference("classic")
    r = partitioned_state_space(CLASSIC, partitions=2, backend="inline", explorer="python")
    assert (r.explorer, r.nodes, r.arcs, r.dead) == ("python", nodes, arcs, len(dead))
    with pytest.raises(CPNError, match="explorer must be one of"):
        partitioned_state_space(CLASSIC, partitions=2, backend="inline", explorer="numba")


def test_the_owner_is_a_fixed_hash_of_the_counts_whatever_the_layout():
    assert slot_constants(1) == [0xE220A8397B1DCDAF]  # the 64-bit finaliser of the golden ratio: fixed text
    rng = np.random.default_rng(7)
    counts = rng.integers(0, 6, size=(200, 9))
    for widths in ([3] * 9, [8, 3, 16, 3, 3, 32, 3, 63, 4]):
        lay = Layout(widths)
        rows = np.zeros((len(counts), lay.nwords), dtype=np.uint64)
        packing.pack_rows(counts, rows, lay.word, lay.shift, lay.code)
        for parts in (2, 3, 5):
            got = np.zeros(len(counts), dtype=np.int64)
            K.row_owners(rows, len(rows), lay.word, lay.shift, lay.mask,
                         np.array(slot_constants(9), dtype=np.uint64), parts, got)
            assert got.tolist() == [owner_of_counts(c, parts) for c in counts.tolist()]
