"""Symmetry reduction (analysis.reduce.symmetry): the quotient against the full state space.

Every check compares with the full state space of the same net: the orbit
sizes sum to the full node count (and, weighted by out-degree, to the full
arc count), the dead markings' orbits to the full dead markings, the
boundedness section and CTL verdicts over symmetric atoms are the full
graph's, and paths of the quotient are lifted to real occurrence sequences.
The MCC instances up to 100k states: ``test_reduce_slow.py``.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cpn
from analysis import boundedness, ctl, fairness, home_properties, liveness, standard_report, state_space
from analysis.logic.queries import shortest_path
from analysis.reduce import ReductionError, ReductionRefused, Stubborn, Sweep, Symmetry
from cpn import colours, pnml
from models.classic import philosophers

HERE = Path(__file__).resolve().parent
MCC = HERE.parent / "data" / "mcc"


def assert_same_as_full(net, reduce="symmetry", backend="auto"):
    full = state_space(net, backend="python")
    q = state_space(net, reduce=reduce, backend=backend)
    info = q.reduction.info
    assert q.status == "Full"
    assert info["full nodes"] == full.num_nodes
    assert info["full arcs"] == full.num_arcs
    assert info["full dead markings"] == len(full.dead_markings())
    assert q.num_nodes <= full.num_nodes
    bf, bq = boundedness(full), boundedness(q)
    assert bq == bf
    lf, lq = liveness(full), liveness(q)
    assert (lq.dead_transitions, lq.live_transitions) == (lf.dead_transitions, lf.live_transitions)
    dead_full = {full.state(n) for n in full.dead_markings()}
    for n in q.dead_markings():  # representatives are real (reachable) dead markings
        assert q.state(n) in dead_full
    return full, q


# ---------------------------------------------------------------------- quotients
# the quotient on the compiled kernel (the default where it applies) and on the Python backend
BACKENDS = ["compiled", "python"]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("n", [3, 6])
def test_rotations_of_the_coloured_philosophers(n, backend):
    full, q = assert_same_as_full(philosophers.coloured(n), backend=backend)
    assert q.backend == backend
    assert q.reduction.info["symmetry group"] == f"PH: {n} rotations"
    assert q.num_nodes * (n - 1) < full.num_nodes


@pytest.mark.parametrize("instance", ["Philosophers-COL-000005", "SharedMemory-COL-000005", "DatabaseWithMutex-COL-02"])
def test_mcc_symmetric_sorts(instance):
    net = pnml.load(MCC / instance / "model.pnml")
    full, q = assert_same_as_full(net, backend="compiled")
    assert q.num_nodes < full.num_nodes
    _, p = assert_same_as_full(net, backend="python")
    # the same quotient up to the choice of representatives
    assert (p.num_nodes, p.num_arcs, len(p.dead_markings())) == (q.num_nodes, q.num_arcs, len(q.dead_markings()))
    assert {p.symmetry.canonical_state(p.state(n)) for n in p.nodes()} == \
        {q.symmetry.canonical_state(q.state(n)) for n in q.nodes()}


def test_a_widening_keeps_one_representative_per_orbit():
    """PGCD-COL-D02N005's counts outgrow their fields three times and a field moves to
    a second word, which changes the order of packed rows: the stored
    representatives are made least again in the new layout (before, an orbit met
    again got a second node: 5,576 nodes where the quotient has 2,832)."""
    net = pnml.load(MCC / "PGCD-COL-D02N005" / "model.pnml")
    full, q = assert_same_as_full(net, backend="compiled")
    assert q.backend_info["widenings"] >= 1 and q.backend_info["words per state"] == 2
    _, p = assert_same_as_full(net, backend="python")
    assert (p.num_nodes, p.num_arcs, len(p.dead_markings())) == (q.num_nodes, q.num_arcs, len(q.dead_markings()))


def test_shared_memory_has_the_full_symmetric_group():
    q = state_space(pnml.load(MCC / "SharedMemory-COL-000005" / "model.pnml"), reduce="symmetry")
    assert q.reduction.info["symmetry group"] == "P: all 120 permutations"
    assert q.num_nodes == 51 and q.reduction.info["full nodes"] == 1863


def _clients(k: int, symmetric: bool = True, favour: bool = False) -> cpn.Net:
    """k clients competing for one lock; with *favour*, client 1 may also skip the queue."""
    C = colours.enum("C", *[f"c{i}" for i in range(k)], symmetric=symmetric)
    x = cpn.var("x", C)
    top = cpn.Module("Clients")
    idle = top.place("Idle", C, init=C.all())
    wait = top.place("Wait", C)
    crit = top.place("Crit", C)
    lock = top.place("Lock", colours.UNIT, init=[()])
    ask, enter, leave = top.transition("Ask"), top.transition("Enter"), top.transition("Leave")
    top.arc(idle, ask, x); top.arc(ask, wait, x)
    top.arc(wait, enter, x); top.arc(lock, enter, cpn.Const(())); top.arc(enter, crit, x)
    top.arc(crit, leave, x); top.arc(leave, idle, x); top.arc(leave, lock, cpn.Const(()))
    if favour:
        vip = top.transition("Vip")
        top.arc(idle, vip, cpn.Const("c0")); top.arc(vip, crit, cpn.Const("c0")); top.arc(lock, vip, cpn.Const(()))
    return cpn.Net(top)


def test_declared_symmetric_enum():
    full, q = assert_same_as_full(_clients(4))
    assert q.reduction.info["symmetry group"] == "C: all 24 permutations"
    assert q.num_nodes < 20 < full.num_nodes


def test_a_declared_symmetry_the_net_breaks_is_an_error_naming_the_binding_element():
    with pytest.raises(ReductionError, match="declared symmetric.*Vip"):
        state_space(_clients(3, favour=True), reduce="symmetry")
    # undeclared candidates that fail are left out, and with none left the reduction is refused
    with pytest.raises(ReductionError, match="found no symmetry.*C:"):
        state_space(_clients(3, symmetric=False, favour=True), reduce="symmetry")
    with pytest.raises(ReductionError, match="no finite enumeration or index colour set named 'X'"):
        state_space(_clients(3), reduce=Symmetry(colour_sets=["X"]))


# ---------------------------------------------------------------------- random symmetric nets
@st.composite
def symmetric_nets(draw):
    k = draw(st.integers(2, 3))
    n_places = draw(st.integers(2, 3))
    init = [draw(st.sampled_from(["all", "none", "all2"])) for _ in range(n_places)]
    transitions = []
    for _ in range(draw(st.integers(1, 3))):
        ins = [(draw(st.integers(0, n_places - 1)), draw(st.sampled_from(["x", "y"])))
               for _ in range(draw(st.integers(1, 2)))]
        bound = sorted({v for _, v in ins})
        guard = draw(st.sampled_from([None, "x != y", "x == y"])) if bound == ["x", "y"] else None
        outs = [(draw(st.integers(0, n_places - 1)), draw(st.sampled_from(bound + ["succ"] + (["c1"] if draw(
            st.integers(0, 9)) == 0 else []))))
            for _ in range(draw(st.integers(0, 2)))]
        transitions.append((ins, outs, guard))
    return k, init, transitions


def build_symmetric(spec) -> cpn.Net:
    k, init, transitions = spec
    C = colours.index("C", 1, k)
    x, y = cpn.var("x", C), cpn.var("y", C)
    vs = {"x": x, "y": y}
    top = cpn.Module("S")
    inits = {"all": list(C.all()), "none": [], "all2": list(C.all()) * 2}
    places = [top.place(f"p{i}", C, init=inits[w]) for i, w in enumerate(init)]
    for j, (ins, outs, guard) in enumerate(transitions):
        bound = sorted({v for _, v in ins})
        g = eval(f"lambda {', '.join(bound)}: {guard}") if guard else None
        t = top.transition(f"t{j}", guard=g)
        for p, v in ins:
            top.arc(places[p], t, vs[v])
        for p, o in outs:
            if o == "succ":
                top.arc(t, places[p], eval(f"lambda {bound[0]}: C.succ({bound[0]})", {"C": C}))
            elif o == "c1":
                top.arc(t, places[p], cpn.Const(C(1)))
            else:
                top.arc(t, places[p], vs[o])
    return cpn.Net(top)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(symmetric_nets())
def test_random_symmetric_nets(spec):
    net = build_symmetric(spec)
    full = state_space(net, max_nodes=3000, backend="python")
    if full.status != "Full":
        return
    for backend in BACKENDS:
        try:
            assert_same_as_full(net, backend=backend)
        except ReductionError as e:
            assert "no symmetry" in str(e)


# ---------------------------------------------------------------------- what it keeps, and paths
PHIL_FORMULAS = ["EF dead", "AG not dead", 'AG EF marked("Eat")', 'EF tokens("Eat") >= 2',
                 'AG (tokens("Fork") + tokens("Eat") <= 6)', 'EX EX marked("Eat")', 'EG not marked("Eat")',
                 'AF dead', 'AG (enabled("TakeLeft") or dead)']


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("formula", PHIL_FORMULAS)
def test_ctl_verdicts_and_real_paths_on_the_quotient(formula, backend):
    net = philosophers.coloured(5)
    full, q = state_space(net), state_space(net, reduce="symmetry", backend=backend)
    a, b = ctl.check(q, formula), ctl.check(full, formula)
    assert a.holds == b.holds
    if a.path:  # a real occurrence sequence: net.fire accepts every step
        states = a.replay()
        assert len(states) == len(a.path) + 1
        if a.loop is not None:
            assert states[a.loop] == states[-1]


@pytest.mark.parametrize("backend", BACKENDS)
def test_shortest_path_to_a_representative_is_a_real_occurrence_sequence(backend):
    net = philosophers.coloured(5)
    q = state_space(net, reduce="symmetry", backend=backend)
    n = q.dead_markings()[0]
    s = net.initial_state
    for be in shortest_path(q, n):
        s = net.fire(s, be)
    assert not net.successors(s)
    # in the orbit of the representative (the compiled kernel's is its least packed row)
    assert q.symmetry.canonical_state(s) == q.symmetry.canonical_state(q.state(n))


def test_what_symmetry_does_not_keep_is_refused():
    q = state_space(philosophers.coloured(4), reduce="symmetry")
    with pytest.raises(ReductionRefused, match="home"):
        home_properties(q)
    with pytest.raises(ReductionRefused, match="fairness"):
        fairness(q)
    with pytest.raises(ReductionRefused, match="permutes"):
        ctl.check(q, 'EF count("Eat", 1) > 0')
    with pytest.raises(ReductionRefused, match="orbit"):
        ctl.check(q, "AG EF initial")
    text = standard_report(q).text()
    assert "Full State Space (orbit sizes summed)" in text and "representatives of orbits" in text
    assert "Not preserved by symmetry" in text


def test_combinations():
    net = pnml.load(MCC / "Philosophers-COL-000005" / "model.pnml")
    full = state_space(net)
    q = state_space(net, reduce="stubborn+symmetry")
    assert q.reduction.preserves == ("dead markings",)
    assert "full nodes" not in q.reduction.info  # orbits of a stubborn-set graph: no full counts
    assert q.reduction.info["full dead markings"] == len(full.dead_markings())
    with pytest.raises(ReductionRefused):
        boundedness(q)
    with pytest.raises(ReductionError, match="cycle proviso"):
        state_space(philosophers.coloured(4), reduce=(Stubborn(properties=['AG tokens("Eat") <= 3']), "symmetry"))
    # deadlock formulas need no proviso: plain stubborn sets, which combine with symmetry
    both = state_space(net, reduce=(Stubborn(properties=["AG not dead"]), "symmetry"))
    assert both.reduction.proviso is False and not ctl.check(both, "AG not dead").holds
    with pytest.raises(ReductionError, match="sweep-line cannot be combined with symmetry"):
        state_space(net, reduce=("symmetry", Sweep(measure=lambda s: 0)))
    with pytest.raises(ReductionError, match="compiled"):
        state_space(net, reduce="sweep", backend="compiled")
    assert state_space(philosophers.coloured(3), reduce="symmetry").backend == "compiled"
    py = state_space(philosophers.coloured(3), reduce="symmetry", backend="python")
    assert py.backend == "python" and "as asked" in py.backend_note


def test_timed_and_unfoldable_nets_are_refused():
    from models.classic import timed_protocol

    with pytest.raises(ReductionError, match="timed"):
        state_space(timed_protocol.net(packets=("a",)), reduce="symmetry")


def test_cli_report_reduce_symmetry(tmp_path):
    from analysis.cli import main

    out = tmp_path / "r.json"
    code = main(["report", "models.classic.philosophers:coloured", "--param", "n=5", "--reduce", "symmetry",
                 "--prop", "AG not dead", "--format", "json", "--out", str(out), "--no-progress"])
    assert code == 1
    d = json.loads(out.read_text())
    assert d["reduction"]["methods"] == ["symmetry"]
    assert d["reduction"]["info"]["full nodes"] == state_space(philosophers.coloured(5)).num_nodes


def test_groups_too_large_to_enumerate_stay_on_the_python_backend():
    from analysis.reduce.symmetry_compiled import MAX_ORDER

    c = colours.index("C", 1, 8, symmetric=True)
    x = cpn.var("x", c)
    top = cpn.Module("Swap")
    a = top.place("A", c, init=c.all())
    b = top.place("B", c)
    t = top.transition("T")
    top.arc(a, t, x)
    top.arc(t, b, x)
    net = cpn.Net(top)
    q = state_space(net, reduce="symmetry")
    assert q.reduction.info["group order"] == 40320 > MAX_ORDER
    assert q.backend == "python" and "40320 elements" in q.backend_note
    assert (q.num_nodes, q.reduction.info["full nodes"]) == (9, 2 ** 8)
    with pytest.raises(ReductionError, match="more than the 5040"):
        state_space(net, reduce="symmetry", backend="compiled")


def test_a_partial_compiled_quotient_says_so():
    q = state_space(philosophers.coloured(6), reduce="symmetry", max_nodes=20)
    assert q.backend == "compiled" and q.status == "Partial" and q.num_nodes == 20
    assert "Partial quotient" in q.reduction.info["note"]
    assert q.reduction.info["full nodes"] > 20  # the orbits of the representatives found
