"""State-space exploration (analysis.explore.statespace, analysis.explore.store)."""

from __future__ import annotations

import threading

import networkx as nx
import pytest

import cpn
from analysis import state_space
from analysis.logic.queries import replay
from analysis.explore.store import fingerprint


def coloured_philosophers(n: int) -> cpn.Net:
    """The coloured dining philosophers of the issue (the shared model)."""
    from models.classic.philosophers import coloured

    return coloured(n)


def timed_ring(n: int) -> cpn.Net:
    """A timed token going round a ring of n positions, one time unit a step."""
    ring = cpn.colours.integer("R", 0, n - 1, timed=True)
    x = cpn.var("x", ring)
    top = cpn.Module("Ring")
    p = top.place("P", ring, init=[0])
    t = top.transition("Step", delay=1)
    top.arc(p, t, x)
    top.arc(t, p, lambda x: (x + 1) % n)
    return cpn.Net(top)


def reference_bfs(net: cpn.Net) -> tuple[list, list]:
    """Plain BFS over net.successors: states in order found, arcs as (src, dst, be)."""
    index = {net.initial_state: 1}
    order = [net.initial_state]
    arcs = []
    k = 0
    while k < len(order):
        s = order[k]
        k += 1
        for be, t in net.successors(s):
            if t not in index:
                index[t] = len(order) + 1
                order.append(t)
            arcs.append((k, index[t], be))
    return order, arcs


@pytest.fixture(scope="module")
def phil5() -> cpn.Net:
    return coloured_philosophers(5)


def test_matches_reference_bfs(phil5):
    ss = state_space(phil5)
    order, arcs = reference_bfs(phil5)
    assert ss.status == "Full" and ss.stop_reason is None
    assert ss.num_nodes == len(order) and ss.num_arcs == len(arcs)
    assert [ss.state(n) for n in ss.nodes()] == order
    assert [ss.arc(a) for a in ss.arcs()] == arcs
    assert ss.nodes() == range(1, ss.num_nodes + 1) and ss.arcs() == range(1, ss.num_arcs + 1)


def test_node_and_arc_views_agree(phil5):
    ss = state_space(phil5)
    g = nx.MultiDiGraph()
    g.add_nodes_from(ss.nodes())
    for a in ss.arcs():
        s, d, _ = ss.arc(a)
        g.add_edge(s, d, key=a)
    for n in ss.nodes():
        assert ss.node_of(ss.state(n)) == n
        assert ss.out_arcs(n) == sorted(k for _, _, k in g.out_edges(n, keys=True))
        assert sorted(ss.in_arcs(n)) == sorted(k for _, _, k in g.in_edges(n, keys=True))
        assert set(ss.successors(n)) == set(g.successors(n))
        assert set(ss.predecessors(n)) == set(g.predecessors(n))
        assert len(ss.successors(n)) == len(set(ss.successors(n)))
        assert ss.out_degree(n) == g.out_degree(n)
    assert ss.node_of(cpn.State(ss.state(1).marking, 99)) is None


def test_binding_elements_are_interned(phil5):
    ss = state_space(phil5)
    assert len(ss.elements) == len(set(ss.elements))
    assert len(ss.elements) == 15  # 3 transitions x 5 philosophers
    assert ss.arc_transitions().tolist() == [ss.arc(a)[2].transition.index for a in ss.arcs()]


def test_paths_are_shortest_and_replay(phil5):
    ss = state_space(phil5)
    dist = nx.single_source_shortest_path_length(
        nx.DiGraph([(ss.arc(a)[0], ss.arc(a)[1]) for a in ss.arcs()]), 1)
    for n in ss.nodes():
        path = ss.path_to(n)
        assert len(path) == dist[n]
        assert replay(ss, path) == ss.state(n)
        assert ss.nodes_in_path(n)[0] == 1 and ss.nodes_in_path(n)[-1] == n
    assert ss.path_to(1) == []


def test_dead_markings_pt_style():
    ss = state_space(coloured_philosophers(3))
    dead = ss.dead_markings()
    assert len(dead) == 1  # everyone holds the left fork
    assert ss.state(dead[0]).marking[1].size == 3


@pytest.mark.parametrize("limit", [1, 5, 17])
def test_max_nodes_is_partial_and_never_exceeded(phil5, limit):
    full = state_space(phil5)
    ss = state_space(phil5, max_nodes=limit)
    assert ss.status == "Partial" and ss.stop_reason == "max_nodes"
    assert ss.num_nodes <= limit
    # nodes are a prefix of the full exploration, expanded nodes have all their arcs
    assert [ss.state(n) for n in ss.nodes()] == [full.state(n) for n in ss.nodes()]
    for n in range(1, ss.num_expanded + 1):
        assert [ss.arc(a) for a in ss.out_arcs(n)] == [full.arc(a) for a in full.out_arcs(n)]
    for n in range(ss.num_expanded + 1, ss.num_nodes + 1):
        assert ss.out_arcs(n) == [] and not ss.is_expanded(n)
    # unexpanded nodes are not reported dead
    assert all(ss.is_expanded(n) for n in ss.dead_markings())


def test_max_arcs(phil5):
    ss = state_space(phil5, max_arcs=10)
    assert ss.status == "Partial" and ss.stop_reason == "max_arcs" and ss.num_arcs <= 10


def test_max_seconds_zero_is_partial(phil5):
    ss = state_space(phil5, max_seconds=0)
    assert ss.status == "Partial" and ss.stop_reason == "max_seconds"
    assert ss.num_nodes >= 1


def test_limits_that_are_not_reached_give_full(phil5):
    full = state_space(phil5)
    ss = state_space(phil5, max_nodes=full.num_nodes, max_arcs=full.num_arcs, max_seconds=60)
    assert ss.status == "Full" and ss.num_nodes == full.num_nodes


def test_stop_predicate(phil5):
    eat = phil5.place_index("Eat")
    ss = state_space(phil5, stop=lambda s: s.marking[eat].size == 2)
    assert ss.status == "Partial" and ss.stop_reason == "predicate"
    hits = [n for n in ss.nodes() if ss.state(n).marking[eat].size == 2]
    assert hits
    assert state_space(phil5, stop=lambda s: True).num_nodes == 1


def test_branching(phil5):
    ss = state_space(phil5, branching=1)
    assert ss.status == "Partial" and ss.stop_reason == "branching"
    for n in range(1, ss.num_expanded + 1):
        ts = [ss.arc(a)[2].transition for a in ss.out_arcs(n)]
        assert len(ts) == len(set(ts))
    only_take_left = state_space(phil5, branching=lambda be: be.transition.name == "Philosophers'TakeLeft 1")
    assert {only_take_left.arc(a)[2].transition.name for a in only_take_left.arcs()} == {"Philosophers'TakeLeft 1"}
    assert state_space(phil5, branching=100).status == "Full"


def test_bad_options_teach():
    net = coloured_philosophers(2)
    with pytest.raises(cpn.CPNError, match="max_nodes"):
        state_space(net, max_nodes=-1)
    with pytest.raises(cpn.CPNError, match="branching"):
        state_space(net, branching=0)


def test_keyboard_interrupt_gives_partial(phil5):
    calls = {"n": 0}
    real = phil5.successor_keys

    class Interrupting:  # a wrapper of the transition-system protocol
        def __getattr__(self, name):
            return getattr(phil5, name)

        def successor_keys(self, m, key, store):
            calls["n"] += 1
            if calls["n"] == 20:
                raise KeyboardInterrupt
            return real(m, key, store)

    ss = state_space(Interrupting())  # type: ignore[arg-type]
    assert ss.status == "Partial" and ss.stop_reason == "interrupted"
    assert ss.num_expanded == 19
    full = state_space(phil5)
    assert [ss.arc(a) for a in ss.arcs()] == [full.arc(a) for a in full.arcs()][:ss.num_arcs]
    assert all(ss.is_expanded(ss.arc(a)[0]) for a in ss.arcs())


def test_interrupt_in_mid_node_rolls_back(phil5):
    real = phil5.successor_keys

    class Mid:
        calls = 0

        def __getattr__(self, name):
            return getattr(phil5, name)

        @staticmethod
        def _cut(out):
            Mid.calls += 1
            if Mid.calls == 5:
                def gen():
                    yield out[0]
                    raise KeyboardInterrupt
                return gen()
            return out

        def successor_keys(self, m, key, store):
            return self._cut(real(m, key, store))

def test_interrupts_on_the_generated_code_path(monkeypatch):
    # a Net instance (not a wrapper) takes net.successor_keys: interrupt it
    # between nodes and in the middle of a node
    full = state_space(coloured_philosophers(5))
    for mid in (False, True):
        net = coloured_philosophers(5)
        real = net.successor_keys
        calls = {"n": 0}

        def keys(m, key, store, real=real, calls=calls, mid=mid):
            calls["n"] += 1
            out = real(m, key, store)
            if calls["n"] == 7:
                if not mid:
                    raise KeyboardInterrupt

                def gen():
                    yield out[0]
                    raise KeyboardInterrupt
                return gen()
            return out

        monkeypatch.setattr(net, "successor_keys", keys)
        ss = state_space(net)
        assert ss.stop_reason == "interrupted" and ss.num_expanded == 6
        assert [ss.arc(a)[:2] for a in ss.arcs()] == [full.arc(a)[:2] for a in full.arcs()][:ss.num_arcs]
        for n in ss.nodes():
            assert ss.node_of(ss.state(n)) == n


def test_interrupt_inside_the_store_keeps_it_consistent(monkeypatch):
    # Ctrl-C lands between bytecodes: here between indexing a key and numbering its node
    from analysis.explore.store import StateStore

    real = StateStore.add
    calls = {"n": 0}

    def half_add(self, key):
        calls["n"] += 1
        if calls["n"] == 30:
            self._index[key] = len(self) + 1  # what add() does first
            raise KeyboardInterrupt
        return real(self, key)

    monkeypatch.setattr(StateStore, "add", half_add)
    ss = state_space(coloured_philosophers(5), backend="python")
    assert ss.stop_reason == "interrupted" and ss.status == "Partial"
    for n in ss.nodes():
        assert ss.node_of(ss.state(n)) == n
    assert sorted(ss._store._index.values()) == list(ss.nodes())  # no index entry without its node


def test_an_overridden_successors_is_respected():
    # a reduction that drops every Release occurrence: only Net.successors knows
    class NoRelease(cpn.Net):
        def successors(self, state):
            return [(be, s) for be, s in super().successors(state) if be.transition.label != "Philosophers'Release"]

    from models.classic.philosophers import coloured

    base = coloured(4)
    net = coloured(4)
    net.__class__ = NoRelease
    ss = state_space(net)
    assert ss.status == "Full"
    assert all(ss.arc(a)[2].transition.label != "Philosophers'Release" for a in ss.arcs())
    full = state_space(base)
    kept = [a for a in full.arcs() if full.arc(a)[2].transition.label != "Philosophers'Release"]
    assert ss.num_arcs == len(kept) < full.num_arcs


def test_timed_states_include_time_and_condense():
    net = timed_ring(3)
    ss = state_space(net, max_nodes=10)
    assert ss.status == "Partial"  # time grows without bound
    # a step occurs at the time of its token; the new token is one unit later
    assert [ss.state(n).time for n in ss.nodes()] == [0] + list(range(9))
    c = state_space(net, condense=True)
    # 0@0, then 1@1, 2@1, 0@1 and back to 1@1 (condensed: the clock reads 0 each time)
    assert c.status == "Full" and c.num_nodes == 4 and c.num_arcs == 4 and c.condensed
    for n in c.nodes():
        assert replay(c, c.path_to(n)) == c.state(n)


def test_progress_bar_forced(phil5, capsys):
    ss = state_space(phil5, progress=True)
    assert ss.status == "Full" and "nodes" in capsys.readouterr().err
    ss = state_space(phil5, progress=False)
    assert capsys.readouterr().err == ""


def test_fingerprint_is_stable_and_separates():
    ss = state_space(coloured_philosophers(4))
    fps = {fingerprint(ss.state(n)) for n in ss.nodes()}
    assert len(fps) == ss.num_nodes
    assert fingerprint(ss.state(2)) == fingerprint(cpn.State(ss.state(2).marking, 0))


def test_unknown_node_and_arc_teach(phil5):
    ss = state_space(phil5)
    with pytest.raises(cpn.UnknownElementError, match="nodes are 1.."):
        ss.state(0)
    with pytest.raises(cpn.UnknownElementError, match="arcs are 1.."):
        ss.arc(ss.num_arcs + 1)


def test_repr(phil5):
    assert "Full" in repr(state_space(phil5))
    assert "max_nodes" in repr(state_space(phil5, max_nodes=2))


def test_state_space_is_not_shared_between_threads_of_exploration(phil5):
    out = []
    ths = [threading.Thread(target=lambda: out.append(state_space(phil5).num_nodes)) for _ in range(2)]
    for t in ths:
        t.start()
    for t in ths:
        t.join()
    assert out[0] == out[1]


def test_nodes_cut_by_branching_are_not_dead_markings():
    import cpn as _cpn
    from analysis import state_space as _ss

    top = _cpn.Module("B")
    n = _cpn.colours.integer("N", 0, 3)
    c = top.place("C", n, init=[0])
    x = _cpn.var("x", n)
    step = top.transition("Step", guard=lambda x: x < 3)
    top.arc(c, step, x)
    top.arc(step, c, lambda x: x + 1)
    net = _cpn.Net(top)
    full = _ss(net, progress=False)
    assert full.dead_markings() == [4]
    cut = _ss(net, branching=lambda be: False, progress=False)
    assert cut.status == "Partial" and cut.stop_reason == "branching"
    assert cut.dead_markings() == [] and not cut.is_expanded(1)


def _consistent(b) -> None:
    a = b.arcs
    assert len(a.src) == len(a.dst) == len(a.bid) == b.out_start[-1]
    assert max(a.dst, default=0) <= len(b.store) and max(a.bid, default=-1) < len(a.elements)
    assert len(b.parent_arc) == len(b.store) + 1


def test_an_interrupt_after_a_node_keeps_that_node(monkeypatch):
    # Ctrl-C in the clock check that follows a finished node: the node's arcs and the
    # nodes they found both stay (they used to be dropped apart, the arcs kept)
    import time
    import types

    import analysis.explore.bfs as bfsmod
    from analysis.explore.bfs import BreadthFirst

    full = BreadthFirst(coloured_philosophers(5))
    full.run()
    for nth in (3, 10, 20):
        calls = {"n": 0}

        def clock(calls=calls, nth=nth):
            calls["n"] += 1
            if calls["n"] == nth:
                raise KeyboardInterrupt
            return time.perf_counter()

        monkeypatch.setattr(bfsmod, "_time", types.SimpleNamespace(perf_counter=clock))
        b = BreadthFirst(coloured_philosophers(5))
        assert b.run(max_seconds=100) == "interrupted"
        monkeypatch.setattr(bfsmod, "_time", time)
        _consistent(b)
        assert list(b.arcs.dst) == list(full.arcs.dst)[:len(b.arcs.dst)]
        assert b.run() is None and list(b.arcs.dst) == list(full.arcs.dst)  # resumed: the whole space


def test_an_error_in_the_stop_predicate_leaves_no_half_node():
    from analysis.explore.bfs import BreadthFirst

    full = BreadthFirst(coloured_philosophers(5))
    full.run()
    calls = {"n": 0}

    def stop(state):
        calls["n"] += 1
        if calls["n"] == 30:
            raise ValueError("the predicate failed")
        return False

    b = BreadthFirst(coloured_philosophers(5))
    with pytest.raises(ValueError, match="the predicate failed"):
        b.run(stop=stop)
    _consistent(b)
    assert b.run() is None
    assert (list(b.arcs.src), list(b.arcs.dst)) == (list(full.arcs.src), list(full.arcs.dst))
