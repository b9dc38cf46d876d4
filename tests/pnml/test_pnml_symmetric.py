"""Symmetric nets: sorts, terms, guards, coloured (not unfolded) import, export and errors."""

from __future__ import annotations

import pytest

import cpn
from analysis import state_space
from cpn import pnml
from cpn.inscriptions import Copies, Sum, Tuple, Var
from cpn.pnml import PNMLError

SN = "http://www.pnml.org/version-2009/grammar/symmetricnet"


def st(x: str) -> str:
    return "".join(f"<subterm>{s}</subterm>" for s in x.split("|"))


def var(v: str) -> str:
    return f'<variable refvariable="{v}"/>'


def num(k: int, t: str) -> str:
    return f'<numberof><subterm><numberconstant value="{k}"><positive/></numberconstant></subterm><subterm>{t}</subterm></numberof>'


DECLS = """
<declaration><structure><declarations>
  <namedsort id="C" name="C"><cyclicenumeration>
    <feconstant id="c1" name="1"/><feconstant id="c2" name="2"/><feconstant id="c3" name="3"/></cyclicenumeration></namedsort>
  <namedsort id="Col" name="Col"><finiteenumeration>
    <feconstant id="red" name="red"/><feconstant id="green" name="green"/></finiteenumeration></namedsort>
  <namedsort id="R" name="R"><finiteintrange start="0" end="2"/></namedsort>
  <namedsort id="D" name="Dot"><dot/></namedsort>
  <namedsort id="CC" name="CC"><productsort><usersort declaration="C"/><usersort declaration="Col"/></productsort></namedsort>
  <namedsort id="Alias" name="Alias"><usersort declaration="C"/></namedsort>
  <variabledecl id="x" name="x"><usersort declaration="C"/></variabledecl>
  <variabledecl id="y" name="y"><usersort declaration="Alias"/></variabledecl>
  <variabledecl id="k" name="k"><usersort declaration="Col"/></variabledecl>
  <variabledecl id="r" name="lambda"><usersort declaration="R"/></variabledecl>
</declarations></structure></declaration>"""


def net_text(page: str, decls: str = DECLS, before: bool = False) -> str:
    body = (decls + f'<page id="g">{page}</page>') if before else (f'<page id="g">{page}</page>' + decls)
    return f'<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml"><net id="S" type="{SN}">{body}</net></pnml>'


def place(pid: str, sort: str, init: str = "") -> str:
    im = f"<hlinitialMarking><structure>{init}</structure></hlinitialMarking>" if init else ""
    return f'<place id="{pid}"><type><structure><usersort declaration="{sort}"/></structure></type>{im}</place>'


def arc(aid: str, s: str, t: str, term: str | None) -> str:
    ins = f"<hlinscription><structure>{term}</structure></hlinscription>" if term is not None else ""
    return f'<arc id="{aid}" source="{s}" target="{t}">{ins}</arc>'


def transition(tid: str, cond: str = "") -> str:
    c = f"<condition><structure>{cond}</structure></condition>" if cond else ""
    return f'<transition id="{tid}">{c}</transition>'


ALL_C = '<all><usersort declaration="C"/></all>'
ALL_COL = '<all><usersort declaration="Col"/></all>'


def op(name: str) -> str:
    return f'<useroperator declaration="{name}"/>'


@pytest.mark.parametrize("before", [False, True])
def test_sorts_become_colour_sets(before):
    page = (place("a", "C", ALL_C) + place("b", "CC", f'<tuple>{st(ALL_C + "|" + op("red"))}</tuple>')
            + place("c", "R", num(2, '<finiteintrangeconstant value="1"><finiteintrange start="0" end="2"/></finiteintrangeconstant>'))
            + place("d", "D", num(3, "<dotconstant/>")) + place("e", "Col"))
    net = pnml.loads(net_text(page, before=before))
    cs = {p.name.split("'")[1][:-2]: p.colour_set for p in net.places}
    assert cs["a"].kind == "index" and cs["a"].size == 3
    assert cs["e"].kind == "enum" and cs["e"].all() == ("red", "green")
    assert cs["b"].kind == "product" and cs["b"].components == (cs["a"], cs["e"])
    assert cs["c"].kind == "int" and cs["c"].all() == (0, 1, 2)
    assert cs["d"] is cpn.UNIT
    m = net.marking(net.initial_state)
    assert m["S'a 1"] == cpn.MultiSet(cs["a"].all())
    assert m["S'b 1"] == cpn.MultiSet([(v, "red") for v in cs["a"].all()])
    assert m["S'c 1"] == cpn.MultiSet({1: 2}) and m["S'd 1"] == cpn.MultiSet({(): 3})


def test_arc_terms_become_patterns_and_callables():
    page = (place("a", "C", ALL_C) + place("b", "CC") + transition("t")
            + arc("i", "a", "t", f"<add>{st(num(1, var('x')) + '|' + num(1, var('y')))}</add>")
            + arc("o", "t", "b", num(2, f'<tuple>{st(var("x") + "|" + var("k"))}</tuple>'))
            + arc("o2", "t", "a", f'<successor>{st(var("y"))}</successor>'))
    net = pnml.loads(net_text(page))
    arcs = {(a.kind, a.place): a.inscription for a in net._flat.transitions[0].arcs}
    ins_a = arcs["in", 0]
    assert isinstance(ins_a, Sum) and all(isinstance(t.pattern, Var) for t in ins_a.terms)
    assert callable(arcs["out", 0].pattern) and arcs["out", 0].pattern.__code__.co_varnames == ("y",)
    out_b = arcs["out", 1]
    assert isinstance(out_b, Copies) and isinstance(out_b.pattern, Tuple)
    # k is bound by no input arc: enumerated over its sort
    ss = state_space(net)
    assert ss.status == "Full"
    s0 = net.initial_state
    assert len(net.enabled(s0)) == 6 * 2  # x != y (one token each) over 3 values, k enumerated over 2


def guard_net(cond: str) -> cpn.Net:
    page = (place("a", "C", ALL_C) + place("b", "C", ALL_C) + transition("t", cond)
            + arc("i", "a", "t", var("x")) + arc("j", "b", "t", var("y")))
    return pnml.loads(net_text(page))


def pairs(net: cpn.Net) -> set:
    return {tuple(int(v) for v in be.values) for be in net.enabled(net.initial_state)}


def test_guards():
    assert pairs(guard_net(f"<equality>{st(var('x') + '|' + var('y'))}</equality>")) == {(1, 1), (2, 2), (3, 3)}
    assert len(pairs(guard_net(f"<inequality>{st(var('x') + '|' + var('y'))}</inequality>"))) == 6
    lt = f"<lessthan>{st(var('x') + '|' + var('y'))}</lessthan>"
    assert pairs(guard_net(lt)) == {(1, 2), (1, 3), (2, 3)}
    ge = f'<greaterthanorequal>{st(var("x") + "|" + op("c2"))}</greaterthanorequal>'
    assert {p[0] for p in pairs(guard_net(ge))} == {2, 3}
    both = f"<and>{st(lt + '|' + ge)}</and>"
    assert pairs(guard_net(both)) == {(2, 3)}
    either = f"<or>{st(lt + '|' + ge)}</or>"
    assert len(pairs(guard_net(either))) == 3 + 6 - 1  # (2, 3) is in both
    neg = f"<not>{st(lt)}</not>"
    assert len(pairs(guard_net(neg))) == 6
    succ = f"<equality>{st(var('y') + '|<successor>' + st(var('x')) + '</successor>')}</equality>"
    assert pairs(guard_net(succ)) == {(1, 2), (2, 3), (3, 1)}
    pred = f"<equality>{st(var('y') + '|<predecessor>' + st(var('x')) + '</predecessor>')}</equality>"
    assert pairs(guard_net(pred)) == {(2, 1), (3, 2), (1, 3)}
    # the guard is split into conjuncts, each checked as soon as its variables are bound
    assert len(guard_net(both)._flat.transitions[0].decl.guard) == 2


def test_enumeration_order_comparison():
    page = (place("a", "Col", '<all><usersort declaration="Col"/></all>') + transition("t",
            f'<lessthan>{st(var("k") + "|" + op("green"))}</lessthan>')
            + arc("i", "a", "t", var("k")))
    net = pnml.loads(net_text(page))
    assert [be.values for be in net.enabled(net.initial_state)] == [("red",)]


def test_subtract_all_and_tuple_with_all():
    page = (place("a", "C", ALL_C) + place("b", "CC") + place("c", "C") + transition("t")
            + arc("i", "a", "t", var("x"))
            + arc("o", "t", "b", f'<tuple>{st(var("x") + "|" + ALL_COL)}</tuple>')
            + arc("o2", "t", "c", f"<subtract>{st(ALL_C + '|' + var('x'))}</subtract>"))
    net = pnml.loads(net_text(page))
    be = net.enabled(net.initial_state)[0]
    s1 = net.fire(net.initial_state, be)
    x = be.values[0]
    assert net.tokens(s1, "b") == cpn.MultiSet([(x, "red"), (x, "green")])
    assert net.tokens(s1, "c").size == 2 and x not in net.tokens(s1, "c")


def test_keyword_variable_name_is_renamed():
    page = (place("a", "R", '<all><usersort declaration="R"/></all>') + transition("t") + arc("i", "a", "t", var("r")))
    net = pnml.loads(net_text(page))
    assert net.transitions[0].variables == ("lambda_",)


PRED_X = f"<predecessor>{st(var('x'))}</predecessor>"


def coloured_net() -> cpn.Net:
    PH = cpn.colours.index("PH", 1, 4)
    C = cpn.colours.enum("Colour", "red", "blue")
    N = cpn.colours.integer("Small", 0, 2)
    PC = cpn.colours.product("PC", PH, C)
    p, c, n = cpn.var("p", PH), cpn.var("c", C), cpn.var("n", N)
    top = cpn.Module("Col")
    a = top.place("A", PH, init=PH.all())
    b = top.place("B", PC)
    k = top.place("K", N, init=cpn.ms(0, 1))
    t = top.transition("Paint")
    u = top.transition("Back")
    top.arc(a, t, p)
    top.arc(k, t, n, both=True)
    top.arc(t, b, (p, c))
    top.arc(b, u, (p, c))
    top.arc(u, a, p)
    return cpn.Net(top, declarations=[c])


def test_round_trip_coloured_net_built_in_python():
    net = coloured_net()
    a = state_space(net)
    text = pnml.dumps(net)
    assert SN in text
    again = pnml.loads(text)
    b = state_space(again)
    assert (a.num_nodes, a.num_arcs) == (b.num_nodes, b.num_arcs)
    assert [p.name for p in again.places] == ["Col'A 1", "Col'B 1", "Col'K 1"]
    # and once more: the imported net (with generated callables) exports too
    c = state_space(pnml.loads(pnml.dumps(again)))
    assert (c.num_nodes, c.num_arcs) == (a.num_nodes, a.num_arcs)


def test_round_trip_imported_terms():
    page = (place("a", "C", ALL_C) + place("b", "CC") + place("c", "C") + transition("t", f"<lessthan>{st(var('x') + '|' + var('y'))}</lessthan>")
            + arc("i", "a", "t", f"<add>{st(num(1, var('x')) + '|' + num(1, var('y')))}</add>")
            + arc("o", "t", "b", f'<tuple>{st(var("x") + "|" + ALL_COL)}</tuple>')
            + arc("o2", "t", "c", f"<subtract>{st(ALL_C + '|' + PRED_X)}</subtract>"))
    net = pnml.loads(net_text(page))
    again = pnml.loads(pnml.dumps(net))
    a, b = state_space(net), state_space(again)
    assert (a.num_nodes, a.num_arcs) == (b.num_nodes, b.num_arcs)


def test_export_refuses_python_callables():
    PH = cpn.colours.index("PH", 1, 2)
    p = cpn.var("p", PH)
    top = cpn.Module("L")
    a = top.place("A", PH, init=PH.all())
    t = top.transition("T", guard=lambda p: p > 1)
    top.arc(a, t, p)
    with pytest.raises(PNMLError, match="transition L'T 1: the guard .* is a Python callable"):
        pnml.dumps(cpn.Net(top))
    top2 = cpn.Module("L2")
    a2 = top2.place("A", PH, init=PH.all())
    t2 = top2.transition("T")
    top2.arc(a2, t2, p)
    top2.arc(t2, a2, lambda p: PH.succ(p))
    with pytest.raises(PNMLError, match="arc to place L2'A 1: the inscription .* is a Python callable"):
        pnml.dumps(cpn.Net(top2))


T0 = place("a", "C", ALL_C) + transition("t")


@pytest.mark.parametrize(
    "page, decls, message",
    [
        (place("a", "Nope"), DECLS, "place 'a': unknown sort 'Nope'"),
        (T0 + arc("i", "a", "t", var("z")), DECLS, "arc 'i': <variable refvariable=\"z\"> refers to undeclared variable 'z'"),
        (T0 + arc("i", "a", "t", var("k")), DECLS, "arc 'i': <variable refvariable=\"k\"> has sort Col, expected sort C"),
        (place("b", "CC") + transition("t") + arc("i", "b", "t", f"<tuple>{st(var('x'))}|{st(var('k'))}|{st(var('x'))}</tuple>"),
         DECLS, "arc 'i': wrong arity: <tuple> has 3 components, sort CC has 2"),
        (T0 + arc("i", "a", "t", f"<successor>{st(var('x') + '|' + var('x'))}</successor>"), DECLS,
         "arc 'i': wrong arity: <successor> takes 1 subterm"),
        (T0 + arc("i", "a", "t", f"<numberof>{st(var('x'))}</numberof>"), DECLS, "wrong arity: <numberof> takes 2"),
        (T0 + arc("i", "a", "t", "<mod/>"), DECLS, "arc 'i': unsupported term <mod>"),
        (T0 + arc("i", "a", "t", None), DECLS, "arc 'i': <arc id=\"i\"> has no <hlinscription>"),
        (transition("t", "<numberof/>"), DECLS, "transition 't': unsupported condition <numberof>"),
        ('<place id="p"/>', DECLS, "place 'p': <place id=\"p\"> has no <type>"),
        (place("a", "C", var("x")), DECLS, "place 'a': the initial marking uses variable 'x'"),
        (place("a", "P"), DECLS.replace("</declarations>", '<partition id="P" name="P"/></declarations>'),
         "sort 'P' is declared by <partition id=\"P\">, which is not supported"),
        (place("a", "X"), DECLS.replace("</declarations>", '<namedsort id="X" name="X"><string/></namedsort></declarations>'),
         "unsupported sort <string>"),
        (place("a", "Y"), DECLS.replace("</declarations>", '<namedsort id="Y" name="Y"><usersort declaration="Z"/></namedsort>'
                                        '<namedsort id="Z" name="Z"><usersort declaration="Y"/></namedsort></declarations>'),
         "form a cycle"),
    ],
)
def test_errors(page, decls, message):
    with pytest.raises(PNMLError, match=message):
        pnml.loads(net_text(page, decls))
