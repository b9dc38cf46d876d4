"""The compact layout of the compiled backend: exclusive slots in one field, table
entries that hold their row, demands checked as ranges and merged.

Every state space here is compared node for node (states, arcs, binding
elements) with the same exploration in the plain layout (one field per slot,
fingerprint entries) and, where it is small, with the Python backend.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cpn
from analysis import state_space
from analysis.explore.compiled import explored, packing
from analysis.explore.compiled.exclusive import exclusive_groups, invariants
from analysis.explore.compiled.explore import CompiledExplorer
from analysis.explore.compiled.layout import Layout
from analysis.explore.statespace import StateSpace
from cpn.unfold import unfold

MCC = Path(__file__).resolve().parent.parent / "data" / "mcc"


def _explore(net, compact: bool, cls=CompiledExplorer, **kw):
    u = unfold(net)
    ex = cls(u, compact=compact)
    stop = ex.run(progress=False, **kw)
    return explored(net, ex, stop, 0.0, StateSpace), ex


def _same(a, b) -> None:
    assert (a.num_nodes, a.num_arcs, a.status) == (b.num_nodes, b.num_arcs, b.status)
    assert np.array_equal(a.arc_targets(), b.arc_targets())
    assert [a.arc(i + 1)[1] for i in range(a.num_arcs)] == [b.arc(i + 1)[1] for i in range(b.num_arcs)]
    assert [a.state(n) for n in a.nodes()] == [b.state(n) for n in b.nodes()]


def ring(n: int, tokens: int = 1) -> cpn.Net:
    """*tokens* tokens going round a ring of *n* colours on one place (one token: all
    its slots exclusive), and a counter place that a second transition fills."""
    C = cpn.colours.index(f"R{n}", 1, n)
    x = cpn.var("x", C)
    top = cpn.Module("Ring")
    p = top.place("P", C, init=[C.all()[0]] * tokens)
    q = top.place("Q", cpn.UNIT)
    t = top.transition("Step")
    top.arc(p, t, x)
    top.arc(t, p, lambda x, C=C: C.succ(x))
    top.arc(t, q)
    s = top.transition("Drain")
    top.arc(q, s, cpn.ms((), ()))
    return cpn.Net(top)


# -- the invariants ------------------------------------------------------------------

def test_exclusive_groups_hold_one_token_at_most_in_every_state():
    from models.classic import philosophers

    for net in (philosophers.coloured(5), ring(9)):
        u = unfold(net)
        groups = exclusive_groups(u)
        assert groups, net.name
        ss, _ = _explore(net, compact=False, max_nodes=2000)
        counts = ss._store.counts_of(0, ss.num_nodes)
        for g in groups:
            assert counts[:, list(g)].sum(axis=1).max() <= 1
        for inv in invariants(u):
            assert (counts[:, sorted(inv)].sum(axis=1) == 1).all()


def test_no_groups_with_resets_or_two_tokens():
    assert exclusive_groups(unfold(ring(6, tokens=2))) == []
    top = cpn.Module("Reset")
    a = top.place("A", cpn.UNIT, init=[()])
    b = top.place("B", cpn.UNIT)
    t = top.transition("T")
    top.arc(a, t, ())
    top.arc(t, b, ())
    top.reset(b, top.transition("Clear"))
    assert exclusive_groups(unfold(cpn.Net(top))) == []


# -- the layout ---------------------------------------------------------------------

def test_a_group_packs_and_unpacks_its_members():
    lay = Layout([4, 1, 1, 1, 9], groups=[(1, 2, 3)])
    assert lay.nwords == 1 and lay.code.tolist() == [0, 1, 2, 3, 0]
    counts = np.array([[3, 0, 0, 1, 200], [0, 1, 0, 0, 5], [15, 0, 0, 0, 0]])
    rows = np.zeros((3, 1), dtype=np.uint64)
    packing.pack_rows(counts, rows, lay.word, lay.shift, lay.code)
    out = np.zeros_like(counts)
    packing.unpack_rows(rows, 0, 3, lay.word, lay.shift, lay.mask, lay.code, 0, 5, out)
    assert out.tolist() == counts.tolist()
    wide = lay.widen(4, 1000)
    again = np.zeros((3, wide.nwords), dtype=np.uint64)
    packing.repack(rows, 3, lay.word, lay.shift, lay.mask, lay.code, again, wide.word, wide.shift, wide.code)
    packing.unpack_rows(again, 0, 3, wide.word, wide.shift, wide.mask, wide.code, 0, 5, out)
    assert out.tolist() == counts.tolist()
    assert not lay.fits(np.array([0, 1, 1, 0, 0])) and not lay.fits(np.array([0, 2, 0, 0, 0]))
    with pytest.raises(ValueError, match="slot 2 is a member of a group"):
        lay.widen(2, 2)


# -- explorations -------------------------------------------------------------------

@pytest.mark.parametrize("colours", [5, 40, 70])
def test_a_ring_explores_alike_in_both_layouts_and_as_python(colours):
    net = ring(colours)
    plain, _ = _explore(net, compact=False, max_nodes=500)
    compact, ex = _explore(net, compact=True, max_nodes=500)
    assert ex.layout.groups and ex.kb > 0
    _same(plain, compact)
    py = state_space(net, backend="python", max_nodes=500)
    assert [py.state(n) for n in py.nodes()] == [compact.state(n) for n in compact.nodes()]
    for p in range(len(net.places)):  # the place columns, also where the fields pass a word (70 colours)
        ids, values = compact.place_column(p)
        assert [values[i] for i in ids.tolist()] == [py.state(n).marking[p] for n in py.nodes()]
    assert compact.count_bounds() == plain.count_bounds()
    for n in (1, compact.num_nodes):
        assert compact.node_of(compact.state(n)) == n


MCC_INSTANCES = ["Philosophers-PT-000005", "FMS-PT-00002", "TokenRing-COL-005", "NeoElection-COL-2",
                 "DatabaseWithMutex-COL-02"]


@pytest.mark.skipif(not MCC.is_dir(), reason=f"MCC reference folder {MCC} is missing")
@pytest.mark.parametrize("instance", MCC_INSTANCES)
def test_mcc_instances_explore_alike_in_both_layouts(instance):
    from cpn import pnml

    net = pnml.load(MCC / instance / "model.pnml")
    plain, _ = _explore(net, compact=False)
    compact, _ = _explore(net, compact=True)
    _same(plain, compact)


class _SmallEntries(CompiledExplorer):
    """Entries that hold their row name at most 2**5 - 1 nodes: the run must turn to fingerprints."""

    def _key_bits(self, nodes: int) -> int:
        kb = super()._key_bits(0)
        return 59 if kb and nodes < 31 else 0


def test_entries_that_hold_their_row_give_way_to_fingerprints():
    net = ring(60)
    plain, _ = _explore(net, compact=False, max_nodes=400)
    small, ex = _explore(net, compact=True, cls=_SmallEntries, max_nodes=400)
    assert ex.kb == 0 and small.num_nodes > 31
    _same(plain, small)
    assert small.node_of(small.state(small.num_nodes)) == small.num_nodes


def test_a_demand_past_its_field_is_never_met():
    # sixteen 4-bit fields fill a word; the last one's demand of 16 tokens, shifted to bit 60,
    # would wrap to 0 (always met) if it were compared as a shifted count
    top = cpn.Module("Full")
    places = [top.place(f"P{i}", cpn.UNIT, init=[()]) for i in range(16)]
    greedy = top.transition("Greedy")
    top.arc(places[-1], greedy, cpn.ms(*[()] * 16))
    top.arc(greedy, places[-1], cpn.ms(*[()] * 16))
    step = top.transition("Step")
    top.arc(places[0], step, ())
    top.arc(step, places[1], ())
    net = cpn.Net(top)
    for compact in (False, True):
        ss, ex = _explore(net, compact=compact)
        assert ex.layout.nwords == 1
        assert ss.num_nodes == 2 and ss.num_arcs == 1
    # the stubborn kernel reads the same demand arrays (it found 1 node and 1 arc, a self-loop, before)
    from analysis.explore.compiled.stubborn import stubborn_state_space

    ss, _ = stubborn_state_space(net, unfold(net))
    assert (ss.num_nodes, ss.num_arcs) == (2, 1)


RANDOM = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def machines(draw):
    """Random nets of a few state machines (one token each) that synchronise on shared
    transitions, with counters and read arcs: many exclusive groups, some not."""
    k = draw(st.integers(1, 3))
    sizes = [draw(st.integers(2, 5)) for _ in range(k)]
    moves = draw(st.lists(st.tuples(st.lists(st.tuples(st.integers(0, k - 1), st.integers(0, 4), st.integers(0, 4)),
                                             min_size=1, max_size=2),
                                    st.integers(0, 2), st.booleans()), min_size=1, max_size=8))
    return sizes, moves


def _machines_net(spec) -> cpn.Net:
    sizes, moves = spec
    top = cpn.Module("Machines")
    local = [[top.place(f"M{m}S{i}", cpn.UNIT, init=[()] if i == 0 else []) for i in range(n)]
             for m, n in enumerate(sizes)]
    counter = top.place("Count", cpn.UNIT)
    for j, (steps, count, read) in enumerate(moves):
        t = top.transition(f"T{j}")
        used = set()
        for m, a, b in steps:
            if m in used:
                continue
            used.add(m)
            src, dst = local[m][a % sizes[m]], local[m][b % sizes[m]]
            top.arc(src, t, ())
            top.arc(t, dst, ())
        if count == 1:
            top.arc(t, counter, ())
        elif count == 2:
            top.arc(counter, t, ())
        if read:
            top.arc(counter, t, ())
            top.arc(t, counter, ())
    return cpn.Net(top)


@RANDOM
@given(machines())
def test_random_state_machines_explore_alike(spec):
    net = _machines_net(spec)
    plain, _ = _explore(net, compact=False, max_nodes=300)
    compact, _ = _explore(net, compact=True, max_nodes=300)
    _same(plain, compact)
    py = state_space(net, backend="python", max_nodes=300)
    assert [py.state(n) for n in py.nodes()] == [compact.state(n) for n in compact.nodes()]
