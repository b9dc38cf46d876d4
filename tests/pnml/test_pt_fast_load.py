"""Issue 11, loading linear in the net's size: the fast paths give what the plain ones give.

* the P/T reader (one pass over the pages, :meth:`cpn.Module.add_arcs`, the checks read from the
  document's distinct tags) builds the module that one ``Module.place`` / ``transition`` / ``arc``
  call per PNML element builds, on every P/T net of the Model Checking Contest copies and on
  generated nets; malformed files fail with the messages they always had (pinned below, the
  first of several errors included);
* a constant transition's data (:func:`cpn.constant.constant_transition`, one loop over the arcs)
  is what the plain algorithm (kept below) makes, down to the iteration order of its sets;
* the unfolding of constant transitions from their data is the unfolding of the general path,
  array for array, and fails with the same reasons;
* :meth:`cpn.Module.add_arcs` makes the arcs, and raises the errors, of one :meth:`cpn.Module.arc`
  call each; :func:`cpn.gcpause.paused_gc` leaves the collector as it found it.

No timings are asserted (``benchmarks/bench_load.py`` measures them).
"""

from __future__ import annotations

import gc
import random
import re
import sys
from pathlib import Path

import pytest

import cpn
import cpn.compiler
import cpn.unfold
from cpn import pnml
from cpn.colours import UNIT
from cpn.constant import ConstantMemo
from cpn.errors import CPNError
from cpn.gcpause import paused_gc
from cpn.inscriptions import Const, Copies
from cpn.multiset import MultiSet, TimedMultiSet
from cpn.pnml import PNMLError, parse_document
from cpn.pnml.document import module_name
from cpn.pnml.reader_pt import build_pt_module, natural
from cpn.unfold import NotUnfoldable, unfold

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from bench_load import ring_net  # noqa: E402

HERE = Path(__file__).resolve()
COPIES = HERE.parents[1] / "data" / "mcc"
SHARED = HERE.parents[2].parent / "shared" / "reference" / "mcc"
PT = "http://www.pnml.org/version-2009/grammar/ptnet"


def _files() -> list[Path]:
    found: dict[str, Path] = {}
    for root in (SHARED, COPIES):
        for f in sorted(root.glob("*/model.pnml")) if root.is_dir() else []:
            found.setdefault(f.parent.name, f)
    return [found[k] for k in sorted(found)]


FILES = _files()
PT_FILES = [f for f in FILES if "-PT-" in f.parent.name]


def generated() -> dict[str, str]:
    """P/T nets that the contest's do not cover: names, weights, double arcs, references, no namespace."""
    rng = random.Random(5)
    body = ['<place id="p0"><initialMarking><text>3</text></initialMarking></place>']
    body += [f'<place id="p{i}"><name><text>{rng.choice("ABC")}</text></name></place>' for i in range(1, 9)]
    body.append('<referencePlace id="r1" ref="p1"/><referencePlace id="r2" ref="r1"/>')
    arcs = 0
    for t in range(40):
        body.append(f'<transition id="t{t}"><name><text>{"go" if t % 5 else t}</text></name></transition>')
        for p in rng.sample(range(9), 3):
            kind = rng.choice(["in", "out", "both"])
            w = rng.choice(["", "", "<inscription><text>2</text></inscription>"])
            src = "r2" if p == 1 else f"p{p}"
            if kind in ("in", "both"):
                arcs += 1
                body.append(f'<arc id="a{arcs}" source="{src}" target="t{t}">{w}</arc>')
            if kind in ("out", "both"):
                arcs += 1
                body.append(f'<arc id="a{arcs}" source="t{t}" target="{src}">{w}</arc>')
    mixed = f'<pnml><net id="Mixed" type="{PT}"><page id="g"><page id="h">{"".join(body)}</page></page></net></pnml>'
    return {"ring 1000": ring_net(1000), "ring 64": ring_net(64, tokens=3, seed=7), "mixed": mixed}


TEXTS = {f.parent.name: f for f in PT_FILES} | generated()


def _text(key: str) -> bytes:
    v = TEXTS[key]
    return v.read_bytes() if isinstance(v, Path) else v.encode()


# -- the plain reader: one engine call per element -------------------------------------------

def plain_node_names(nodes) -> dict[str, str]:
    def clean(s: str) -> str:
        return s.replace("'", "_").strip()

    count: dict[str, int] = {}
    for n in nodes:
        if n.name and clean(n.name):
            count[clean(n.name)] = count.get(clean(n.name), 0) + 1
    ids = {clean(n.id) for n in nodes}
    out = {}
    for n in nodes:
        nm = clean(n.name) if n.name else ""
        out[n.id] = nm if nm and count[nm] == 1 and (nm == clean(n.id) or nm not in ids) else clean(n.id)
    return out


def plain_pt_module(doc) -> cpn.Module:
    top = cpn.Module(module_name(doc))
    pnames, tnames = plain_node_names(doc.places), plain_node_names(doc.transitions)
    places = {n.id: top.place(pnames[n.id], UNIT, init=MultiSet({(): natural(n.element, "initialMarking", 0, False)}))
              for n in doc.places}
    transitions = {n.id: top.transition(tnames[n.id]) for n in doc.transitions}
    weights: dict[int, object] = {}
    for arc in doc.arcs:
        w = natural(arc.element, "inscription", 1, positive=True)
        ins = weights.setdefault(w, Const(()) if w == 1 else Copies(w, Const(())))
        if arc.source in places:
            top.arc(places[arc.source], transitions[arc.target], ins)
        else:
            top.arc(transitions[arc.source], places[arc.target], ins)
    return top


def module_view(m: cpn.Module) -> tuple:
    """Everything a module holds, objects replaced by what they say (weights by their counts)."""
    def ins(x):
        return (type(x).__name__, getattr(x, "count", 1), getattr(getattr(x, "pattern", x), "value", None))

    return (m.name, [(p.name, p.colour_set.name, sorted(p.init.items()), p.port, p.fusion) for p in m.places],
            [(t.name, t.guard, t.code, t.outputs, t.delay, t.priority, t.variables) for t in m.transitions],
            [(a.kind, a.place.name, a.transition.name, ins(a.inscription), a.delay, a.weight) for a in m.arcs],
            sorted(m.declared))


def shared_inscriptions(m: cpn.Module) -> list[int]:
    """For each arc, the index of the first arc with the same inscription object (double arcs are found so)."""
    first: dict[int, int] = {}
    return [first.setdefault(id(a.inscription), i) for i, a in enumerate(m.arcs)]


@pytest.mark.parametrize("key", sorted(TEXTS))
def test_the_reader_builds_the_plain_module(key):
    doc = parse_document(_text(key))
    fast, plain = build_pt_module(doc), plain_pt_module(doc)
    assert module_view(fast) == module_view(plain)
    assert shared_inscriptions(fast) == shared_inscriptions(plain)


# -- constant transitions: the plain algorithm -----------------------------------------------

def plain_constant(ft, memo) -> tuple | None:
    ins: dict[int, list] = {}
    outs: dict[int, list] = {}
    in_objs: dict[int, list] = {}
    out_objs: dict[int, list] = {}
    for arc in ft.arcs:
        if arc.delay is not None or arc.kind not in ("in", "out"):
            return None
        term = memo.term(arc.inscription)
        if term is None:
            return None
        side, objs = (ins, in_objs) if arc.kind == "in" else (outs, out_objs)
        objs.setdefault(arc.place, []).append(arc.inscription)
        if term[1]:
            side.setdefault(arc.place, []).append(term)
    demands = []
    for p in sorted(ins):
        dem: dict = {}
        for v, k, _ in ins[p]:
            dem[v] = dem.get(v, 0) + k
        demands.append((p, tuple(dem.items())))
    updates = []
    for p in sorted(ins.keys() | outs.keys()):
        if p in in_objs and p in out_objs and sorted(map(id, in_objs[p])) == sorted(map(id, out_objs[p])):
            continue
        updates.append((p, tuple(ins.get(p, ())), tuple(outs.get(p, ()))))
    return tuple(demands), tuple(updates), frozenset(ins), frozenset(outs), frozenset(p for p, _, _ in updates)


@pytest.mark.parametrize("key", sorted(TEXTS))
def test_constant_transitions_are_what_the_plain_algorithm_makes(key):
    net = pnml.loads(_text(key))
    memo = ConstantMemo()
    for c, ft in zip(net._compiled, net._flat.transitions):
        k = c.constant
        want = plain_constant(ft, memo)
        assert k is not None and want is not None, ft.name
        got = (k.demands, k.updates, k.inputs, k.outputs, k.writes)
        assert got == want, ft.name
        # the same sets, made in the same order: they iterate alike
        assert [list(s) for s in got[2:]] == [list(s) for s in want[2:]], ft.name
        assert (c.reads, c.writes, c.inputs, c.outputs, c.memo_places) == (k.inputs, k.writes, k.inputs, k.outputs,
                                                                           k.writes)


# -- the unfolding of constant transitions ---------------------------------------------------

ARRAYS = ("place_lo", "slot_place", "initial", "group_ptr", "pre_ptr", "pre_slot", "pre_count", "eff_ptr",
          "eff_slot", "eff_delta", "inh_ptr", "inh_lo", "inh_hi", "inh_weight", "rst_ptr", "rst_lo", "rst_hi")


def unfolding_view(net) -> tuple:
    try:
        u = unfold(net)
    except NotUnfoldable as e:
        return ("fails", str(e))
    return (tuple(getattr(u, a).dtype.str + getattr(u, a).tobytes().hex() for a in ARRAYS), u.slot_value,
            [(be.transition.index, be.values) for be in u.labels])


def general_unfolding(net, monkeypatch) -> tuple:
    with monkeypatch.context() as m:
        m.setattr(cpn.unfold, "_constant_rows", lambda *args: None)
        return unfolding_view(net)


def fast_unfolding(net, monkeypatch) -> tuple[tuple, int]:
    """The unfolding, and how many transitions were unfolded from their constant data."""
    rows = cpn.unfold._constant_rows
    fast = []

    def counted(*args):
        r = rows(*args)
        fast.append(r is not None)
        return r

    with monkeypatch.context() as m:
        m.setattr(cpn.unfold, "_constant_rows", counted)
        return unfolding_view(net), sum(fast)


@pytest.mark.parametrize("key", sorted(TEXTS))
def test_the_unfolding_of_a_pt_net_is_the_general_one(key, monkeypatch):
    net = pnml.loads(_text(key))
    got, fast = fast_unfolding(net, monkeypatch)
    assert got == general_unfolding(net, monkeypatch)
    assert fast == len(net.transitions)  # every transition of a P/T net, from its data


def constant_net(take: object, give: object, n: int = 1) -> cpn.Net:
    """A takes *n* of *take*, B gets *give*, R is read (a double arc: a pure read), S gets two kinds."""
    C = cpn.colours.index("C", 1, 3)
    m = cpn.Module("M")
    a, b, r, s = m.place("A", C, init=[1, 2]), m.place("B", C), m.place("R", C, init=[2]), m.place("S", C)
    t = m.transition("T")
    m.add_arcs([(a, t, Copies(n, Const(take))), (t, b, Const(give)), (t, s, Const(1)), (t, s, Copies(2, Const(3))),
                (a, t, Const(2))])
    _ = m.both(r, t, Const(2))
    return cpn.Net(m)


@pytest.mark.parametrize("take, give, n", [(1, 2, 1), (1, 1, 3), (7, 2, 1), (1, 2, 1 << 62)])
def test_constant_coloured_transitions_unfold_as_the_general_path(take, give, n, monkeypatch):
    net = constant_net(take, give, n)
    assert net._compiled[0].constant is not None
    got, fast = fast_unfolding(net, monkeypatch)
    assert got == general_unfolding(net, monkeypatch)
    assert fast == (take in (1, 2, 3) and n < 1 << 62)  # else the general path says why it fails


def test_a_token_outside_the_colour_set_is_named_by_both_paths(monkeypatch):
    got = unfolding_view(constant_net(7, 2))
    assert got[0] == "fails" and "would take token 7, outside colour set C" in got[1]


# -- Module.add_arcs -------------------------------------------------------------------------

def test_add_arcs_makes_the_arcs_of_one_arc_call_each():
    x = cpn.var("x", UNIT)
    for bulk in (True, False):
        m = cpn.Module("M")
        a, b = m.place("A", UNIT), m.place("B", UNIT)
        t = m.transition("T")
        arcs = [(a, t, None), (t, b, x), ("A", "T", Const(())), (t, "B", None), (b, t, cpn.Tuple())]
        if bulk:
            m.add_arcs(arcs)
        else:
            for s, d, i in arcs:
                m.arc(s, d, i)
        got = ([(r.kind, r.place.name, r.transition.name, repr(r.inscription), r.delay) for r in m.arcs],
               list(m.declared))
        if bulk:
            first = got
    assert first == got and len(got[0]) == 5


@pytest.mark.parametrize("bad", ["other module", "no such place", "two places", "bad inscription"])
def test_add_arcs_raises_what_arc_raises(bad):
    def arcs(m):
        a, t = m.place("A", UNIT), m.transition("T")
        other = cpn.Module("N").place("Z", UNIT)
        return {"other module": (other, t, None), "no such place": ("Q", t, None),
                "two places": (a, m.place("B", UNIT), None), "bad inscription": (a, t, TimedMultiSet([((), 0)]))}[bad]

    errors = []
    for bulk in (True, False):
        m = cpn.Module("M")
        arc = arcs(m)
        with pytest.raises(CPNError) as e:
            m.add_arcs([arc]) if bulk else m.arc(*arc)
        errors.append((type(e.value), str(e.value)))
    assert errors[0] == errors[1]


# -- the collector ---------------------------------------------------------------------------

def test_paused_gc_leaves_the_collector_as_it_found_it():
    was = gc.isenabled()
    try:
        gc.enable()
        with pytest.raises(ZeroDivisionError):
            with paused_gc():
                assert not gc.isenabled()
                with paused_gc():
                    pass
                assert not gc.isenabled()
                _ = 1 / 0
        assert gc.isenabled()
        gc.disable()
        with paused_gc():
            pass
        assert not gc.isenabled()
        gc.enable()
    finally:
        gc.enable() if was else gc.disable()


# -- malformed P/T files: the messages they always had ---------------------------------------

def doc(body: str, net_type: str = PT, extra: str = "") -> str:
    return (f'<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml"><net id="n" type="{net_type}">{extra}'
            f'<page id="g">{body}</page></net></pnml>')


AT = '<place id="a"/><transition id="t"/>'
HL = ("a high-level label, but the net type is 'http://www.pnml.org/version-2009/grammar/ptnet' (a P/T net); "
      "expected <initialMarking>/<inscription> with <text>, or the net type "
      "http://www.pnml.org/version-2009/grammar/symmetricnet")
NO_TEXT = "<initialMarking> has no <text>; expected <initialMarking><text>n</text></initialMarking>"
MALFORMED = {
    '<place><initialMarking><text>1</text></initialMarking></place>':
        '<place> has no id attribute; every place needs one',
    AT + '<arc source="a" target="t"/>': '<arc source="a" target="t"> has no id attribute; every arc needs one',
    '<place id="a"/><transition id="a"/>': 'duplicate id \'a\': <place id="a"> and <transition id="a">',
    '<place id="g"/>': 'duplicate id \'g\': <page id="g"> and <place id="g">',
    AT + '<arc id="e" target="t"/>': '<arc id="e"> has no source attribute',
    AT + '<arc id="e" source="a" target=""/>': '<arc id="e"> has no target attribute',
    AT + '<arc id="e" source="zz" target="t"/>': '<arc id="e"> refers to \'zz\', which is no place or transition of the net',
    '<place id="a"/><place id="b"/><arc id="e" source="a" target="b"/>':
        '<arc id="e"> connects place \'a\' to place \'b\'; an arc must connect a place and a transition',
    '<transition id="a"/><transition id="b"/><arc id="e" source="a" target="b"/>':
        '<arc id="e"> connects transition \'a\' to transition \'b\'; an arc must connect a place and a transition',
    '<referencePlace id="r1" ref="r2"/><referencePlace id="r2" ref="r1"/><transition id="t"/>'
    '<arc id="e" source="r1" target="t"/>': '<referencePlace id="r2">: reference cycle r1 -> r2 -> r1',
    '<place id="a"/><referenceTransition id="r" ref="a"/><transition id="t"/><arc id="e" source="t" target="r"/>':
        '<referenceTransition id="r"> refers to \'a\', which is a place, expected a transition',
    '<place id="a"/><referencePlace id="r" ref="nope"/><transition id="t"/><arc id="e" source="r" target="t"/>':
        '<referencePlace id="r"> refers to \'nope\', which is no place of the net',
    '<place id="a"/><referencePlace id="r"/>': '<referencePlace id="r"> has no ref attribute; expected the id of a node',
    '<place id="a"><initialMarking><text>-1</text></initialMarking></place>':
        '<place id="a">: <initialMarking> is -1; expected a non-negative integer',
    '<place id="a"><initialMarking><graphics/></initialMarking></place>': f'<place id="a">: {NO_TEXT}',
    '<place id="a"><initialMarking><text/></initialMarking></place>': f'<place id="a">: {NO_TEXT}',
    '<place id="a"><initialMarking><text>1_0</text></initialMarking></place>':
        '<place id="a">: <initialMarking> text \'1_0\' is not an integer; expected decimal digits 0-9',
    '<place id="a"><initialMarking><text>' + "9" * 31 + '</text></initialMarking></place>':
        '<place id="a">: <initialMarking> text has 31 digits; at most 30 are read',
    AT + '<arc id="e" source="a" target="t"><inscription><text>0</text></inscription></arc>':
        '<arc id="e">: <inscription> is 0; expected a positive integer',
    AT + '<arc id="e" source="t" target="a"><inscription><text>x</text></inscription></arc>':
        '<arc id="e">: <inscription> text \'x\' is not an integer; expected decimal digits 0-9',
    '<place id="a"><type><structure><dot/></structure></type></place>': f'<place id="a"> has <type>, {HL}',
    '<place id="a"/><transition id="t"><condition/></transition>': f'<transition id="t"> has <condition>, {HL}',
    AT + '<arc id="e" source="a" target="t"><hlinscription/></arc>': f'<arc id="e"> has <hlinscription>, {HL}',
    '<place id="a"/><toolspecific><place id="z"><hlinitialMarking/></place></toolspecific>':
        f'<place id="z"> has <hlinitialMarking>, {HL}',
    '<place id="a"><initialMarking><text>1</text><structure>' + "<x>" * 120 + "</x>" * 120
    + '</structure></initialMarking></place>':
        '<place id="a">: a term or sort nested more than 100 elements deep (at <x>); expected a shallower term',
    # the first of several errors
    '<place id="a"><initialMarking><text>-1</text></initialMarking></place><transition id="t"><condition/>'
    '</transition>': f'<transition id="t"> has <condition>, {HL}',
    '<place id="a"/><place id="b"><initialMarking><text>x</text></initialMarking></place><transition id="t"/>'
    '<arc id="e" source="a" target="t"><inscription><text>0</text></inscription></arc>':
        '<place id="b">: <initialMarking> text \'x\' is not an integer; expected decimal digits 0-9',
    AT + '<arc id="e" source="zz" target="t"/><place id="a"/>': 'duplicate id \'a\': <place id="a"> and <place id="a">',
    AT + '<arc id="e" source="x" target="y"/>': '<arc id="e"> refers to \'x\', which is no place or transition of the net',
}


@pytest.mark.parametrize("body, message", list(MALFORMED.items()), ids=range(len(MALFORMED)))
def test_malformed_pt_files_fail_as_they_always_did(body, message):
    with pytest.raises(PNMLError, match="^" + re.escape(message) + "$"):
        pnml.loads(doc(body))


def test_a_declaration_in_a_pt_net_is_refused():
    with pytest.raises(PNMLError, match=re.escape(f'<net id="n"> has <declaration>, {HL}')):
        pnml.loads(doc('<place id="a"/>', extra="<declaration/>"))


def test_the_first_output_token_outside_its_colour_set_is_named():
    """Output places are checked in the order of their first arcs (B before A here), as ever."""
    C = cpn.colours.index("C", 1, 3)
    m = cpn.Module("M")
    a, b, u = m.place("A", C, init=[1]), m.place("B", C), m.place("U", UNIT)
    t = m.transition("T")
    m.add_arcs([(a, t, Const(1)), (t, u, Const(())), (t, b, Const(2)), (t, b, Copies(2, Const(9))), (t, a, Const(7))])
    with pytest.raises(cpn.errors.ColourError, match=re.escape(
            "transition M'T 1, output arc to place M'B 1: 9 is not in colour set C (index c(1)..c(3))")):
        cpn.Net(m)
