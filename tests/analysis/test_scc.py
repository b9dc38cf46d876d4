"""SCC graphs (analysis.explore.scc), checked against networkx."""

from __future__ import annotations

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cpn
from analysis import scc_graph, state_space
from analysis.explore.scc import csr, has_cycle, strongly_connected


def random_net(edges: list[tuple[int, int]], n: int) -> cpn.Net:
    """A net whose state space is the graph: one token on place 'At' moving along edges."""
    node = cpn.colours.integer("Node", 0, n - 1)
    x = cpn.var("x", node)
    top = cpn.Module("G")
    at = top.place("At", node, init=[0])
    for k, (a, b) in enumerate(edges):
        t = top.transition(f"E{k}", guard=lambda x, a=a: x == a)
        top.arc(at, t, x)
        top.arc(t, at, lambda x, b=b: b)
    return cpn.Net(top)


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 7).flatmap(
    lambda n: st.tuples(st.just(n), st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=14))))
def test_components_match_networkx(case):
    n, edges = case
    ss = state_space(random_net(edges, n))
    g = nx.MultiDiGraph()
    g.add_nodes_from(ss.nodes())
    g.add_edges_from((ss.arc(a)[0], ss.arc(a)[1]) for a in ss.arcs())
    scc = scc_graph(ss)
    expected = {frozenset(c) for c in nx.strongly_connected_components(g)}
    got = {frozenset(scc.members(c)) for c in scc.components()}
    assert got == expected
    assert scc.num_nodes == len(expected)
    cond = nx.condensation(g)
    assert scc.num_distinct_arcs == cond.number_of_edges()
    assert scc.num_arcs == sum(1 for a in ss.arcs() if scc.component(ss.arc(a)[0]) != scc.component(ss.arc(a)[1]))
    assert scc.component(1) == 1
    # topological numbering
    for c in scc.components():
        assert all(d > c for d in scc.successors(c))
    assert {frozenset(scc.members(c)) for c in scc.terminal} == {
        frozenset(cond.nodes[c]["members"]) for c in cond if cond.out_degree(c) == 0}
    for c in scc.trivial:
        (v,) = scc.members(c)
        assert not g.has_edge(v, v)
    assert has_cycle(ss.num_nodes, ss.arc_sources(), ss.arc_targets()) == (not nx.is_directed_acyclic_graph(g))


def test_iterative_on_a_long_chain():
    # 50,000 nodes in a row: a recursive Tarjan would overflow the stack
    n = 50_000
    starts, targets = csr(n, list(range(1, n)), list(range(2, n + 1)))
    comp, count = strongly_connected(n, starts, targets)
    assert count == n
    starts, targets = csr(n, list(range(1, n + 1)), list(range(2, n + 1)) + [1])
    comp, count = strongly_connected(n, starts, targets)
    assert count == 1


def test_cached_and_unknown_component():
    ss = state_space(random_net([(0, 1), (1, 0)], 2))
    assert scc_graph(ss) is scc_graph(ss)
    with pytest.raises(cpn.UnknownElementError, match="components are 1..1"):
        scc_graph(ss).members(2)
