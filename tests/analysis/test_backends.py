"""The compiled backend gives what the Python backend gives, node for node.

Every untimed classic model, the small MCC instances (the larger ones in
``test_backends_slow.py``), random nets of the SNAKES differential tests and
nets built to reach the kernel's corners (priorities, inhibitor and reset
arcs, code segments, free variables, growing counts, counts past 2**63) are
explored by both backends; nodes (states, in the same numbers), arcs
(source, target, binding element), the distinct binding elements, shortest
paths, the standard report, CTL answers with their counterexamples and the
query functions must be equal.  Partial spaces (each stop option) too.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings

import cpn
from analysis.logic import ctl, queries
from analysis import report_dict, standard_report, state_space
from cpn.unfold import NotUnfoldable, unfold
from models.classic import (
    dining_philosophers,
    distributed_database,
    limit_protocol,
    philosophers,
    resource_allocation,
    simple_protocol,
    telephones,
)

HERE = Path(__file__).resolve().parent
MCC = HERE.parent / "data" / "mcc"  # copies of the MCC files, sources in tests/data/README.md


def _load(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    return mod


RANDOM = _load(HERE.parent / "cpn" / "test_snakes_differential.py", "random_nets")


def features_net() -> cpn.Net:
    """Priorities, inhibitor and reset arcs, a pure read (double arc), a code
    segment, a free variable and multiplicities."""
    N = cpn.colours.integer("N", 0, 3)
    x, y, z = cpn.var("x", N), cpn.var("y", N), cpn.var("z", N)
    top = cpn.Module("F")
    a = top.place("A", N, init=[0, 1, 1, 2])
    b = top.place("B", N)
    c = top.place("C", N, init=[3])
    r = top.place("R", N)
    t1 = top.transition("Move", guard=lambda x: x < 3)
    top.arc(a, t1, x)
    top.arc(t1, b, lambda x: cpn.ms(x, (x + 1) % 4))
    top.arc(c, t1, z, both=True)
    top.inhibitor(r, t1, weight=2)
    t2 = top.transition("Pack", code=lambda x: (x * 2) % 4, outputs=("y",))
    top.arc(b, t2, x)
    top.arc(t2, r, y)
    t3 = top.transition("Flush", priority=cpn.P_HIGH, guard=lambda x, y: x + y == 3)
    top.arc(r, t3, x)
    top.reset(b, t3)
    top.arc(t3, a, y)
    return cpn.Net(top)


def growing_net() -> cpn.Net:
    """An unbounded place that needs ever wider fields (the kernel widens them)."""
    top = cpn.Module("Grow")
    p = top.place("P", cpn.UNIT, init=[()])
    q = top.place("Q", cpn.UNIT)
    t = top.transition("T")
    top.arc(p, t, cpn.Const(()))
    top.arc(t, p, cpn.Const(()))
    top.arc(t, q, 3 * cpn.Const(()))
    u = top.transition("Eat")
    top.arc(q, u, 2 * cpn.Const(()))
    return cpn.Net(top)


MODELS = {
    "philosophers coloured 5": lambda: philosophers.coloured(5),
    "philosophers pt 5": lambda: philosophers.pt(5),
    "dining philosophers": dining_philosophers.net,
    "distributed database 3": lambda: distributed_database.net(3),
    "resource allocation": resource_allocation.net,
    "telephones 3": lambda: telephones.net(3),
    "features": features_net,
}
PARTIAL = {
    "telephones 5": lambda: telephones.net(5),
    "growing": growing_net,
}


def assert_same(a, b, paths: bool = True) -> None:
    """Node for node: the same graph with the same numbers."""
    assert (a.status, a.stop_reason, a.num_nodes, a.num_arcs, a.num_expanded) == \
        (b.status, b.stop_reason, b.num_nodes, b.num_arcs, b.num_expanded)
    for n in a.nodes():
        sa, sb = a.state(n), b.state(n)
        assert sa == sb, n
        assert [repr(m) for m in sa.marking] == [repr(m) for m in sb.marking], n  # the values' own classes
    assert [a.arc(x) for x in a.arcs()] == [b.arc(x) for x in b.arcs()]
    assert list(a.elements) == list(b.elements)
    assert a.dead_markings() == b.dead_markings()
    assert a.arc_starts() == b.arc_starts()
    if paths:
        for n in list(a.nodes())[::max(1, a.num_nodes // 40)]:
            assert a.path_to(n) == b.path_to(n)
            assert a.nodes_in_path(n) == b.nodes_in_path(n)
            assert b.node_of(a.state(n)) == n


def report_data(ss) -> dict:
    d = report_dict(standard_report(ss))
    d["statistics"].pop("seconds", None)
    d["statistics"].pop("scc_seconds", None)
    d["statistics"].pop("backend", None)
    return json.loads(json.dumps(d, default=str))


@pytest.mark.parametrize("name", sorted(MODELS))
def test_full_spaces_are_equal(name):
    net = MODELS[name]()
    py = state_space(net, backend="python")
    co = state_space(net, backend="compiled")
    assert py.backend == "python" and co.backend == "compiled"
    assert py.status == "Full"
    assert_same(py, co)
    assert report_data(py) == report_data(co)
    for formula in ("AG not dead", "EF dead", "AG EF initial", "EF AG not dead"):
        rp, rc = ctl.check(py, formula), ctl.check(co, formula)
        assert (rp.holds, rp.path) == (rc.holds, rc.path), formula
    assert queries.home_markings(py) == queries.home_markings(co)
    for p in net.places:
        assert queries.upper_multiset_bound(py, p.index) == queries.upper_multiset_bound(co, p.index)
        assert queries.lower_integer_bound(py, p.index) == queries.lower_integer_bound(co, p.index)
    assert queries.search_nodes(py, lambda s: bool(s.marking[0])) == \
        queries.search_nodes(co, lambda s: bool(s.marking[0]))


@pytest.mark.parametrize("name", sorted(MODELS) + sorted(PARTIAL))
@pytest.mark.parametrize("limit", [{"max_nodes": 0}, {"max_nodes": 1}, {"max_nodes": 7}, {"max_nodes": 60},
                                   {"max_arcs": 0}, {"max_arcs": 5}, {"max_arcs": 100},
                                   {"max_nodes": 300, "max_arcs": 500}])
def test_partial_spaces_are_equal(name, limit):
    net = (MODELS.get(name) or PARTIAL[name])()
    py = state_space(net, backend="python", **limit)
    co = state_space(net, backend="compiled", **limit)
    assert_same(py, co, paths=False)


@pytest.mark.parametrize("name", sorted(PARTIAL))
def test_infinite_spaces_agree_up_to_a_limit(name):
    net = PARTIAL[name]()
    py = state_space(net, backend="python", max_nodes=1500)
    co = state_space(net, backend="compiled", max_nodes=1500)
    assert py.status == "Partial"
    assert_same(py, co)


def test_growing_counts_widen_the_fields(monkeypatch):
    from analysis.explore.compiled.layout import Layout

    net = growing_net()
    filled = state_space(net, backend="compiled", max_nodes=2000)
    # fields as narrow as the counts first need (no spare bits spread), so that they must widen
    monkeypatch.setattr(Layout, "filled", lambda self, max_bits=None: self)
    co = state_space(net, backend="compiled", max_nodes=2000)
    assert co.backend_info["widenings"] >= 3  # 1 -> 4 -> 8 -> 16 bits for place Q
    assert filled.backend_info["widenings"] < co.backend_info["widenings"]  # the spare bits were used
    q = co.net.place_index("Q")
    assert max(co.state(n).marking[q].size for n in co.nodes()) > 1000
    assert_same(filled, co)


def test_the_kernels_node_capacity_ends_a_run_partial_and_says_so(monkeypatch):
    """Arcs name nodes in 32 bits: at the capacity the run stops, Partial, with a warning
    (the capacity lowered here so that a small net reaches it)."""
    from analysis.explore.compiled import kernel

    net = growing_net()
    want = state_space(net, backend="python", max_nodes=50)
    monkeypatch.setattr(kernel, "MAX_NODES", 50)
    with pytest.warns(RuntimeWarning, match="at most 50 nodes"):
        co = state_space(net, backend="compiled")
    assert co.status == "Partial" and co.num_nodes == 50
    assert_same(want, co)


def test_counts_past_the_kernel_fall_back_or_fail_clearly():
    top = cpn.Module("Huge")
    p = top.place("P", cpn.UNIT, init=[()])
    q = top.place("Q", cpn.UNIT)
    t = top.transition("T")
    top.arc(p, t, cpn.Const(()))
    top.arc(t, p, cpn.Const(()))
    top.arc(t, q, (2 ** 61) * cpn.Const(()))
    net = cpn.Net(top)
    with pytest.raises(cpn.CPNError, match=r"Huge'Q 1.*2\*\*63"):
        state_space(net, max_nodes=10, backend="compiled")
    auto = state_space(net, max_nodes=10)
    assert auto.backend == "python" and "2**63" in auto.backend_note
    assert_same(state_space(net, max_nodes=10, backend="python"), auto)
    assert auto.state(10).marking[1].size == 9 * 2 ** 61


def test_auto_says_why_not_compiled():
    from models.classic import timed_protocol

    assert state_space(philosophers.coloured(3)).backend == "compiled"
    ss = state_space(limit_protocol.net(1, 2))
    assert ss.backend == "python" and "infinite colour set" in ss.backend_note
    assert state_space(simple_protocol.net(), max_nodes=5).backend == "python"
    timed = state_space(timed_protocol.net(), max_nodes=20)
    assert timed.backend == "python" and "timed" in timed.backend_note
    ss = state_space(philosophers.coloured(3), branching=1)
    assert ss.backend == "python" and "branching" in ss.backend_note
    with pytest.raises(cpn.CPNError, match="compiled.*timed"):
        state_space(timed_protocol.net(), backend="compiled")
    with pytest.raises(cpn.CPNError, match="backend must be"):
        state_space(philosophers.coloured(3), backend="fast")


def test_unfolding_refuses_what_it_cannot_evaluate():
    N = cpn.colours.integer("N", 0, 3)
    x = cpn.var("x", N)
    top = cpn.Module("Bad")
    a = top.place("A", N, init=[0])
    b = top.place("B", N)
    t = top.transition("T")
    top.arc(a, t, x)
    top.arc(t, b, lambda x: x if x != 2 else 1 // (x - 2))  # raises for x = 2, a binding never reached
    net = cpn.Net(top)
    with pytest.raises(NotUnfoldable, match="ZeroDivisionError.*x=2"):
        unfold(net)
    assert state_space(net).backend == "python"  # the Python backend only evaluates what occurs
    INF = cpn.colours.integer("INF")
    top2 = cpn.Module("Inf")
    top2.place("P", INF, init=[1])
    with pytest.raises(NotUnfoldable, match="infinite colour set"):
        unfold(cpn.Net(top2))


def test_overridden_successors_are_not_bypassed():
    class NoRelease(cpn.Net):
        def successors(self, state):
            return [(be, s) for be, s in super().successors(state) if be.transition.label != "Philosophers'Release"]

    net = philosophers.coloured(4)
    net.__class__ = NoRelease
    ss = state_space(net)
    assert ss.backend == "python" and "overrides" in ss.backend_note
    assert all(ss.arc(a)[2].transition.label != "Philosophers'Release" for a in ss.arcs())


RANDOM_SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _random_net(spec) -> cpn.Net:
    return RANDOM.build(spec)


def _random_check(net) -> None:
    from analysis.report.sections import _fairness_numpy, fairness

    py = state_space(net, backend="python")
    co = state_space(net, backend="compiled")
    assert_same(py, co)
    assert fairness(co) == _fairness_numpy(py)


@RANDOM_SETTINGS
@given(RANDOM.pt_nets())
def test_random_pt_nets(spec):
    _random_check(_random_net(spec))


@RANDOM_SETTINGS
@given(RANDOM.coloured_nets())
def test_random_coloured_nets(spec):
    _random_check(_random_net(spec))


SMALL_MCC = ["DatabaseWithMutex-COL-02", "ERK-PT-000001", "FMS-PT-00002", "LamportFastMutEx-COL-2",
             "NeoElection-COL-2", "Philosophers-PT-000005", "TokenRing-COL-005", "UtilityControlRoom-COL-Z2T4N02"]


@pytest.mark.skipif(not MCC.is_dir(), reason=f"MCC reference folder {MCC} is missing")
@pytest.mark.parametrize("instance", SMALL_MCC)
def test_mcc_instances(instance):
    from cpn import pnml

    net = pnml.load(MCC / instance / "model.pnml")
    py = state_space(net, backend="python")
    co = state_space(net, backend="compiled")
    assert_same(py, co)
    assert report_data(py) == report_data(co)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_fairness_kernel_equals_the_numpy_version(name):
    from analysis.report.sections import _fairness_numpy, fairness

    for backend in ("python", "compiled"):
        ss = state_space(MODELS[name](), backend=backend)
        assert fairness(ss) == _fairness_numpy(ss)


@pytest.mark.skipif(not MCC.is_dir(), reason=f"MCC reference folder {MCC} is missing")
@pytest.mark.parametrize("instance", ["FMS-PT-00002", "NeoElection-COL-2", "TokenRing-COL-005"])
@pytest.mark.parametrize("use_triggers", [False, True])
def test_both_ways_of_finding_candidates_agree(instance, use_triggers, monkeypatch):
    """The kernel's two enabling scans (every unfolded transition, or those listed under a marked
    slot, chosen by the net's shape) give the Python backend's graph, each forced on every instance."""
    from analysis.explore.compiled import explore as E
    from cpn import pnml

    real = E._triggers
    monkeypatch.setattr(E, "_triggers", lambda u: (*real(u)[:3], use_triggers))
    net = pnml.load(MCC / instance / "model.pnml")
    assert_same(state_space(net, backend="python"), state_space(net, backend="compiled"))


def test_a_huge_binding_set_is_refused_without_being_listed():
    """BART-COL-002's TrainStable has billions of bindings on the saturated marking: the unfolding must
    stop at its limit, not list them (it once took 22 GB and the machine's OOM killer)."""
    import itertools

    from cpn.unfold import NotUnfoldable, unfold
    from models.classic.philosophers import coloured

    net = coloured(5)
    drawn = []
    endless = itertools.count()

    def enum(marking):
        for i in endless:
            drawn.append(i)
            yield (i,)

    net._compiled[0].enum = enum
    with pytest.raises(NotUnfoldable, match="more than 1000 binding elements"):
        unfold(net, max_transitions=1000)
    assert len(drawn) <= 1001
    with pytest.raises(NotUnfoldable, match="more than 3 binding elements"):
        unfold(coloured(5), max_transitions=3)  # the ordinary way: five bindings of the first transition


@pytest.mark.parametrize("colours_on_place", [20, 70, 130])
def test_place_columns_of_places_wider_than_a_word(colours_on_place):
    """The compiled store groups nodes by a place's multiset three ways (one colour, fields within one
    64-bit key, several words); each gives the Python store's multisets for every node."""
    from analysis.report.sections import boundedness

    C = cpn.colours.index(f"C{colours_on_place}", 1, colours_on_place)
    x = cpn.var("x", C)
    top = cpn.Module("Wide")
    a = top.place("A", C, init=C.all())
    b = top.place("B", C)
    t = top.transition("Move")
    top.arc(a, t, x)
    top.arc(t, b, x)
    net = cpn.Net(top)
    py = state_space(net, backend="python", max_nodes=300)
    co = state_space(net, backend="compiled", max_nodes=300)
    assert_same(py, co, paths=False)
    for p in range(len(net.places)):
        ids, values = co.place_column(p)
        assert [values[i] for i in ids.tolist()] == [co.state(n).marking[p] for n in co.nodes()]
    assert boundedness(py) == boundedness(co)


@pytest.mark.parametrize("name", sorted(MODELS) + sorted(PARTIAL))
@pytest.mark.parametrize("limit", [{}, {"max_nodes": 1}, {"max_nodes": 40}])
def test_one_pass_bounds_equal_the_place_columns(name, limit, monkeypatch):
    # the compiled store's one pass over its rows against the general path over place columns
    from analysis.explore.statespace import StateSpace
    from analysis.report.sections import boundedness

    net = (MODELS.get(name) or PARTIAL[name])()
    kw = limit or ({"max_nodes": 3000} if name in PARTIAL else {})
    co = state_space(net, backend="compiled", **kw)
    fast = boundedness(co)
    assert co.count_bounds() is not None
    monkeypatch.setattr(StateSpace, "count_bounds", lambda self: None)
    assert boundedness(state_space(net, backend="compiled", **kw)) == fast
