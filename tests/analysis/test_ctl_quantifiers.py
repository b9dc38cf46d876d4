"""CTL quantifiers over finite colour sets and value sets (``forall x in D: f``, ``exists``)."""

from __future__ import annotations

import pytest

import cpn
from analysis.logic.ctl import CTLError, CTLNameError, CTLSyntaxError, ModelChecker, check, exists, forall, parse
from analysis.logic.formulas import WILD, Quantified, Ref, substitute
from analysis.explore import state_space


def chain_ss(n=3):
    """Job j moves Todo -> Busy -> Done; only job 2 may also fail into Lost (and then never gets Done).

    Tokens are pairs (j, stage) on Busy so the wildcard patterns have something to match.
    """
    J = cpn.colours.index("J", 1, n)
    PAIR = cpn.colours.product("PAIR", J, cpn.colours.integer("STAGE"))
    j = cpn.var("j", J)
    top = cpn.Module("Jobs")
    todo = top.place("Todo", J, init=J.all())
    busy = top.place("Busy", PAIR)
    done = top.place("Done", J)
    lost = top.place("Lost", J)
    start, finish = top.transition("Start"), top.transition("Finish")
    fail = top.transition("Fail", guard=lambda j: j == 2)
    top.arc(todo, start, j)
    top.arc(start, busy, lambda j: cpn.ms((j, 1)))
    top.arc(busy, finish, lambda j: cpn.ms((j, 1)))
    top.arc(finish, done, j)
    top.arc(busy, fail, lambda j: cpn.ms((j, 1)))
    top.arc(fail, lost, j)
    return state_space(cpn.Net(top))


@pytest.fixture(scope="module")
def ss():
    return chain_ss()


def conj(ss, body, values, kind="and"):
    return check(ss, f" {kind} ".join(f"({body(v)})" for v in values)).holds


def test_parse_round_trips_and_prints_the_binder():
    for text in ('forall j in J: AG (count("Busy", (j, 1)) >= 1 -> AF count("Done", j) >= 1)',
                 'exists (a, b) in {(1, 2), (3, 4)}: EF count("P", (a, _, b)) = 2',
                 'forall c in {1, 2}: AG (tokens("Log") = c - 1 -> EF occurs("Complete", c=c))',
                 'AG (forall j in J: count("Busy", (j, _)) <= 1) and EF dead'):
        f = parse(text)
        assert parse(f.text()) == f
        assert parse(str(f)) == f
    f = parse('forall (c, k) in {(1, 0), (1, 0), (2, 5)}: AG count("P", (c, k, _)) <= 1')
    assert isinstance(f, Quantified) and f.names == ("c", "k") and f.destructure
    assert f.domain == ((1, 0), (2, 5))                       # duplicates dropped, order kept
    inner = f.body.sub.left
    assert inner.value == (Ref("c"), Ref("k"), WILD)
    inst = substitute(f.body, {"c": 2, "k": 5})
    assert inst.text() == 'AG (count("P", (2, 5, _)) <= 1)'


@pytest.mark.parametrize("text, column, fragment", [
    ('forall in J: true', 8, "expected a variable name after forall"),
    ('forall j J: true', 10, "expected 'in' after forall j"),
    ('forall j in : true', 13, "expected a colour set name or a set of values"),
    ('forall j in J true', 15, "expected ':' after the domain of forall"),
    ('forall j in J:', 15, "expected a formula after forall"),
    ('forall (a, a) in J: true', 1, "binds a variable twice"),
    ('forall j in J: count("P", (k, 1)) = 1', 27, "'k' in '(k, 1)' is not a Python literal nor a quantified variable "
                                                "(quantified variables here: j"),
    ('count("P", j) = 1', 12, "no variable is quantified here"),
    ('forall j in {1, 2: true', 24, "expected '}' to close '{' at column 13"),
    ('forall j in J: occurs("T", x=_)', 30, "is not a Python literal nor a quantified variable"),
])
def test_syntax_errors_name_the_column_and_what_was_expected(text, column, fragment):
    with pytest.raises(CTLSyntaxError) as e:
        parse(text)
    assert e.value.column == column, str(e.value)
    assert fragment in str(e.value)


def test_forall_over_a_colour_set_of_the_net_is_the_conjunction_of_its_instances(ss):
    body = 'AG (count("Busy", ({v}, 1)) >= 1 -> AF count("Done", {v}) >= 1)'
    f = 'forall j in J: ' + body.replace("{v}", "j")
    r = check(ss, f)
    assert r.holds == conj(ss, lambda v: body.replace("{v}", str(v)), [1, 2, 3])
    assert r.holds is False                                    # job 2 can be lost
    assert r.instance == {"j": 2}
    (d,) = r.decisions
    assert not d.holds and d.values == {"j": 2} and "(j(2), 1)" in d.instance.text()   # values as the colour set shows them
    # the counterexample is one for the instance j = 2: it ends where job 2 is busy and cannot finish
    inst = check(ss, body.replace("{v}", "2"))
    assert r.nodes == inst.nodes and r.path == inst.path
    end = r.replay()[-1]
    assert end == ss.state(r.nodes[-1])
    assert "fails for j = j(2): AG" in r.describe()


def test_exists_is_the_disjunction_and_names_the_witness_value(ss):
    body = 'EF count("Lost", {v}) = 1'
    r = check(ss, 'exists j in J: ' + body.replace("{v}", "j"))
    assert r.holds == conj(ss, lambda v: body.replace("{v}", str(v)), [1, 2, 3], kind="or") is True
    assert r.instance == {"j": 2} and r.kind == "witness"
    assert "holds for j = j(2): EF" in r.describe()
    assert not check(ss, 'exists j in {1, 3}: EF count("Lost", j) = 1').holds


def test_wildcard_counts_every_matching_token(ss):
    assert check(ss, 'EF count("Busy", (_, 1)) = 3').holds
    assert check(ss, 'AG count("Busy", (_, _)) = tokens("Busy")').holds
    assert not check(ss, 'EF count("Busy", (_, 2)) >= 1').holds
    assert check(ss, 'forall j in J: AG count("Busy", (j, _)) <= 1').holds


def test_quantified_variable_in_integer_expressions_and_bindings(ss):
    # after j jobs have started ... tokens counted against the quantified value
    assert check(ss, 'forall n in {0, 1, 2, 3}: EF tokens("Todo") = 3 - n').holds
    assert not check(ss, 'forall n in {0, 4}: EF tokens("Todo") = 3 - n').holds
    assert check(ss, 'forall j in J: EF occurs("Finish", j=j)').holds
    assert check(ss, 'forall j in {2}: EF occurs("Fail", j=j)').holds
    assert not check(ss, 'forall j in J: EF occurs("Fail", j=j)').holds


def test_nested_quantifiers_name_every_value(ss):
    r = check(ss, 'forall a in J: forall b in J: AG not (count("Done", a) = 1 and count("Lost", b) = 1)')
    assert not r.holds
    assert r.instance == {"a": 1, "b": 2}
    assert [d.values for d in r.decisions] == [{"a": 1}, {"b": 2}]


def test_domains_given_to_check_and_python_constructors(ss):
    f = forall("j", "SOME", 'EF count("Done", j) = 1')
    assert check(ss, f, domains={"SOME": [1, 3]}).holds
    J = ss.net.place("Todo").colour_set
    assert check(ss, forall("j", J, 'EF count("Done", j) = 1')).holds
    assert check(ss, exists(("a", "b"), [(2, 1), (9, 9)], 'EF count("Busy", (a, b)) = 1')).holds
    assert forall("(c, k)", [(1, 2)], "true").text() == "(forall (c, k) in {(1, 2)}: true)"
    with pytest.raises(CTLError, match="colour set 'STAGE' is not finite"):
        forall("s", ss.net.place("Busy").colour_set.components[1], "true")


def test_errors_name_the_domain_value_and_what_was_expected(ss):
    with pytest.raises(CTLNameError, match=r"no colour set 'JJ' in net Jobs .* did you mean J\?.*finite colour "
                                           r"sets of the net: J"):
        check(ss, 'forall j in JJ: true')
    with pytest.raises(CTLError, match=r"colour set STAGE.* is not finite, so it cannot be quantified over"):
        check(ss, 'forall s in STAGE: true')
    with pytest.raises(CTLError, match=r"the value j\(1\) does not match the pattern \(a, b\) \(expected a tuple of 2"):
        check(ss, 'forall (a, b) in J: true')
    with pytest.raises(CTLError, match="is used as an integer, but its value is of type str"):
        check(ss, 'forall v in {"x"}: tokens("Todo") = v')
    with pytest.raises(CTLError, match="uses a variable that no forall or exists binds"):
        ModelChecker(ss).sat(parse('forall j in J: EF count("Done", j) = 1').body)


def test_name_is_carried_and_an_empty_domain_is_vacuous(ss):
    r = check(ss, 'forall j in {}: false', name="vacuous")
    assert r.holds and r.name == "vacuous" and r.instance is None
    assert r.describe().startswith("vacuous: forall j in {}: false: true")
    assert not check(ss, 'exists j in {}: true').holds


def test_summary_cuts_a_long_set_of_values_for_one_line_listings():
    f = parse('forall c in {1, 2, 3, 4, 5}: EF count("Done", c) = 1')
    assert f.summary() == 'forall c in {1, 2, 3, ... (5 values)}: EF (count("Done", c) = 1)'
    assert parse('forall c in {1, 2}: true').summary() == "forall c in {1, 2}: true"
    assert parse('forall j in J: true').summary() == "forall j in J: true"


def test_a_quantifier_under_AG_names_the_value_and_the_node_where_it_fails(ss):
    r = check(ss, 'AG (forall j in J: count("Lost", j) = 0)', name="nothing lost")
    assert not r.holds and r.instance == {"j": 2}
    (d,) = r.decisions
    assert d.node == r.nodes[-1] != 1 and ss.state(d.node).marking[ss.net.place_index("Lost")].count(2) == 1
    assert f"fails for j = j(2) in node {d.node}: count(\"Lost\", j(2)) = 0" in r.describe()
