"""Queries (analysis.logic.queries)."""

from __future__ import annotations

import networkx as nx
import pytest

import cpn
from analysis import queries as q
from analysis import state_space


def net() -> cpn.Net:
    ph = cpn.colours.index("PH", 1, 4)
    p = cpn.var("p", ph)
    top = cpn.Module("Phil")
    think = top.place("Think", ph, init=ph.all())
    has_left = top.place("HasLeft", ph)
    eat = top.place("Eat", ph)
    fork = top.place("Fork", ph, init=ph.all())
    tl = top.transition("TakeLeft")
    top.arc(think, tl, p); top.arc(fork, tl, p); top.arc(tl, has_left, p)  # noqa: E702
    tr = top.transition("TakeRight")
    top.arc(has_left, tr, p); top.arc(fork, tr, lambda p: cpn.ms(ph.succ(p))); top.arc(tr, eat, p)  # noqa: E702
    rl = top.transition("Release")
    top.arc(eat, rl, p); top.arc(rl, think, p); top.arc(rl, fork, lambda p: cpn.ms(p, ph.succ(p)))  # noqa: E702
    return cpn.Net(top)


@pytest.fixture(scope="module")
def ss():
    return state_space(net())


@pytest.fixture(scope="module")
def graph(ss):
    g = nx.DiGraph()
    g.add_nodes_from(ss.nodes())
    g.add_edges_from((ss.arc(a)[0], ss.arc(a)[1]) for a in ss.arcs())
    return g


def test_reachable_matches_networkx(ss, graph):
    for a in (1, 2, 7, ss.num_nodes):
        desc = nx.descendants(graph, a) | {a}
        for b in ss.nodes():
            assert q.reachable(ss, a, b) == (b in desc)


def test_bounds(ss):
    ph = ss.net.place("Eat").colour_set
    assert q.upper_integer_bound(ss, "Eat") == 2
    assert q.lower_integer_bound(ss, "Eat") == 0
    assert q.upper_integer_bound(ss, "Phil'Fork 1") == 4
    assert q.upper_multiset_bound(ss, "Eat") == cpn.MultiSet(list(ph.all()))
    assert q.lower_multiset_bound(ss, "Eat") == cpn.MultiSet()
    assert q.lower_multiset_bound(ss, "Think").size == 0
    with pytest.raises(cpn.UnknownElementError):
        q.upper_integer_bound(ss, "Nowhere")


def test_search_nodes_and_arcs(ss):
    eat = ss.net.place_index("Eat")
    two = q.search_nodes(ss, lambda s: s.marking[eat].size == 2)
    assert two and all(ss.state(n).marking[eat].size == 2 for n in two)
    assert q.search_nodes(ss, lambda s: s.marking[eat].size == 2, limit=1) == two[:1]
    assert q.search_nodes(ss, lambda s: True, nodes=[5, 3]) == [5, 3]
    rel = q.search_arcs(ss, lambda be: be.transition.name == "Phil'Release 1")
    assert rel and all(ss.arc(a)[2].transition.name == "Phil'Release 1" for a in rel)
    assert len(q.search_arcs(ss, lambda be: True, limit=3)) == 3


def test_home_and_dead(ss):
    dead = q.dead_markings(ss)
    assert len(dead) == 1
    # from every marking all philosophers can take their left fork: the deadlock is home
    assert q.home_markings(ss) == dead
    assert q.is_home_marking(ss, dead[0]) and not q.is_home_marking(ss, 1)


def test_shortest_path_replays(ss, graph):
    eat = ss.net.place_index("Eat")
    for target in (ss.num_nodes, q.dead_markings(ss)[0], 9):
        path = q.shortest_path(ss, target)
        assert len(path) == nx.shortest_path_length(graph, 1, target)
        assert q.replay(ss, path) == ss.state(target)
    path = q.shortest_path(ss, lambda s: s.marking[eat].size == 2)
    s = q.replay(ss, path)
    assert s.marking[eat].size == 2
    first = min(q.search_nodes(ss, lambda s: s.marking[eat].size == 2),
                key=lambda n: nx.shortest_path_length(graph, 1, n))
    assert len(path) == nx.shortest_path_length(graph, 1, first)
    assert q.nodes_in_path(ss, 1) == [1]
    with pytest.raises(q.NoPathError):
        q.shortest_path(ss, lambda s: False)
    with pytest.raises(LookupError):
        q.shortest_path(ss, lambda s: False)
