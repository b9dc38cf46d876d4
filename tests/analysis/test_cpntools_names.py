"""CPN Tools' query-function names (analysis.cpntools) give the library's answers, and docs/queries.md lists them."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from analysis import cpntools as Q
from analysis import (dead_markings, fairness, home_markings, liveness, reachable, scc_graph, search_arcs,
                      search_nodes, state_space, upper_integer_bound)
from models.classic import resource_allocation, simple_protocol

DOC = Path(__file__).resolve().parents[2] / "docs" / "queries.md"


@pytest.fixture(scope="module", params=["simple_protocol", "resource_allocation"])
def ss(request):
    mod = {"simple_protocol": simple_protocol, "resource_allocation": resource_allocation}[request.param]
    return state_space(mod.net())


def test_every_name_is_documented_in_the_table():
    doc = DOC.read_text()
    rows = re.findall(r"^\| `([A-Za-z]+)", doc, flags=re.M)
    documented = set(re.findall(r"`([A-Z][A-Za-z]+)\(ss", doc)) | {"InitNode"}
    assert set(Q.__all__) == documented
    assert {r for r in rows} <= set(Q.__all__) | {"Mark"}


def test_lists_and_predicates_agree_with_the_library(ss):
    assert Q.NoOfNodes(ss) == ss.num_nodes and Q.NoOfArcs(ss) == ss.num_arcs and Q.InitNode == 1
    assert Q.ListDeadMarkings(ss) == dead_markings(ss)
    assert Q.ListHomeMarkings(ss) == home_markings(ss)
    assert [n for n in range(1, ss.num_nodes + 1) if Q.DeadMarking(ss, n)] == dead_markings(ss)
    assert [n for n in range(1, ss.num_nodes + 1) if Q.HomeMarking(ss, n)] == home_markings(ss)
    lv = liveness(ss)
    assert Q.ListDeadTIs(ss) == list(lv.dead_transitions) and Q.ListLiveTIs(ss) == list(lv.live_transitions)
    place = ss.net.places[0]
    big = Q.UpperInteger(ss, place.name)
    assert big == upper_integer_bound(ss, place.name)
    assert Q.PredAllNodes(ss, lambda n: len(Q.Mark(ss, place.name, n)) == big) == \
        search_nodes(ss, lambda s: len(s.marking[place.index]) == big)
    t = ss.net.transitions[0]
    assert Q.PredAllArcs(ss, lambda a: Q.ArcToBE(ss, a).transition is t) == \
        search_arcs(ss, lambda be: be.transition is t)
    assert Q.PredNodes(ss, None, lambda n: n % 2 == 0, 3) == [2, 4, 6]
    assert Q.EvalAllNodes(ss, lambda n: n)[-1] == ss.num_nodes


def test_graph_and_paths(ss):
    for n in (1, ss.num_nodes):
        assert Q.OutNodes(ss, n) == ss.successors(n) and Q.InNodes(ss, n) == ss.predecessors(n)
        for a in Q.OutArcs(ss, n):
            assert Q.SourceNode(ss, a) == n
        for a in Q.InArcs(ss, n):
            assert Q.DestNode(ss, a) == n
    target = ss.num_nodes
    nodes = Q.NodesInPath(ss, 1, target)
    arcs = Q.ArcsInPath(ss, 1, target)
    assert nodes[0] == 1 and nodes[-1] == target and len(arcs) == len(nodes) - 1
    assert len(nodes) == len(ss.nodes_in_path(target))            # shortest, as the BFS parents
    for a, (u, v) in zip(arcs, zip(nodes, nodes[1:])):
        assert (Q.SourceNode(ss, a), Q.DestNode(ss, a)) == (u, v)
    for n1, n2 in ((1, target), (target, 1), (2, 1)):
        assert Q.Reachable(ss, n1, n2) == Q.SccReachable(ss, n1, n2) == reachable(ss, n1, n2)
        assert bool(Q.NodesInPath(ss, n1, n2)) == reachable(ss, n1, n2)
    g = scc_graph(ss)
    assert Q.SccNoOfNodes(ss) == g.num_nodes and Q.SccNoOfArcs(ss) == g.num_arcs
    assert Q.AllReachable(ss) == (g.num_nodes == 1)
    assert Q.SccListTerminal(ss) == list(g.terminal)
    assert all(Q.SccTerminal(ss, c) for c in Q.SccListTerminal(ss))
    assert 1 in Q.SccToNodes(ss, Q.NodeToScc(ss, 1))
    assert Q.HomeSpace(ss, [n for c in g.terminal for n in g.members(c)[:1]])
    assert Q.HomeSpace(ss, list(range(1, ss.num_nodes + 1)))


def test_fairness_lists_nest_and_dead_instances(ss):
    f = fairness(ss)
    imp, fair, just = Q.ListImpartialTIs(ss), Q.ListFairTIs(ss), Q.ListJustTIs(ss)
    assert set(imp) <= set(fair) <= set(just)
    assert imp == sorted(t for t, v in f.per_transition.items() if v == "Impartial") or not f.infinite_sequences
    names = [t.name for t in ss.net.transitions]
    assert Q.TIsDead(ss, names, 1) == (ss.num_arcs == 0)
    for n in dead_markings(ss):
        assert Q.TIsDead(ss, names, n)
