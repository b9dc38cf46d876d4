"""Stubborn sets on the compiled backend (analysis/explore/compiled/stubborn.py).

The compiled kernel makes the same choice of stubborn set as the Python
backend (same seeds, same closure order, same work budget), so its graph is
node for node and arc for arc the Python stubborn-set graph; and, as that
graph, it has the full graph's dead markings, the full graph's verdicts for
the formulas it was made for, and paths that replay with ``net.fire``.
Larger sweeps: the ``slow`` tests at the end.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cpn
from analysis import ctl, state_space
from analysis.reduce import ReductionError, Stubborn
from cpn import pnml
from models.classic import dining_philosophers, distributed_database, limit_protocol, philosophers, \
    resource_allocation, simple_protocol, timed_protocol

pytest.importorskip("numba")

HERE = Path(__file__).resolve().parent
MCC = HERE.parent / "data" / "mcc"


def _differential():
    pytest.importorskip("snakes.nets")
    spec = importlib.util.spec_from_file_location("_snakes_differential_rc", HERE.parent / "cpn" /
                                                  "test_snakes_differential.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


DIFF = _differential()
RANDOM = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def dead_states(ss) -> set:
    return {ss.state(n) for n in ss.dead_markings()}


def assert_same_graph(a, b):
    """*a* and *b* have the same nodes in the same order and the same arcs."""
    assert (a.num_nodes, a.num_arcs, a.status) == (b.num_nodes, b.num_arcs, b.status)
    assert [a.state(n) for n in range(1, a.num_nodes + 1)] == [b.state(n) for n in range(1, b.num_nodes + 1)]
    assert [a.arc(i) for i in range(1, a.num_arcs + 1)] == [b.arc(i) for i in range(1, b.num_arcs + 1)]


def check(net, spec=None, full=None):
    """The compiled stubborn graph: the full graph's dead markings, the Python stubborn graph itself."""
    spec = spec or Stubborn()
    full = full or state_space(net)
    comp = state_space(net, reduce=spec, backend="compiled")
    py = state_space(net, reduce=spec, backend="python")
    assert comp.backend == "compiled" and py.backend == "python"
    assert comp.status == "Full"
    assert dead_states(comp) == dead_states(full)
    assert_same_graph(comp, py)
    ci, pi = comp.reduction.info, py.reduction.info
    for k in ("stubborn level", "nodes reduced", "nodes fully expanded", "fully expanded by the proviso"):
        assert ci[k] == pi[k], k
    return full, comp


CLASSIC = {
    "dining": dining_philosophers.net,
    "resource allocation": resource_allocation.net,
    "distributed database n=4": lambda: distributed_database.net(n=4),
    "simple protocol": simple_protocol.net,
    "limit protocol (1, 10)": lambda: limit_protocol.net(limit=1, packets=10),
    "philosophers pt 6": lambda: philosophers.pt(6),
    "philosophers coloured 7": lambda: philosophers.coloured(7),
}


@pytest.mark.parametrize("name", sorted(CLASSIC))
def test_compiled_stubborn_sets_on_classic_models(name):
    net = CLASSIC[name]()
    if state_space(net, max_nodes=1).backend != "compiled":
        pytest.skip(f"{name} does not unfold")
    check(net)


@pytest.mark.parametrize("instance", ["Philosophers-COL-000005", "TokenRing-COL-005", "DatabaseWithMutex-COL-02",
                                      "LamportFastMutEx-COL-2", "CircularTrains-PT-012"])
def test_compiled_stubborn_sets_on_mcc_instances(instance):
    check(pnml.load(MCC / instance / "model.pnml"))


@RANDOM
@given(st.one_of(DIFF.pt_nets(), DIFF.coloured_nets()))
def test_compiled_stubborn_sets_on_random_nets(spec):
    net = DIFF.build(spec)
    check(net, full=state_space(net, backend="python"))


# ---------------------------------------------------------------------- formulas: visible slots, proviso
def _formulas(n_places: int):
    place = st.integers(0, n_places - 1).map(lambda i: f'"p{i}"')
    atom = st.one_of(st.builds(lambda p, k: f"tokens({p}) <= {k}", place, st.integers(0, 3)),
                     st.builds(lambda p: f"marked({p})", place), st.just("dead"))
    state = st.one_of(atom, st.builds(lambda a, b: f"({a} and not {b})", atom, atom))
    unary = st.builds(lambda op, a: f"{op} {a}", st.sampled_from(["AG", "EF", "AF", "EG"]), state)
    until = st.builds(lambda q, a, b: f"{q}[ {a} U {b} ]", st.sampled_from(["A", "E"]), state, state)
    return st.one_of(unary, until)


@st.composite
def net_and_formula(draw):
    spec = draw(st.one_of(DIFF.pt_nets(), DIFF.coloured_nets()))
    return spec, draw(_formulas(len(spec[1])))


def check_formula(net, formula, full=None):
    full = full or state_space(net)
    _, comp = check(net, Stubborn(properties=[formula]), full)
    want = ctl.check(full, formula)
    got = ctl.check(comp, formula)
    assert got.holds == want.holds, (formula, comp.reduction.info)
    if got.path:  # a witness or counterexample is a real occurrence sequence
        states = got.replay()
        assert len(states) == len(got.path) + 1
    return comp


@RANDOM
@given(net_and_formula())
def test_compiled_stubborn_sets_for_a_formula_on_random_nets(case):
    spec, formula = case
    net = DIFF.build(spec)
    check_formula(net, formula, state_space(net, backend="python"))


PHIL_FORMULAS = ['AG tokens("Eat") <= 1', 'EF tokens("Eat") = 3', 'AF tokens("HasLeft") >= 1',
                 'EG tokens("Eat") = 0', 'A[ tokens("Eat") = 0 U tokens("HasLeft") = 6 ]',
                 'E[ tokens("Eat") <= 1 U dead ]']


@pytest.mark.parametrize("formula", PHIL_FORMULAS)
def test_compiled_stubborn_sets_for_a_formula_on_the_philosophers(formula):
    comp = check_formula(philosophers.coloured(6), formula)
    assert comp.reduction.proviso and comp.reduction.visible is not None


def test_the_cycle_proviso_fires_in_the_kernel():
    """A net whose reduced graph closes cycles: the proviso expands some nodes fully, as in Python."""
    net = pnml.load(MCC / "DatabaseWithMutex-COL-02" / "model.pnml")
    comp = check_formula(net, 'AG tokens("RecBuff") <= 1')
    info = comp.reduction.info
    assert info["fully expanded by the proviso"] > 0 and info["nodes reduced"] > 0


def test_counterexample_on_a_compiled_stubborn_graph_replays():
    net = philosophers.coloured(10)
    ss = state_space(net, reduce="stubborn")
    assert ss.backend == "compiled"
    r = ctl.check(ss, "AG not dead")
    assert not r.holds and net.enabled(r.replay()[-1]) == []
    s = net.initial_state
    for be in ss.path_to(ss.dead_markings()[0]):
        s = net.fire(s, be)
    assert s == ss.state(ss.dead_markings()[0])


# ---------------------------------------------------------------------- routing and limits
def test_auto_picks_the_compiled_stubborn_sets_and_python_says_why_not():
    net = philosophers.coloured(8)
    auto = state_space(net, reduce="stubborn")
    assert auto.backend == "compiled" and auto.backend_note is None
    assert auto.reduction.info["backend"] == "compiled"
    py = state_space(net, reduce="stubborn", backend="python")
    assert py.backend == "python" and "backend='python'" in py.backend_note
    tr = state_space(net, reduce=Stubborn(level="transitions"))
    assert tr.backend == "python" and "level='transitions'" in tr.backend_note
    both = state_space(net, reduce="stubborn+symmetry")
    assert both.backend == "python" and "alone" in both.backend_note
    stopped = state_space(net, reduce="stubborn", stop=lambda s: False)
    assert stopped.backend == "python" and "stop predicate" in stopped.backend_note


def test_forcing_the_compiled_backend_names_why_it_cannot():
    net = philosophers.coloured(4)
    for reduce, why in (("stubborn+symmetry", "alone"), (Stubborn(level="transitions"), "level='transitions'")):
        with pytest.raises(ReductionError, match=why):
            state_space(net, reduce=reduce, backend="compiled")
    with pytest.raises(ReductionError, match="stop predicate"):
        state_space(net, reduce="stubborn", backend="compiled", stop=lambda s: False)
    with pytest.raises(ReductionError, match="timed.*sweep"):  # the reduction's own refusal comes first
        state_space(timed_protocol.net(packets=("a",), success=10), reduce="stubborn", backend="compiled")
    top = cpn.Module("Inf")
    a = top.place("A", cpn.colours.integer("I"), init=[0])
    t = top.transition("T")
    x = cpn.var("x", cpn.colours.integer("I"))
    top.arc(a, t, x)
    top.arc(t, a, lambda x: x + 1)
    with pytest.raises(ReductionError, match="infinite colour set"):
        state_space(cpn.Net(top), reduce="stubborn", backend="compiled", max_nodes=5)


@pytest.mark.parametrize("limit", [{"max_nodes": 40}, {"max_arcs": 50}])
def test_limits_cut_the_compiled_stubborn_graph_where_python_does(limit):
    net = philosophers.coloured(9)
    comp = state_space(net, reduce="stubborn", backend="compiled", **limit)
    py = state_space(net, reduce="stubborn", backend="python", **limit)
    assert comp.status == "Partial" and comp.stop_reason == py.stop_reason
    assert_same_graph(comp, py)
    assert comp.num_expanded == py.num_expanded


def test_buffers_grow_in_the_middle_of_a_stubborn_run(monkeypatch):
    """GROW (1,106 nodes, rows for 1,024 at first): the node that needs room is undone and redone whole."""
    from analysis.explore.compiled.stubborn import StubbornExplorer

    grown = []
    grow = StubbornExplorer._grow
    monkeypatch.setattr(StubbornExplorer, "_grow", lambda self: (grown.append(1), grow(self)))
    net = philosophers.coloured(24)
    comp = state_space(net, reduce="stubborn", backend="compiled")
    assert grown and comp.num_nodes == 1106
    assert_same_graph(comp, state_space(net, reduce="stubborn", backend="python"))


def test_cli_report_reduce_stubborn_backend_compiled(tmp_path):
    from analysis.cli import main

    out = tmp_path / "r.json"
    code = main(["report", "models.classic.philosophers:coloured", "--param", "n=8", "--reduce", "stubborn",
                 "--backend", "compiled", "--prop", "AG not dead", "--format", "json", "--out", str(out),
                 "--no-progress"])
    assert code == 1  # the philosophers deadlock
    d = json.loads(out.read_text())
    assert d["statistics"]["backend"] == "compiled" and d["statistics"]["nodes"] == 114
    assert d["properties"][0]["holds"] is False
    code = main(["report", "models.classic.philosophers:coloured", "--param", "n=4", "--reduce", "stubborn",
                 "--backend", "compiled", "--prop", 'AG tokens("Eat") <= 2', "--format", "json", "--out",
                 str(out), "--no-progress"])
    assert code == 0
    d = json.loads(out.read_text())
    assert d["statistics"]["backend"] == "compiled" and d["reduction"]["info"]["visible places"]


# ---------------------------------------------------------------------- larger sweeps
def _mcc_instances():
    return sorted(d.name for d in MCC.iterdir() if d.is_dir() and d.name != "BART-COL-002")


@pytest.mark.slow
@pytest.mark.parametrize("instance", _mcc_instances())
def test_compiled_stubborn_sets_on_every_mcc_instance(instance):
    net = pnml.load(MCC / instance / "model.pnml")
    full = state_space(net, max_nodes=100_000)
    if full.status != "Full":
        pytest.skip(f"{instance} has more than 100k states")
    check(net, full=full)  # the Python stubborn-set graph too: Dekker-PT-010 about 10 s, TokenRing-COL-010 150 s


@pytest.mark.slow
@pytest.mark.parametrize("n", [12, 20])
def test_compiled_stubborn_sets_on_larger_philosophers(n):
    net = philosophers.coloured(n)
    comp = state_space(net, reduce="stubborn", backend="compiled")
    assert_same_graph(comp, state_space(net, reduce="stubborn", backend="python"))
    assert len(comp.dead_markings()) == 1


@pytest.mark.slow
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(net_and_formula())
def test_compiled_stubborn_sets_on_many_random_nets(case):
    spec, formula = case
    net = DIFF.build(spec)
    full = state_space(net, backend="python")
    check(net, full=full)
    check_formula(net, formula, full)


def test_fields_widen_in_the_middle_of_a_stubborn_run(monkeypatch):
    """OVERFLOW: counts outgrow their bit fields; the node is redone after the rows are re-laid."""
    from analysis.explore.compiled.layout import Layout

    monkeypatch.setattr(Layout, "filled", lambda self, max_bits=None: self)  # fields as narrow as first needed: they must widen
    top = cpn.Module("Count")
    places = [top.place(f"{x}{i}", cpn.UNIT, init=[()] * 40 if x == "Budget" else []) for i in range(2)
              for x in ("Budget", "Acc")]
    for i in range(2):
        t = top.transition(f"Move{i}")
        top.arc(places[2 * i], t, None)
        top.arc(t, places[2 * i + 1], None)
    net = cpn.Net(top)
    comp, py = (state_space(net, reduce="stubborn", backend=b) for b in ("compiled", "python"))
    assert comp.backend_info["widenings"] > 0
    assert_same_graph(comp, py)
    assert dead_states(comp) == dead_states(state_space(net))
