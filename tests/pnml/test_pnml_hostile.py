"""Issue 13: the PNML reader on hostile input.

Deep nesting, net types that only end like a known one, numbers that Python's
``int`` would take but PNML does not, and sorts too large to list: each is
read correctly or refused with a :class:`PNMLError` naming the element --
never a ``RecursionError``, a ``SyntaxError`` from generated code, a
``MemoryError`` or a silently different net.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import cpn
from analysis import state_space
from cpn import pnml
from cpn.pnml import PNMLError

PT = "http://www.pnml.org/version-2009/grammar/ptnet"
SN = "http://www.pnml.org/version-2009/grammar/symmetricnet"
MCC = Path(__file__).resolve().parents[2].parent / "shared" / "reference" / "mcc"


def pt_doc(body: str, net_type: str = PT) -> str:
    return f'<pnml><net id="n" type="{net_type}"><page id="g">{body}</page></net></pnml>'


def sym_doc(sort: str, place_extra: str = "", arc: str | None = None,
            out: str = '<variable refvariable="x"/>') -> str:
    arc_xml = "" if arc is None else (
        f'<arc id="a" source="p" target="t"><hlinscription><structure>{arc}</structure></hlinscription></arc>'
        f'<arc id="b" source="t" target="p"><hlinscription><structure>{out}</structure></hlinscription></arc>')
    return f"""<pnml><net id="n" type="{SN}"><page id="g">
      <place id="p"><type><structure><usersort declaration="C"/></structure></type>{place_extra}</place>
      <transition id="t"/>{arc_xml}</page>
      <declaration><structure><declarations><namedsort id="C" name="C">{sort}</namedsort>
      <variabledecl id="x" name="x"><usersort declaration="C"/></variabledecl>
      </declarations></structure></declaration></net></pnml>"""


ENUM = "<cyclicenumeration><feconstant id='c1' name='a'/><feconstant id='c2' name='b'/></cyclicenumeration>"


@pytest.mark.parametrize("depth", [2_000, 100_000])
def test_deeply_nested_pages_are_read(depth):
    text = (f'<pnml><net id="n" type="{PT}">' + "".join(f'<page id="g{i}">' for i in range(depth))
            + '<place id="a"><initialMarking><text>3</text></initialMarking></place><transition id="t"/>'
              '<arc id="e" source="a" target="t"/>' + "</page>" * depth + "</net></pnml>")
    net = pnml.loads(text)
    assert [len(m) for m in net.initial_state.marking] == [3]
    assert state_space(net).num_nodes == 4


@pytest.mark.parametrize("tag", ["add", "successor", "subtract", "numberof", "tuple"])
def test_deeply_nested_terms_are_refused_by_name(tag):
    term = "<variable refvariable='x'/>"
    for _ in range(1_000):
        if tag == "numberof":
            term = f"<numberof><subterm><numberconstant value='1'/></subterm><subterm>{term}</subterm></numberof>"
        elif tag == "subtract":
            term = f"<subtract><subterm>{term}</subterm><subterm><variable refvariable='x'/></subterm></subtract>"
        else:
            term = f"<{tag}><subterm>{term}</subterm></{tag}>"
    with pytest.raises(PNMLError, match=r'<arc id="a">: a term or sort nested more than \d+ elements deep'):
        pnml.loads(sym_doc(ENUM, arc=term))


def test_deeply_nested_sorts_are_refused_by_name():
    sort = ENUM
    for _ in range(3_000):
        sort = f"<productsort>{sort}{ENUM}</productsort>"
    with pytest.raises(PNMLError, match="nested more than"):
        pnml.loads(sym_doc(sort))


@pytest.mark.parametrize("uri", ["http://evil.example/ptnet", "ptnet", "urn:x:ptnet", f"{PT}/../symmetricnet",
                                 "http://www.pnml.org/version-2009/grammar/ptnetx", f"{PT}#ptnet", " "])
def test_net_type_uri_is_checked_whole(uri):
    with pytest.raises(PNMLError, match="net type|type attribute"):
        pnml.loads(pt_doc('<place id="p"/>', uri))


@pytest.mark.skipif(not MCC.is_dir(), reason="no MCC reference models")
def test_a_symmetric_net_typed_ptnet_is_refused_not_read_as_one_node():
    text = (MCC / "Philosophers-COL-000005" / "model.pnml").read_text().replace(SN, PT)
    with pytest.raises(PNMLError, match="high-level label.*symmetricnet"):
        pnml.loads(text)


@pytest.mark.parametrize("label", ["<type><structure><dot/></structure></type>",
                                   "<hlinitialMarking><text>1`dot</text></hlinitialMarking>"])
def test_high_level_place_labels_in_a_pt_net(label):
    with pytest.raises(PNMLError, match=r'<place id="p"> has <(type|hlinitialMarking)>'):
        pnml.loads(pt_doc(f'<place id="p">{label}</place>'))


@pytest.mark.parametrize("text", ["1_0", "\u0663", "\uff11", "1e3", "0x10", "1 2", "+", "٣٣", "1" * 5000, "--1"],
                         ids=lambda t: repr(t) if len(t) < 10 else f"{t[:2]}x{len(t)}")
def test_pt_numbers_are_ascii_decimal(text):
    with pytest.raises(PNMLError, match=r'<place id="p">: <initialMarking> text'):
        pnml.loads(pt_doc(f'<place id="p"><initialMarking><text>{text}</text></initialMarking></place>'))


def test_pt_numbers_may_have_blanks_around_them():
    net = pnml.loads(pt_doc('<place id="p"><initialMarking><text> 12 </text></initialMarking></place>'))
    assert [len(m) for m in net.initial_state.marking] == [12]


@pytest.mark.parametrize("start,end", [("1", "1_0"), ("\u0661", "3"), ("0", "1e3"), ("0", "9" * 100)])
def test_range_bounds_are_ascii_decimal(start, end):
    with pytest.raises(PNMLError, match="finiteintrange"):
        pnml.loads(sym_doc(f"<finiteintrange start='{start}' end='{end}'/>"))


def test_a_huge_range_is_a_sort_not_a_list():
    big = "<finiteintrange start='1' end='1000000000'/>"
    init = "<hlinitialMarking><structure><finiteintrangeconstant value='1000000000'>" + big + \
           "</finiteintrangeconstant></structure></hlinitialMarking>"
    succ = "<successor><subterm><variable refvariable='x'/></subterm></successor>"
    net = pnml.loads(sym_doc(big, init, arc="<variable refvariable='x'/>", out=succ))
    ss = state_space(net, max_nodes=3)  # 10**9 -> 1 -> 2: successor wraps around, by arithmetic
    tokens = [sorted(ss.state(n).marking[0].distinct()) for n in ss.nodes()]
    assert tokens == [[10**9], [1], [2]]


def test_all_of_a_huge_range_is_refused_by_name():
    init = "<hlinitialMarking><structure><all><usersort declaration='C'/></all></structure></hlinitialMarking>"
    with pytest.raises(PNMLError, match=r"place 'p'.*1000000000 values"):
        pnml.loads(sym_doc("<finiteintrange start='1' end='1000000000'/>", init))


def test_a_failing_subtract_names_the_transition_and_the_arc():
    init = "<hlinitialMarking><structure><all><usersort declaration='C'/></all></structure></hlinitialMarking>"
    arc = ("<subtract><subterm><variable refvariable='x'/></subterm>"
           "<subterm><numberof><subterm><numberconstant value='2'/></subterm>"
           "<subterm><variable refvariable='x'/></subterm></numberof></subterm></subtract>")
    net = pnml.loads(sym_doc(ENUM, init, arc=arc))
    with pytest.raises(cpn.errors.MultiSetError) as e:
        state_space(net, backend="python")
    assert "n't 1" in str(e.value) and "from place n'p 1" in str(e.value) and "cannot subtract" in str(e.value)
