"""State-space reductions (analysis.reduce): same verdicts as the full graph, and refusals.

Every check compares with the full state space of the same net: the
stubborn-set graph has the same dead markings (as markings), formulas given
to ``Stubborn(properties=...)`` get the full graph's verdicts, the sweep-line
finds the same dead markings and bounds, and counterexamples found on a
reduced graph replay with ``net.fire``.  The random nets are those of the
SNAKES differential test (its ``build`` and strategies).  Larger instances:
``test_reduce_slow.py``.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cpn
from analysis import boundedness, ctl, fairness, home_properties, liveness, standard_report, state_space
from analysis.reduce import ReductionError, ReductionRefused, Stubborn, Sweep, specs
from cpn import pnml
from models.classic import dining_philosophers, distributed_database, limit_protocol, philosophers, \
    resource_allocation, simple_protocol
from models.classic import timed_protocol

HERE = Path(__file__).resolve().parent
MCC = HERE.parent / "data" / "mcc"


def _differential():
    pytest.importorskip("snakes.nets")
    spec = importlib.util.spec_from_file_location("_snakes_differential", HERE.parent / "cpn" /
                                                  "test_snakes_differential.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


DIFF = _differential()
RANDOM = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def dead_states(ss) -> set:
    return {ss.state(n) for n in ss.dead_markings()}


def assert_same_dead(net, **kw):
    full = state_space(net, backend="python")
    red = state_space(net, reduce=Stubborn(**kw))
    assert red.status == "Full"
    assert dead_states(red) == dead_states(full)
    assert red.num_nodes <= full.num_nodes
    return full, red


# ---------------------------------------------------------------------- stubborn sets: dead markings
CLASSIC = {
    "dining": dining_philosophers.net,
    "resource allocation": resource_allocation.net,
    "distributed database n=4": lambda: distributed_database.net(n=4),
    "simple protocol": simple_protocol.net,
    "limit protocol (1, 10)": lambda: limit_protocol.net(limit=1, packets=10),
    "philosophers pt 6": lambda: philosophers.pt(6),
    "philosophers coloured 6": lambda: philosophers.coloured(6),
}


@pytest.mark.parametrize("name", sorted(CLASSIC))
@pytest.mark.parametrize("level", ["auto", "transitions"])
def test_stubborn_sets_keep_the_dead_markings_of_classic_models(name, level):
    assert_same_dead(CLASSIC[name](), level=level)


def test_stubborn_sets_reduce_the_philosophers_and_name_what_they_keep():
    full, red = assert_same_dead(philosophers.coloured(8))
    assert red.num_nodes * 5 < full.num_nodes
    r = red.reduction
    assert r.methods == ("stubborn",) and r.preserves == ("dead markings",)
    assert r.info["stubborn level"] == "bindings"
    assert red.backend == "compiled" and red.backend_note is None  # backend="auto": the compiled kernel
    py = state_space(philosophers.coloured(8), reduce="stubborn", backend="python")
    assert "Python backend" in py.backend_note and py.reduction.info["stubborn level"] == "bindings"


@pytest.mark.parametrize("instance", ["Philosophers-COL-000005", "TokenRing-COL-005", "DatabaseWithMutex-COL-02",
                                      "LamportFastMutEx-COL-2", "CircularTrains-PT-012"])
def test_stubborn_sets_keep_the_dead_markings_of_mcc_instances(instance):
    assert_same_dead(pnml.load(MCC / instance / "model.pnml"))


@RANDOM
@given(st.one_of(DIFF.pt_nets(), DIFF.coloured_nets()), st.sampled_from(["auto", "transitions"]))
def test_stubborn_sets_keep_the_dead_markings_of_random_nets(spec, level):
    assert_same_dead(DIFF.build(spec), level=level)


# ---------------------------------------------------------------------- stubborn sets: formulas
def _formulas(n_places: int):
    place = st.integers(0, n_places - 1).map(lambda i: f'"p{i}"')
    atom = st.one_of(
        st.builds(lambda p, k: f"tokens({p}) <= {k}", place, st.integers(0, 3)),
        st.builds(lambda p: f"marked({p})", place),
        st.just("dead"),
    )
    state = st.one_of(atom, st.builds(lambda a, b: f"({a} and not {b})", atom, atom))
    unary = st.builds(lambda op, a: f"{op} {a}", st.sampled_from(["AG", "EF", "AF", "EG"]), state)
    until = st.builds(lambda q, a, b: f"{q}[ {a} U {b} ]", st.sampled_from(["A", "E"]), state, state)
    return st.one_of(unary, until)


@st.composite
def net_and_formula(draw):
    spec = draw(st.one_of(DIFF.pt_nets(), DIFF.coloured_nets()))
    return spec, draw(_formulas(len(spec[1])))


@RANDOM
@given(net_and_formula())
def test_stubborn_sets_for_a_formula_give_the_full_verdict_on_random_nets(case):
    spec, formula = case
    net = DIFF.build(spec)
    full = ctl.check(state_space(net, backend="python"), formula)
    ss = state_space(net, reduce=Stubborn(properties=[formula]))
    red = ctl.check(ss, formula)
    assert red.holds == full.holds, (formula, ss.reduction.info)
    if red.path:  # a witness or counterexample on the reduced graph is a real occurrence sequence
        states = red.replay()
        assert len(states) == len(red.path) + 1


PHIL_FORMULAS = ['AG tokens("Eat") <= 1', 'EF tokens("Eat") = 3', 'AF tokens("HasLeft") >= 1',
                 'EG tokens("Eat") = 0', 'A[ tokens("Eat") = 0 U tokens("HasLeft") = 6 ]',
                 'E[ tokens("Eat") <= 1 U dead ]']


@pytest.mark.parametrize("formula", PHIL_FORMULAS)
def test_stubborn_sets_for_a_formula_on_the_philosophers(formula):
    net = philosophers.coloured(6)
    full = ctl.check(state_space(net, backend="python"), formula)
    ss = state_space(net, reduce=Stubborn(properties=[formula]))
    assert ctl.check(ss, formula).holds == full.holds
    assert ss.reduction.proviso and ss.reduction.visible is not None


def test_counterexample_on_a_stubborn_graph_replays():
    net = philosophers.coloured(10)
    ss = state_space(net, reduce="stubborn")
    r = ctl.check(ss, "AG not dead")
    assert not r.holds and r.kind == "counterexample"
    states = r.replay()
    assert net.enabled(states[-1]) == []
    path = ss.path_to(ss.dead_markings()[0])
    s = net.initial_state
    for be in path:
        s = net.fire(s, be)
    assert s == ss.state(ss.dead_markings()[0])


# ---------------------------------------------------------------------- refusals
def test_sections_that_stubborn_sets_do_not_keep_are_refused():
    ss = state_space(philosophers.coloured(4), reduce="stubborn")
    for fn, what in ((boundedness, "boundedness"), (home_properties, "home"), (liveness, "dead transitions"),
                     (fairness, "fairness")):
        with pytest.raises(ReductionRefused, match=what) as e:
            fn(ss)
        assert "stubborn sets" in str(e.value) and "dead markings" in str(e.value)
    report = standard_report(ss)
    text = report.text(generated="now")
    assert "reduced by stubborn sets" in text and "Preserves: dead markings" in text
    assert text.count("Not preserved") == 5
    d = json.loads(report.json())
    assert d["reduction"]["methods"] == ["stubborn"]
    assert "refused" in d["boundedness"] and d["liveness"]["dead_markings"] == list(ss.dead_markings())


@pytest.mark.parametrize("formula,why", [
    ('AG EF marked("Eat")', "deadlocks keep only the dead markings"),
    ('EF marked("Eat")', "deadlocks keep only the dead markings"),
    ("AG not dead or EX true", "deadlocks keep only"),
])
def test_formulas_that_deadlock_stubborn_sets_do_not_keep_are_refused(formula, why):
    ss = state_space(philosophers.coloured(4), reduce="stubborn")
    with pytest.raises(ReductionRefused, match=why):
        ctl.check(ss, formula)
    with pytest.raises(ReductionRefused):
        ctl.satisfying(ss, "dead")


@pytest.mark.parametrize("formula,why", [
    ('EX marked("Eat")', "next"),
    ('AG AF marked("Eat")', "one temporal operator"),
    ('EF marked("Think")', "not visible"),
    ('EF enabled("TakeLeft")', "omits arcs"),
])
def test_formulas_outside_ltl_x_over_visible_places_are_refused(formula, why):
    ss = state_space(philosophers.coloured(4), reduce=Stubborn(properties=['AG tokens("Eat") <= 1']))
    with pytest.raises(ReductionRefused, match=why):
        ctl.check(ss, formula)


def test_deadlock_formulas_are_kept_by_every_stubborn_reduction():
    net = philosophers.coloured(5)
    full = state_space(net)
    for red in (state_space(net, reduce="stubborn"), state_space(net, reduce=Stubborn(properties=["EF dead"]))):
        for f in ("AG not dead", "EF (dead and marked(\"HasLeft\"))", "AG (dead -> tokens(\"Fork\") = 0)"):
            assert ctl.check(red, f).holds == ctl.check(full, f).holds


def test_nets_stubborn_sets_cannot_reduce_are_refused_with_the_reason():
    with pytest.raises(ReductionError, match="timed.*sweep"):
        state_space(timed_protocol.net(packets=("a",), success=10), reduce="stubborn")
    top = cpn.Module("P")
    a = top.place("A", cpn.UNIT, init=[()])
    t1 = top.transition("T1", priority=cpn.P_HIGH)
    t2 = top.transition("T2")
    top.arc(a, t1, None)
    top.arc(a, t2, None)
    with pytest.raises(ReductionError, match="2 priority levels"):
        state_space(cpn.Net(top), reduce="stubborn")
    with pytest.raises(ReductionError, match="compiled backend runs reduce='stubborn' or reduce='symmetry' alone"):
        state_space(philosophers.coloured(3), reduce="stubborn+symmetry", backend="compiled")


@pytest.mark.parametrize("bad,why", [("stubbon", "unknown reduction 'stubbon'"), (3, "reduce must be"),
                                     ((), "names no reduction")])
def test_bad_reduce_values_are_explained(bad, why):
    with pytest.raises(ReductionError, match=why):
        specs(bad)


# ---------------------------------------------------------------------- the sweep-line
@pytest.mark.parametrize("packets", [("a",), ("a", "b", "c")])
def test_sweep_line_finds_the_dead_markings_and_bounds_of_the_timed_protocol(packets):
    net = timed_protocol.net(packets=packets, net_delay=(25, 27), success=10)
    full = state_space(net)
    sw = state_space(net, reduce="sweep")
    assert sw.status == "Full" and sw.exact
    assert set(sw.dead_states()) == dead_states(full)
    assert len(sw.dead_states()) == len(full.dead_markings())
    assert boundedness(sw) == boundedness(full)
    assert (sw.num_nodes, sw.num_arcs) == (full.num_nodes, full.num_arcs)
    assert sw.peak_stored < full.num_nodes
    assert sw.reduction.preserves == ("dead markings", "boundedness")


def test_sweep_line_refuses_graph_questions_and_reports_what_it_keeps():
    net = timed_protocol.net(packets=("a", "b"), net_delay=(25, 26), success=10)
    sw = state_space(net, reduce="sweep")
    with pytest.raises(ReductionRefused, match="sweep-line keeps no graph"):
        ctl.check(sw, "AG not dead")
    with pytest.raises(ReductionRefused, match="home"):
        home_properties(sw)
    text = standard_report(sw, ["AG not dead"]).text(generated="now")
    assert "Peak states stored" in text and "not checked" in text
    assert text.count("Dead marking ") == 3


def test_sweep_line_needs_a_measure_for_untimed_nets_and_no_condensation():
    with pytest.raises(ReductionError, match="progress measure"):
        state_space(philosophers.coloured(3), reduce="sweep")
    with pytest.raises(ReductionError, match="condensation"):
        state_space(timed_protocol.net(packets=("a",), success=10), reduce="sweep", condense=True)


def _tokens(state) -> int:
    return sum(m.size for m in state.marking)


@RANDOM
@given(st.one_of(DIFF.pt_nets(), DIFF.coloured_nets()))
def test_sweep_line_with_user_measures_on_random_nets(spec):
    """No random net makes tokens, so minus the number of tokens never decreases (exact counts);
    the tokens on p0 go up and down (regress arcs): dead markings and bounds are still those of the full graph."""
    net = DIFF.build(spec)
    full = state_space(net, backend="python")
    mono = state_space(net, reduce=Sweep(measure=lambda s: -_tokens(s)))
    assert mono.exact and (mono.num_nodes, mono.num_arcs) == (full.num_nodes, full.num_arcs)
    regress = state_space(net, reduce=Sweep(measure=lambda s: s.marking[0].size))
    for sw in (mono, regress):
        assert set(sw.dead_states()) == dead_states(full)
        assert boundedness(sw) == boundedness(full)
    both = state_space(net, reduce=(Stubborn(), Sweep(measure=lambda s: -_tokens(s))))
    assert set(both.dead_states()) == dead_states(full)


# ---------------------------------------------------------------------- the command line
def test_cli_report_reduce(tmp_path, capsys):
    from analysis.cli import main

    out = tmp_path / "r.json"
    code = main(["report", "models.classic.philosophers:coloured", "--param", "n=8", "--reduce", "stubborn",
                 "--prop", "AG not dead", "--format", "json", "--out", str(out), "--no-progress"])
    assert code == 1  # the philosophers deadlock
    d = json.loads(out.read_text())
    assert d["reduction"]["methods"] == ["stubborn"] and d["statistics"]["nodes"] < 1154
    assert d["properties"][0]["holds"] is False
    code = main(["report", "models.classic.philosophers:coloured", "--param", "n=4", "--reduce", "stubborn",
                 "--prop", 'AG tokens("Eat") <= 2', "--no-progress"])
    assert code == 0
    assert "visible places: Philosophers'Eat 1" in capsys.readouterr().out
    code = main(["report", "models.classic.timed_protocol:net", "--param", "packets=('a',)", "--param", "net_delay=(25, 26)", "--param",
                 "success=10", "--reduce", "sweep", "--no-progress"])
    assert code == 0
    assert "Peak states stored" in capsys.readouterr().out


def test_sweep_line_store_rebuilds_keep_the_results(monkeypatch):
    from analysis.reduce import sweep

    net = timed_protocol.net(packets=("a", "b"), net_delay=(25, 26), success=10)
    plain = state_space(net, reduce="sweep")
    monkeypatch.setattr(sweep, "_REBUILD_SLACK", 0)
    monkeypatch.setattr(sweep, "_REBUILD_FACTOR", 0)  # rebuild after every layer
    again = state_space(net, reduce="sweep")
    assert again.rebuilds > 10
    assert (again.num_nodes, again.num_arcs, again.peak_stored) == (plain.num_nodes, plain.num_arcs, plain.peak_stored)
    assert again.dead_states() == plain.dead_states() and boundedness(again) == boundedness(plain)


def test_deadlock_properties_need_no_cycle_proviso():
    net = philosophers.coloured(8)
    red = state_space(net, reduce=Stubborn(properties=["AG not dead", "EF dead"]))
    assert red.reduction.proviso is False and red.reduction.visible is None
    assert red.num_nodes == state_space(net, reduce="stubborn").num_nodes
    assert not ctl.check(red, "AG not dead").holds
    eat = state_space(net, reduce=Stubborn(properties=["AG not dead", 'AG tokens("Eat") <= 4']))
    assert eat.reduction.proviso is True


def test_dead_under_a_temporal_operator_needs_every_place_visible():
    # the graph keeps the places of AG tokens("Eat") <= 3 only; dead depends on every place
    net = philosophers.coloured(4)
    q = state_space(net, reduce=Stubborn(properties=['AG tokens("Eat") <= 3']))
    assert len(q.reduction.info["visible places"]) < len(net.places)
    formula = 'A[ not marked("Eat") U dead ]'
    with pytest.raises(ReductionRefused, match="dead under a temporal operator"):
        ctl.check(q, formula)
    # given to the reduction, it makes every place visible, and the verdict is the full graph's
    both = state_space(net, reduce=Stubborn(properties=[formula]))
    assert len(both.reduction.info["visible places"]) == len(net.places)
    assert ctl.check(both, formula).holds == ctl.check(state_space(net), formula).holds
