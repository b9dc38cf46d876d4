"""P/T nets: import rules, export, round trips and errors."""

from __future__ import annotations

import io

import pytest

import cpn
from analysis import state_space
from cpn import pnml
from cpn.pnml import PNMLError

PT = "http://www.pnml.org/version-2009/grammar/ptnet"


def doc(body: str, net_type: str = PT) -> str:
    return f'<?xml version="1.0"?><pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml">' \
           f'<net id="N" type="{net_type}">{body}</net></pnml>'


PAGES = doc("""
<name><text>two pages</text></name>
<page id="pg1">
  <place id="p1"><name><text>Idle</text><graphics><offset x="0" y="0"/></graphics></name>
    <graphics><position x="1" y="2"/></graphics>
    <initialMarking><text>2</text></initialMarking></place>
  <transition id="t1"><name><text>go</text></name></transition>
  <arc id="a1" source="p1" target="t1"/>
  <toolspecific tool="nupn" version="1.1"><size places="2"/></toolspecific>
  <page id="pg1b">
    <place id="p2"/>
    <arc id="a2" source="t1" target="p2"><inscription><text>3</text></inscription></arc>
  </page>
</page>
<page id="pg2">
  <referencePlace id="rp2" ref="p2"/>
  <referenceTransition id="rt1" ref="t1"/>
  <referenceTransition id="rrt1" ref="rt1"/>
  <transition id="t2"/>
  <arc id="a3" source="rp2" target="t2"><inscription><text>3</text></inscription></arc>
  <arc id="a4" source="t2" target="p1"/>
</page>
""")


def test_pages_references_defaults_and_ignored_blocks():
    net = pnml.loads(PAGES)
    assert [p.name for p in net.places] == ["N'Idle 1", "N'p2 1"]
    assert [t.name for t in net.transitions] == ["N'go 1", "N't2 1"]
    assert all(p.colour_set is cpn.UNIT for p in net.places)
    s0 = net.initial_state
    assert [m.size for m in s0.marking] == [2, 0]  # missing initial marking = 0
    ss = state_space(net)
    # Idle=2 -> go (weight 1 in, 3 out) -> ... t2 takes 3 from p2
    assert ss.status == "Full"
    s1 = net.fire(s0, net.enabled(s0)[0])
    assert [m.size for m in s1.marking] == [1, 3]  # missing inscription = 1
    assert (ss.num_nodes, ss.num_arcs) == (3, 4)  # (2,0) (1,3) (0,6)


def test_load_path_and_file(tmp_path):
    path = tmp_path / "m.pnml"
    path.write_text(PAGES)
    assert len(pnml.load(path).places) == 2
    assert len(pnml.load(str(path)).places) == 2
    assert len(pnml.load(io.BytesIO(PAGES.encode())).places) == 2
    assert len(pnml.load(io.StringIO(PAGES)).places) == 2


def pt_net() -> cpn.Net:
    top = cpn.Module("Mutex")
    idle = top.place("Idle", cpn.UNIT, init=cpn.MultiSet({(): 3}))
    crit = top.place("Crit", cpn.UNIT)
    lock = top.place("Lock", cpn.UNIT, init=cpn.ms(()))
    enter, leave = top.transition("Enter"), top.transition("Leave")
    top.arc(idle, enter)
    top.arc(lock, enter)
    top.arc(enter, crit, 2 * cpn.Const(()))
    top.arc(crit, leave, cpn.MultiSet({(): 2}))
    top.arc(leave, idle)
    top.arc(leave, lock)
    return cpn.Net(top)


def test_round_trip_pt(tmp_path):
    net = pt_net()
    a = state_space(net)
    path = tmp_path / "mutex.pnml"
    pnml.dump(net, path)
    text = path.read_text()
    assert PT in text
    again = pnml.load(path)
    b = state_space(again)
    assert (a.num_nodes, a.num_arcs) == (b.num_nodes, b.num_arcs) == (2, 2)
    assert [p.name for p in again.places] == ["Mutex'Idle 1", "Mutex'Crit 1", "Mutex'Lock 1"]
    # a P/T net written as a symmetric net reads back the same too
    sym = pnml.loads(pnml.dumps(net, kind="symmetric"))
    c = state_space(sym)
    assert (c.num_nodes, c.num_arcs) == (2, 2)


def test_dump_to_open_file_and_module():
    buf = io.StringIO()
    pnml.dump(pt_net().top, buf, kind="pt")
    assert "<ptnet" not in buf.getvalue() and PT in buf.getvalue()


def test_pt_export_refuses_coloured_net():
    top = cpn.Module("C")
    top.place("P", cpn.colours.index("I", 1, 2))
    with pytest.raises(PNMLError, match="place C'P 1 has colour set I; a P/T net needs unit places"):
        pnml.dumps(cpn.Net(top), kind="pt")
    with pytest.raises(PNMLError, match="kind must be"):
        pnml.dumps(cpn.Net(top), kind="coloured")


def test_export_refuses_what_pnml_cannot_express():
    top = cpn.Module("X")
    p = top.place("P", cpn.UNIT, init=cpn.ms(()))
    t = top.transition("T")
    top.arc(p, t)
    top.inhibitor(p, t)
    with pytest.raises(PNMLError, match="inhibitor arc"):
        pnml.dumps(cpn.Net(top))
    top2 = cpn.Module("Y")
    q = top2.place("Q", cpn.INT, init=cpn.ms(1))
    t2 = top2.transition("T")
    n = cpn.var("n", cpn.INT)
    top2.arc(q, t2, n)
    top2.arc(t2, q, lambda n: n + 1)
    with pytest.raises(PNMLError, match="unbounded"):
        pnml.dumps(cpn.Net(top2))


@pytest.mark.parametrize(
    "text, message",
    [
        ("<pnml><net id='N'", "bad XML .*line 1"),
        ("<notpnml/>", "root element is <notpnml>, expected <pnml>"),
        ("<pnml/>", "contains no <net>"),
        (doc("", "http://example.org/timednet"), "unknown net type 'http://example.org/timednet'"),
        ("<pnml><net id='N'/></pnml>", 'no type attribute'),
        (doc("<page id='g'><place id='p'><initialMarking><text>two</text></initialMarking></place></page>"),
         "<place id=\"p\">: <initialMarking> text 'two' is not an integer"),
        (doc("<page id='g'><place id='p'/><transition id='t'/>"
             "<arc id='a' source='p' target='t'><inscription><text>0</text></inscription></arc></page>"),
         "<arc id=\"a\">: <inscription> is 0; expected a positive integer"),
        (doc("<page id='g'><place id='p'/><arc id='a' source='p' target='nowhere'/></page>"),
         "<arc id=\"a\"> refers to 'nowhere', which is no place or transition"),
        (doc("<page id='g'><place id='p'/><place id='q'/><arc id='a' source='p' target='q'/></page>"),
         "<arc id=\"a\"> connects place 'p' to place 'q'"),
        (doc("<page id='g'><place id='p'/><place id='p'/></page>"), "duplicate id 'p'"),
        (doc("<page id='g'><transition id='t'/><referencePlace id='r' ref='t'/>"
             "<arc id='a' source='r' target='t'/></page>"), "refers to 't', which is a transition, expected a place"),
        (doc("<page id='g'><referencePlace id='r1' ref='r2'/><referencePlace id='r2' ref='r1'/>"
             "<transition id='t'/><arc id='a' source='r1' target='t'/></page>"), "reference cycle"),
    ],
)
def test_errors(text, message):
    with pytest.raises(PNMLError, match=message):
        pnml.loads(text)


def test_error_names_file(tmp_path):
    path = tmp_path / "bad.pnml"
    path.write_text("<pnml>")
    with pytest.raises(PNMLError, match="bad.pnml: bad XML"):
        pnml.load(path)
    with pytest.raises(PNMLError, match="cannot read PNML file"):
        pnml.load(tmp_path / "missing.pnml")
    assert issubclass(PNMLError, cpn.CPNError) and issubclass(PNMLError, ValueError)
