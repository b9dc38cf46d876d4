"""CTL model checking (analysis.logic.ctl) and its text grammar (analysis.logic.formulas)."""

from __future__ import annotations

from types import SimpleNamespace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cpn
from analysis.logic.ctl import (
    AF,
    AG,
    AU,
    AX,
    EF,
    EG,
    EU,
    EX,
    FALSE,
    IMPLIES,
    NOT,
    TRUE,
    CTLError,
    CTLNameError,
    CTLSyntaxError,
    ModelChecker,
    arc_pred,
    check,
    count,
    dead,
    enabled,
    initial,
    marked,
    occurs,
    parse,
    pred,
    satisfying,
    tokens,
)
from analysis.logic.formulas import Named
from analysis.explore import state_space


# --------------------------------------------------------------------------- nets
def linear_ss():
    """A -> T -> B: two nodes, node 2 dead."""
    top = cpn.Module("Lin")
    a = top.place("A", cpn.UNIT, init=[()])
    b = top.place("B", cpn.UNIT)
    t = top.transition("T")
    top.arc(a, t, None)
    top.arc(t, b, None)
    return state_space(cpn.Net(top))


def loop_exit_ss():
    """A <-> B (T1, T2), and B -> C (T3): nodes 1 (A), 2 (B), 3 (C, dead)."""
    top = cpn.Module("Loop")
    a = top.place("A", cpn.UNIT, init=[()])
    b = top.place("B", cpn.UNIT)
    c = top.place("C", cpn.UNIT)
    t1, t2, t3 = top.transition("T1"), top.transition("T2"), top.transition("T3")
    top.arc(a, t1, None); top.arc(t1, b, None)
    top.arc(b, t2, None); top.arc(t2, a, None)
    top.arc(b, t3, None); top.arc(t3, c, None)
    return state_space(cpn.Net(top))


def philosophers_ss(n=3):
    PH = cpn.colours.index("PH", 1, n)
    p = cpn.var("p", PH)
    top = cpn.Module("Phil")
    think = top.place("Think", PH, init=PH.all())
    eat = top.place("Eat", PH)
    sticks = top.place("Sticks", PH, init=PH.all())
    take, put = top.transition("Take"), top.transition("Put")
    top.arc(think, take, p); top.arc(take, eat, p)
    top.arc(sticks, take, lambda p: cpn.ms(p, PH.succ(p)))
    top.arc(eat, put, p); top.arc(put, think, p)
    top.arc(put, sticks, lambda p: cpn.ms(p, PH.succ(p)))
    return state_space(cpn.Net(top))


def counter_ss(limit=3):
    """A counter 0..limit on place P (Inc while below the limit), then Done puts a token on Q."""
    N = cpn.colours.integer("N", 0, 10)
    n = cpn.var("n", N)
    top = cpn.Module("Count")
    p = top.place("P", N, init=[0])
    q = top.place("Q", cpn.UNIT)
    inc = top.transition("Inc", guard=lambda n: n < limit)
    done = top.transition("Done", guard=lambda n: n == limit)
    top.arc(p, inc, n); top.arc(inc, p, lambda n: n + 1)
    top.arc(p, done, n); top.arc(done, q, None)
    return state_space(cpn.Net(top))


def replay_ok(ss, r):
    """The result's path replays with net.fire and visits its nodes."""
    states = r.replay()
    assert [ss.node_of(s) for s in states] == r.nodes
    s = ss.state(r.node)
    for be in r.path:
        s = ss.net.fire(s, be)
    assert ss.node_of(s) == r.nodes[-1]


# --------------------------------------------------------------------------- dead markings
def test_dead_marking_next_operators():
    ss = linear_ss()
    assert satisfying(ss, dead) == [2]
    # EX is false and AX vacuously true in a dead marking (ASK-CTL)
    assert not check(ss, EX(TRUE), node=2)
    assert check(ss, AX(FALSE), node=2)
    assert check(ss, "AX false", node=2).holds
    assert check(ss, EX(TRUE)).holds and not check(ss, AX(FALSE)).holds


def test_dead_marking_ends_maximal_paths():
    ss = linear_ss()
    # AF p at a dead marking holds only if p holds there; EG p holds if p holds there
    assert not check(ss, AF(marked("A")), node=2)
    assert check(ss, AF(marked("B"))).holds
    assert check(ss, EG(marked("B")), node=2)
    r = check(ss, EG(TRUE))
    assert r.holds and r.kind == "witness" and r.loop is None and r.nodes == [1, 2]
    assert not check(ss, EG(marked("A")))
    assert check(ss, "A[ marked(\"A\") U marked(\"B\") ]").holds
    assert not check(ss, AU(marked("A"), FALSE)).holds   # the path ends in node 2 without reaching false
    r = check(ss, "AG not dead")
    assert not r and r.kind == "counterexample" and r.nodes == [1, 2]
    replay_ok(ss, r)


def test_af_counterexample_is_a_lasso():
    ss = loop_exit_ss()
    assert ss.num_nodes == 3
    r = check(ss, 'AF marked("C")')
    assert not r.holds and r.kind == "counterexample"
    assert r.loop is not None and r.nodes[-1] == r.nodes[r.loop]
    assert all(not ss.state(n).marking[ss.net.place_index("C")] for n in r.nodes)
    assert [be.transition.label for be in r.cycle] in (["Loop'T1", "Loop'T2"], ["Loop'T2", "Loop'T1"])
    replay_ok(ss, r)
    assert "cycle starts" in r.describe()


def test_eg_witness_lasso_and_dead_end():
    ss = loop_exit_ss()
    r = check(ss, 'EG not marked("C")')
    assert r.holds and r.loop is not None
    replay_ok(ss, r)
    r = check(ss, "EG true")  # the first choice found closes the A/B cycle or ends in C
    assert r.holds
    replay_ok(ss, r)
    assert not check(ss, 'EG marked("A")')


def test_eu_witness_and_au():
    ss = loop_exit_ss()
    r = check(ss, 'E[ marked("A") or marked("B") U marked("C") ]')
    assert r.holds and r.kind == "witness" and len(r.path) == 2
    assert [be.transition.label for be in r.path] == ["Loop'T1", "Loop'T3"]
    replay_ok(ss, r)
    assert not check(ss, 'A[ marked("A") or marked("B") U marked("C") ]')
    r = check(ss, AU(TRUE, marked("C")))
    assert not r and r.loop is not None  # counterexample: the A/B cycle
    # the other shape of AU counterexample: a node violating both sides first
    r = check(ss, AU(marked("A"), marked("C")))
    assert not r and r.kind == "counterexample" and r.loop is None and r.nodes == [1, 2]
    assert check(ss, EU(marked("A"), marked("B")))
    assert not check(ss, EU(marked("A"), marked("C")))


def test_nested_counterexample_composes():
    ss = loop_exit_ss()
    # AG(B -> AF C) fails: reach node 2 (B marked), then a lasso avoiding C
    r = check(ss, AG(IMPLIES(marked("B"), AF(marked("C")))))
    assert not r
    assert r.nodes[:2] == [1, 2] and r.loop is not None
    replay_ok(ss, r)


def test_philosophers_liveness():
    ss = philosophers_ss()
    assert check(ss, "AG not dead")
    assert check(ss, "AG EF initial")           # the initial marking is a home marking
    assert check(ss, 'AG tokens("Eat") <= 1')
    r = check(ss, 'EF tokens("Phil\'Eat 1") = 1')
    assert r and len(r.path) == 1
    assert check(ss, 'EF count("Eat", 2) = 1')
    assert not check(ss, 'EF count("Eat", 2) > 1')
    assert check(ss, 'AG (marked("Eat") -> EX[occurs("Put")] true)')
    assert check(ss, 'AG (not marked("Eat") -> AX[occurs("Put")] false)')
    assert check(ss, 'EF occurs("Put", p=2)')
    assert not check(ss, 'occurs("Put")') and check(ss, 'EX occurs("Put")')
    assert check(ss, AG(enabled("Take") | enabled("Put")))
    r = check(ss, EF(EX(TRUE, via=occurs("Take", p=3))))
    assert r and r.path[-1].transition.label == "Phil'Take" and r.path[-1]["p"] == 3
    replay_ok(ss, r)


def test_counter_tokens_and_arithmetic():
    ss = counter_ss(3)
    assert ss.num_nodes == 5  # P=0..3 then Q marked
    assert check(ss, "AF marked(\"Q\")")
    assert check(ss, 'AG (tokens("P") + tokens("Q") = 1)')
    assert check(ss, 'AG (count("P", 3) = 1 -> AX marked("Q"))')
    assert check(ss, 'AG (count("P", 1) - 1 <= 0)')
    assert check(ss, AG(tokens("P") <= 1))
    assert check(ss, EF(count("P", 2) == 1))
    assert check(ss, "AF dead")
    r = check(ss, 'EF (count("P", 3) >= 1 and EX marked("Q"))')
    assert r and r.nodes[-1] == 5  # the witness goes on through EX to the Q-node
    replay_ok(ss, r)


def test_python_predicates_and_operators():
    ss = loop_exit_ss()
    c = ss.net.place_index("C")
    in_c = pred(lambda state: bool(state.marking[c]), name="inC")
    assert check(ss, EF(in_c)) and not check(ss, AF(in_c))
    assert check(ss, EF(lambda ss_, n: n == 3))                       # plain callable of (ss, node)
    assert check(ss, ~AG(~in_c)) and check(ss, NOT(AG(NOT(in_c))))
    assert check(ss, (marked("A") & ~marked("B")) | FALSE)
    assert check(ss, "EF inC", predicates={"inC": in_c})
    assert check(ss, "AG (inC -> dead)", predicates={"inC": 'marked("C")'})
    t3 = arc_pred(lambda be: be.transition.label == "Loop'T3", name="t3")
    assert check(ss, EF(EX(TRUE, via=t3)))
    assert check(ss, EF(t3))                                           # an arc formula as a state formula
    assert check(ss, AG(AX(~marked("A"), via=~occurs("T2"))))
    assert check(ss, EX(TRUE, via=arc_pred(lambda s, a: a == 1)))
    assert satisfying(ss, initial) == [1]


def test_result_api():
    ss = loop_exit_ss()
    r = check(ss, 'EF marked("C")')
    assert bool(r) and r.node == 1 and not r.partial
    assert r.satisfying_nodes == [1, 2, 3] and r.holds_at(3)
    assert r.prefix == r.path and r.cycle == []
    assert "Witness" in str(r) and "Loop'T3 1" in str(r)
    r = check(ss, 'AG marked("A")', node=2)
    assert not r and r.nodes == [2]  # node 2 itself violates it: empty path
    mc = ModelChecker(ss)
    assert mc.check("EF dead").holds and mc.check("AG EF dead").holds


def test_partial_state_space_is_flagged():
    top = cpn.Module("Inf")
    N = cpn.colours.INT
    n = cpn.var("n", N)
    p = top.place("P", N, init=[0])
    t = top.transition("Inc")
    top.arc(p, t, n); top.arc(t, p, lambda n: n + 1)
    ss = state_space(cpn.Net(top), max_nodes=4)
    assert ss.status == "Partial"
    r = check(ss, "AG not dead")
    assert r.partial and r.holds   # the unexpanded frontier node is not known to be dead
    assert "Partial" in r.describe()


def test_name_errors_list_near_matches():
    ss = philosophers_ss()
    with pytest.raises(CTLNameError) as e:
        check(ss, 'EF marked("Eats")')
    assert "no place 'Eats'" in str(e.value) and "Phil'Eat 1" in str(e.value)
    with pytest.raises(CTLNameError) as e:
        check(ss, 'EF enabled("Tak")')
    assert "no transition 'Tak'" in str(e.value) and "Phil'Take 1" in str(e.value)
    with pytest.raises(CTLNameError, match="has no variable 'q'"):
        check(ss, 'EF occurs("Take", q=1)')
    with pytest.raises(CTLNameError, match="unknown predicate 'saf'.*did you mean safe"):
        check(ss, "AG saf", predicates={"safe": TRUE})
    with pytest.raises(KeyError):  # also a KeyError
        check(ss, 'EF marked("Nope")')
    with pytest.raises(CTLError, match="node predicate boom failed in node 1"):
        check(ss, EF(pred(lambda s: 1 / 0, name="boom")))
    with pytest.raises(CTLError, match="no node 99"):
        check(ss, TRUE, node=99)


# --------------------------------------------------------------------------- parser
@pytest.mark.parametrize("text, expected", [
    ("AG not dead", AG(NOT(dead))),
    ("EF true", EF(TRUE)),
    ("AF false", AF(FALSE)),
    ("EG initial", EG(initial)),
    ('EF tokens("Philosophers\'Eat 1") = 2', EF(tokens("Philosophers'Eat 1") == 2)),
    ('AG (tokens("P") <= 3)', AG(tokens("P") <= 3)),
    ('A[ true U marked("Done") ]', AU(TRUE, marked("Done"))),
    ("E[ p U q ]", EU(Named("p"), Named("q"))),
    ('AF enabled("Top\'Ack 1")', AF(enabled("Top'Ack 1"))),
    ('AG (marked("Req") -> AF marked("Ack"))', AG(IMPLIES(marked("Req"), AF(marked("Ack"))))),
    ("EX true", EX(TRUE)),
    ("AX dead", AX(dead)),
    ('EX[occurs("T")] true', EX(TRUE, via=occurs("T"))),
    ('AX[occurs("T", p=1) or not occurs("U")] dead', AX(dead, via=occurs("T", p=1) | ~occurs("U"))),
    ('EF occurs("T")', EF(EX(TRUE, via=occurs("T")))),
    ('count("P", (1, "a")) != 0', count("P", (1, "a")) != 0),
    ('count("P", \'x\') > -1', count("P", "x") > -1),
    ('tokens("A") + 1 < tokens("B") - 2', (tokens("A") + 1) < (tokens("B") - 2)),
    ('2 >= tokens("A")', None),
    ("p and q or r", (Named("p") & Named("q")) | Named("r")),
    ("p or q and r", Named("p") | (Named("q") & Named("r"))),
    ("p -> q -> r", IMPLIES(Named("p"), IMPLIES(Named("q"), Named("r")))),
    ("p & q | !r", (Named("p") & Named("q")) | ~Named("r")),
    ("p && q || ~r => s", IMPLIES((Named("p") & Named("q")) | ~Named("r"), Named("s"))),
    ("INV POS EV ALONG p", AG(EF(AF(EG(Named("p")))))),
    ("AG p -> q", IMPLIES(AG(Named("p")), Named("q"))),
    ("not not p", NOT(NOT(Named("p")))),
    ("((p))", Named("p")),
])
def test_parser_constructs(text, expected):
    f = parse(text)
    if expected is None:
        assert f.text() == '2 >= tokens("A")'
    else:
        assert f == expected
    assert parse(f.text()) == f  # the printed text parses back


@pytest.mark.parametrize("text, column, fragment", [
    ("", 1, "empty formula"),
    ("AG", 3, "expected a formula after 'AG'"),
    ("AG (not dead", 13, "expected ')' to close '(' at column 4"),
    ("EF tokens(\"P\") ? 2", 16, "unexpected character '?'"),
    ('EF tokens("P") 2', 16, "expected a comparison"),
    ("A[ p q ]", 6, "expected 'U'"),
    ("A p U q", 3, "expected '[' after 'A'"),
    ("E[ p U q", 9, "expected ']' to close '[' at column 2"),
    ("p q", 3, "unexpected 'q' after a complete formula"),
    ("marked(P)", 8, "expected a quoted name"),
    ('marked("")', 8, "needs a non-empty name"),
    ('marked("P"', 11, "expected ')' to close marked("),
    ('count("P")', 10, "count() needs a place and a value"),
    ('count("P", ) = 1', 12, "expected a value"),
    ('count("P", foo) = 1', 12, "is not a Python literal"),
    ('EX[dead] p', 4, "expected an arc formula"),
    ('EX[occurs("T") p', 16, "expected ']'"),
    ("p and", 6, "expected a formula"),
    ("U", 1, "'U' cannot start a formula"),
    ("tokens", 7, "expected '(' after 'tokens'"),
    ('occurs("T", 1)', 13, "expected name=value"),
    ("1.5 < 2", 1, "expected an integer"),
    ("- p", 3, "expected an integer after '-'"),
])
def test_parser_errors_have_columns(text, column, fragment):
    with pytest.raises(CTLSyntaxError) as e:
        parse(text)
    assert e.value.column == column, str(e.value)
    assert fragment in str(e.value)
    assert str(e.value).splitlines()[-1] == "  " + " " * (column - 1) + "^"
    assert isinstance(e.value, ValueError)


def test_parser_rejects_non_text():
    with pytest.raises(CTLError, match="needs a formula text"):
        parse(3)  # type: ignore[arg-type]


# --------------------------------------------------------------------------- against a reference
class _BE(tuple):
    pass


def fake_ss(n, edges):
    """A stand-in with the documented StateSpace API over an arbitrary graph."""
    edges = sorted(edges)
    class _Tr:
        index, variables, name, label = 0, (), "X 1", "M'X"

    tr = _Tr()
    elements = [_BE((tr, (k,))) for k in range(len(edges))]
    for e in elements:
        e.transition = tr  # type: ignore[attr-defined]
    ss = SimpleNamespace(
        net=None, num_nodes=n, num_arcs=len(edges), status="Full",
        arc=lambda a: (edges[a - 1][0], edges[a - 1][1], elements[a - 1]),
        state=lambda k: k, out_degree=lambda k: sum(1 for s, _ in edges if s == k),
    )
    return ss


def ref_sat(n, edges, f):
    """Textbook fixpoints with maximal-path semantics."""
    succ = {v: [d for s, d in edges if s == v] for v in range(1, n + 1)}
    nodes = set(range(1, n + 1))
    deadset = {v for v in nodes if not succ[v]}

    def ev(f):
        k = type(f).__name__
        if k == "Predicate":
            return {v for v in nodes if f.fn(None, v)}
        if k == "Const":
            return set(nodes) if f.value else set()
        if k == "Dead":
            return set(deadset)
        if k == "Not":
            return nodes - ev(f.sub)
        if k == "And":
            return ev(f.left) & ev(f.right)
        if k == "Or":
            return ev(f.left) | ev(f.right)
        if k == "EX":
            s = ev(f.sub)
            return {v for v in nodes if any(w in s for w in succ[v])}
        if k == "AX":
            s = ev(f.sub)
            return {v for v in nodes if all(w in s for w in succ[v])}
        if k in ("EU", "EF", "AU", "AF"):
            a, b = (nodes, ev(f.sub)) if k in ("EF", "AF") else (ev(f.left), ev(f.right))
            z: set = set()
            while True:
                if k in ("EU", "EF"):
                    new = b | {v for v in a if any(w in z for w in succ[v])}
                else:
                    new = b | {v for v in a - deadset if all(w in z for w in succ[v])}
                if new == z:
                    return z
                z = new
        if k in ("EG", "AG"):
            a = ev(f.sub)
            z = set(nodes)
            while True:
                if k == "EG":
                    new = {v for v in a if v in deadset or any(w in z for w in succ[v])}
                else:
                    new = {v for v in a if all(w in z for w in succ[v])}
                if new == z:
                    return z
                z = new
        raise AssertionError(k)

    return ev(f)


def _formulas(atoms):
    base = st.sampled_from(atoms + [TRUE, dead])
    return st.recursive(base, lambda sub: st.one_of(
        sub.map(NOT), sub.map(EX), sub.map(AX), sub.map(EF), sub.map(AF), sub.map(EG), sub.map(AG),
        st.tuples(sub, sub).map(lambda t: t[0] & t[1]), st.tuples(sub, sub).map(lambda t: t[0] | t[1]),
        st.tuples(sub, sub).map(lambda t: EU(*t)), st.tuples(sub, sub).map(lambda t: AU(*t)),
    ), max_leaves=6)


ATOMS = [pred(lambda ss, v: v % 2 == 0, name="even"), pred(lambda ss, v: v <= 2, name="small"),
         pred(lambda ss, v: v % 3 == 1, name="third")]


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 7), data=st.data())
def test_against_reference_fixpoints(n, data):
    edges = data.draw(st.lists(st.tuples(st.integers(1, n), st.integers(1, n)), max_size=14))
    f = data.draw(_formulas(ATOMS))
    ss = fake_ss(n, edges)
    mc = ModelChecker(ss)
    got = {v for v in range(1, n + 1) if mc.sat(f)[v]}
    assert got == ref_sat(n, sorted(edges), f), f.text()
    # witnesses and counterexamples are real paths of the graph
    edges_s = sorted(edges)
    r = mc.check(f, 1)
    assert r.nodes[0] == 1
    for k, (u, w) in enumerate(zip(r.nodes, r.nodes[1:])):
        assert (u, w) in edges_s
    if r.loop is not None:
        assert r.nodes[-1] == r.nodes[r.loop]
    top = type(f).__name__
    if top == "EG" and r.holds or top == "AF" and not r.holds:
        inner = f.sub if top == "EG" else NOT(f.sub)
        ok = mc.sat(inner)
        assert all(ok[v] for v in r.nodes)
        assert r.loop is not None or ss.out_degree(r.nodes[-1]) == 0
    if top == "EF" and r.holds or top == "AG" and not r.holds:
        goal = f.sub if top == "EF" else NOT(f.sub)
        assert any(mc.sat(goal)[v] for v in r.nodes)


@settings(max_examples=60, deadline=None)
@given(f=_formulas([Named("p"), marked("A"), tokens("B") >= 2, count("C", (1, "x")) != 0,
                    EX(Named("q"), via=occurs("T", v=1) | ~occurs("U"))]))
def test_printed_text_parses_back(f):
    assert parse(f.text()) == f
    assert parse(str(f)) == f
