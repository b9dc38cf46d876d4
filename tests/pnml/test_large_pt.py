"""A large generated P/T net (issue 11, loading linear in the net's size): it loads, and both backends
explore it identically, node for node.  Also: the shared code of constant transitions (cpn/constant.py)
and the witness filter of large priority groups (cpn/net.py) give what the generated code gives
without them.  A correctness test: no timings are asserted (benchmarks/bench_load.py measures them).
"""

from __future__ import annotations

import random

import pytest

import cpn.compiler
import cpn.net
from analysis import state_space
from cpn import pnml

PT = "http://www.pnml.org/version-2009/grammar/ptnet"


def ring_pnml(transitions: int, tokens: int = 8, seed: int = 3) -> str:
    """A ring of ``max(16, transitions // 32)`` places; transition *i* takes a token from each of 1-3
    places among the four from ``i % P`` and puts one on as many among the next four (weight 2
    on every seventh input arc, so demands and effects of more than one token occur too)."""
    rng = random.Random(seed)
    places = max(16, transitions // 32)
    marked = {(j * places) // tokens for j in range(tokens)}
    out = [f'<pnml><net id="Ring" type="{PT}"><page id="g">']
    for p in range(places):
        init = "<initialMarking><text>2</text></initialMarking>" if p in marked else ""
        out.append(f'<place id="p{p}">{init}</place>')
    arcs = 0
    for t in range(transitions):
        out.append(f'<transition id="t{t}"/>')
        k = 1 + t % 3
        base = t % places
        for n, p in enumerate(rng.sample(range(base, base + 4), k)):
            arcs += 1
            w = "<inscription><text>2</text></inscription>" if (t + n) % 7 == 0 else ""
            out.append(f'<arc id="a{arcs}" source="p{p % places}" target="t{t}">{w}</arc>')
        for p in rng.sample(range(base + 4, base + 8), k):
            arcs += 1
            out.append(f'<arc id="a{arcs}" source="t{t}" target="p{p % places}"/>')
    out.append("</page></net></pnml>")
    return "".join(out)


def assert_same(a, b) -> None:
    assert (a.status, a.num_nodes, a.num_arcs, a.num_expanded) == (b.status, b.num_nodes, b.num_arcs, b.num_expanded)
    for n in a.nodes():
        assert a.state(n) == b.state(n), n
    def arcs(ss):
        return [(s, d, be.transition.name, be.values) for s, d, be in (ss.arc(x) for x in ss.arcs())]

    assert arcs(a) == arcs(b)


def test_a_20k_transition_pt_net_loads_and_both_backends_agree():
    text = ring_pnml(20_000)
    net = pnml.loads(text)
    assert len(net.transitions) == 20_000 and len(net.places) == 625
    py = state_space(net, max_nodes=300, backend="python", progress=False)
    comp = state_space(net, max_nodes=300, backend="compiled", progress=False)
    assert comp.backend == "compiled" and py.backend == "python"
    assert py.num_nodes == 300 and py.status == "Partial"
    assert_same(py, comp)


def test_shared_constant_code_and_witness_filter_give_what_generated_code_gives(monkeypatch):
    text = ring_pnml(400)
    fast = pnml.loads(text)
    assert all(c.constant is not None for c in fast._compiled)
    assert fast._filters[0] is not None  # 400 transitions in one priority group: filtered
    monkeypatch.setattr(cpn.compiler, "constant_transition", lambda *args: None)
    monkeypatch.setattr(cpn.net, "_FILTER_MIN", 10**9)
    slow = pnml.loads(text)
    assert all(c.constant is None for c in slow._compiled) and slow._filters == [None]
    a = state_space(fast, max_nodes=3000, backend="python", progress=False)
    b = state_space(slow, max_nodes=3000, backend="python", progress=False)
    assert_same(a, b)
    # the other doors of the net: successors, enabled and fire, in the same order
    for n in range(1, 3000, 250):
        s = a.state(n)
        assert [(be.transition.name, s2) for be, s2 in fast.successors(s)] == \
            [(be.transition.name, s2) for be, s2 in slow.successors(s)]
        assert [be.transition.index for be in fast.enabled(s)] == [be.transition.index for be in slow.enabled(s)]
        for be in fast.enabled(s)[:3]:
            other = slow.enabled(s)[fast.enabled(s).index(be)]
            assert fast.fire(s, be) == slow.fire(s, other)
            assert [repr(m) for m in fast.fire(s, be).marking] == [repr(m) for m in slow.fire(s, other).marking]


def test_a_constant_transition_still_shows_its_plan_and_source():
    net = pnml.loads(ring_pnml(20))
    t = net.transitions[4]
    assert net._compiled[4].constant is not None
    plan = net.binding_plan(t)
    assert plan.variables == () and plan.matchers == () and plan.enumerations == ()
    assert len(plan.steps) == 1 and plan.steps[0].demands  # every check before any loop
    assert "def explore(" in net.source(t)
    # asking for the source does not replace the shared functions
    assert net._compiled[4].enum.__self__ is net._compiled[4].constant


def test_occurring_a_constant_transition_that_is_not_enabled_names_it():
    net = pnml.loads(ring_pnml(20))
    s = net.initial_state
    t = next(t for t in net.transitions if not any(be.transition is t for be in net.enabled(s)))
    with pytest.raises(cpn.errors.InscriptionError, match=rf"transition {t.name}: an inscription raised KeyError"):
        net.occur(s, net.binding_element(t))
