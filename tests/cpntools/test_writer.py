"""Writing .cpn files: the CPN ML of Python inscriptions, the format CPN Tools
writes, and the round trip write -> read -> the same net.

The round trip compares state spaces (:func:`same_reachable_graph`: every
reached state has the same arcs to the same successors in both nets, so the
node and arc counts are equal too), in full where they are small and over
the first states of a breadth-first exploration otherwise.  Nets that draw
random numbers have no state space here; they are compared by seeded
simulation, step by step (the same binding elements and markings).
"""

from __future__ import annotations

import importlib
import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

import cpn
from cpn import Simulator, colours, cpntools, empty, ms, var
from cpn.cpntools import writer
from cpn.cpntools.pyml import Translator, Untranslatable

from . import cpnformat
from .helpers import DATA, SHARED, _canonical, _norm, data_file, same_reachable_graph

GRAMMAR = cpnformat.load_grammar(Path(__file__).parent / "cpn_format.json")


def roundtrip(net, name="model"):
    res = writer.dumps(net, layout="grid")
    return res, cpntools.loads(res.text, name=name)


def assert_cpn_format(text: str) -> None:
    problems = cpnformat.check(text, GRAMMAR)
    assert problems == [], "\n".join(problems[:20])


def same_simulation(a, b, steps: int = 300, seed: int = 11) -> int:
    """Seeded runs of *a* and *b* fire the same binding elements into the same markings."""
    sa, sb = Simulator(a, seed=seed), Simulator(b, seed=seed)
    for i in range(steps):
        x, y = sa.step(), sb.step()
        assert (x is None) == (y is None), f"step {i}: one net is dead, the other is not"
        if x is None:
            return i
        assert (_norm(x.transition.name), dict(x.binding)) == (_norm(y.transition.name), dict(y.binding)), i
        assert _canonical(a, sa.state) == _canonical(b, sb.state), f"the markings differ after step {i}"
    return steps


# -- the format ----------------------------------------------------------------------------


def test_the_stored_format_is_that_of_the_reference_files():
    if not SHARED.exists():
        pytest.skip("../shared/reference/cpn is not beside the repository")
    paths = sorted(SHARED.rglob("*.cpn"))
    derived = cpnformat.derive_grammar(paths)
    derived["files"] = len(paths)
    assert derived == GRAMMAR
    for p in paths:  # and the checker accepts every file CPN Tools wrote
        assert cpnformat.check(p.read_bytes(), GRAMMAR) == [], p.name


def test_the_checker_finds_what_cpn_tools_would_not_write():
    net = importlib.import_module("models.classic.hierarchical_protocol").net()
    text = writer.dumps(net, layout="grid").text
    root = ET.fromstring(text.split("\n", 3)[3])
    page = root.find("cpnet/page")
    place = page.find("place")
    place.remove(place.find("type"))  # a place without its colour set
    place.append(ET.Element("frobnicate"))
    arc = page.find("arc")
    arc.set("orientation", "PTOT")
    arc.find("placeend").set("idref", "nowhere")
    sub = next(t for p in root.iter("page") for t in p.findall("trans") if t.find("subst") is not None)
    sub.find("subst").set("portsock", "(nothing,nowhere)")
    col = root.find("cpnet/globbox").find("color")
    col.insert(0, ET.Element("layout"))  # layout before id: the DTD says id first
    bad = '<?xml version="1.0" encoding="iso-8859-1"?>\n' + writer._DOCTYPE + "\n" + ET.tostring(root, "unicode")
    problems = "\n".join(cpnformat.check(bad, GRAMMAR))
    for expected in ("<frobnicate> inside <place>", "orientation='PTOT'", "placeend nowhere is no place",
                     "nothing is no port place", "socket nowhere is no place", "do not match the DTD"):
        assert expected in problems
    assert cpnformat.check(text, GRAMMAR) == []  # the file before the damage


CLASSIC = ["simple_protocol:net", "dining_philosophers:net", "resource_allocation:net", "distributed_database:net",
           "hierarchical_protocol:net", "instances:net", "limit_protocol:net", "telephones:net", "philosophers:pt",
           "philosophers:coloured", "timed_protocol:net", "performance_protocol:net"]


def _classic(spec: str):
    mod, _, attr = spec.partition(":")
    return getattr(pytest.importorskip(f"models.classic.{mod}"), attr)()


@pytest.mark.parametrize("spec", CLASSIC)
def test_written_classic_models_have_cpn_tools_format(spec):
    res = writer.dumps(_classic(spec))  # with the dot layout when Graphviz is installed
    assert_cpn_format(res.text)
    assert res.untranslated == []


# -- the round trip: Python models -------------------------------------------------------------

# (model, states to compare: None = all)
CLASSIC_ROUNDTRIP = [("simple_protocol:net", None), ("dining_philosophers:net", None),
                     ("resource_allocation:net", None), ("distributed_database:net", None),
                     ("philosophers:pt", None), ("philosophers:coloured", None), ("limit_protocol:net", 300),
                     ("instances:net", 300), ("telephones:net", 300), ("hierarchical_protocol:net", 120),
                     ("timed_protocol:net", 60), ("performance_protocol:net", 60)]


@pytest.mark.parametrize("spec, states", CLASSIC_ROUNDTRIP, ids=[s for s, _ in CLASSIC_ROUNDTRIP])
def test_classic_model_written_and_read_back_has_the_same_state_space(spec, states):
    net = _classic(spec)
    res, back = roundtrip(net, spec.split(":")[0])
    compared = same_reachable_graph(net, back, max_states=states)
    if states is None:
        from analysis import state_space

        a, b = state_space(net, progress=False), state_space(back, progress=False)
        assert (a.num_nodes, a.num_arcs) == (b.num_nodes, b.num_arcs)
        assert compared == a.num_nodes
    else:
        assert compared == states


def test_writing_a_written_file_again_gives_the_same_file():
    # (reading names nodes as CPN Tools does, Send Packet -> Send_Packet: compare from the first file read)
    net = cpntools.loads(writer.dumps(_classic("hierarchical_protocol:net"), layout="grid").text, name="hp")
    first = writer.dumps(net, layout="grid").text
    again = writer.dumps(cpntools.loads(first, name="hp"), layout="grid").text
    strip = lambda t: [ln for ln in t.splitlines() if "<block" not in ln and "Written from Python" not in ln]  # noqa: E731
    assert len(strip(first)) > 500
    assert strip(again) == strip(first)


# -- the round trip: .cpn files ---------------------------------------------------------------

#: the round trips of the default suite (every reference file's is in the slow test below)
DATA_FILES = ["10-1TimedProtocol.cpn", "12-7PerformanceProtocol.cpn", "3-1UnionRecord.cpn", "3-7Queues.cpn",
              "5-8Instances.cpn", "7-2LimitProtocol.cpn", "DiningPhilosophers.cpn", "DistributedDataBase.cpn",
              "DistributedDataBase_OG.cpn", "HierarchicalProtocol.cpn", "QueueSystem.cpn",
              "ResourceAllocation_OG.cpn", "SimpleProtocol_OG.cpn", "Telephones.cpn", "TimedProtocol.cpn"]
RANDOM = {"TimedProtocol.cpn", "QueueSystem.cpn", "10-1TimedProtocol.cpn", "12-7PerformanceProtocol.cpn"}


@pytest.mark.parametrize("name", DATA_FILES)
def test_cpn_file_written_and_read_back_is_the_same_net(name):
    a = cpntools.loads(data_file(name), name=name)
    res, b = roundtrip(a, name)
    assert_cpn_format(res.text)
    assert res.untranslated == []
    assert [_norm(p.name) for p in a.places] == [_norm(p.name) for p in b.places]
    assert [_norm(t.name) for t in a.transitions] == [_norm(t.name) for t in b.transitions]
    if a.cpn.random:
        assert same_simulation(a, b, steps=200) > 10
    else:
        assert same_reachable_graph(a, b, max_states=250) > 1


def test_overridden_values_are_written_as_overridden():
    a = cpntools.loads(data_file("7-2LimitProtocol.cpn"), name="lp", Limit=2,
                       AllPackets='1`(1,"COL")')
    res, b = roundtrip(a, "lp")
    assert "Limit" in res.text
    from analysis import state_space

    sa, sb = state_space(a, progress=False), state_space(b, progress=False)
    assert (sb.num_nodes, sb.num_arcs) == (sa.num_nodes, sa.num_arcs) == (26, 53)


SHARED_FILES = sorted(str(p.relative_to(SHARED)) for p in SHARED.rglob("*.cpn")) if SHARED.exists() else []


@pytest.mark.slow
@pytest.mark.parametrize("rel", SHARED_FILES)
def test_every_reference_file_that_loads_round_trips(rel):
    from .test_reference_files import REFUSED

    if rel in REFUSED:
        pytest.skip("refused by the reader")
    a = cpntools.load(SHARED / rel)
    res, b = roundtrip(a, os.path.basename(rel))
    assert_cpn_format(res.text)
    if a.cpn.random:
        assert same_simulation(a, b, steps=300) > 10
    else:
        assert same_reachable_graph(a, b, max_states=1000) > 1


# -- the robot controller ---------------------------------------------------------------------------


def test_the_robot_controller_is_written_with_marked_stand_ins(tmp_path):
    controller = pytest.importorskip("models.controller")
    net = controller.net()
    res = writer.save(net, tmp_path / "controller.cpn")
    text = (tmp_path / "controller.cpn").read_bytes().decode("iso-8859-1")
    assert_cpn_format(text)
    stubs = set(re.findall(r"fun (pystub\d+) .* = raise Fail", text))
    assert res.untranslated and len(stubs) == len(res.untranslated)
    for entry in res.untranslated:  # each names where it is, why, the Python and its stand-in
        name = entry.rsplit("stand-in ", 1)[1]
        assert f"fun {name} " in text and "[" in entry
    back = cpntools.load(tmp_path / "controller.cpn")
    assert [_norm(p.name) for p in back.places] == [_norm(p.name) for p in net.places]
    assert [_norm(t.name) for t in back.transitions] == [_norm(t.name) for t in net.transitions]
    assert _canonical(back, back.initial_state) == _canonical(net, net.initial_state)


# -- inscriptions ---------------------------------------------------------------------------------------


INT, STR, BOOL = colours.INT, colours.string("S"), colours.BOOL
U = colours.enum("U", "p", "q")
PH = colours.index("PH", 1, 4, label="ph")
R = colours.record("R", x=INT, tag=STR)
PKT = colours.union("PKT", Data=colours.product("ND", INT, STR), Ack=INT, Stop=None)


def _one_transition_net(inscription, cs, init, tvars):
    top = cpn.Module("Top")
    src = top.place("Src", cs, init=init)
    dst = top.place("Dst", cs)
    t = top.transition("T", variables=tvars)
    top.arc(src, t, tvars[0])
    top.arc(t, dst, inscription)
    return cpn.Net(top)


@pytest.mark.parametrize("inscription, cs, init", [
    (lambda n: n * 3 - 7 if n > 0 else -n, INT, [-2, 0, 5]),
    (lambda n: ms(n, n + 1) if n % 2 == 0 else empty, INT, [1, 2, 4]),
    (lambda n: n // 3 + n % 3, INT, [-7, 8]),
    (lambda s: s + "!" if len(s) < 3 else s[1:], STR, ["ab", "abcd", ""]),
    (lambda s: f"<{s}>", STR, ["x", 'q"uote']),
    (lambda u: "q" if u == "p" else "p", U, ["p", "q"]),
    (lambda u: ms("p", "q") if u in ("p",) else ms(u), U, ["p", "q"]),
    (lambda ph: PH.succ(ph), PH, [PH(1), PH(4)]),
    (lambda ph: PH(int(ph) - 1) if int(ph) > 1 else PH(4), PH, [PH(1), PH(3)]),
    (lambda r: R(x=r.x + 1, tag=r.tag + "'"), R, [R(x=1, tag="a")]),
    (lambda r: (r[0] * 2, r[1]), R, [R(x=2, tag="b")]),
])
def test_translated_inscriptions_compute_what_the_python_computes(inscription, cs, init):
    x = var({INT: "n", STR: "s", U: "u", PH: "ph", R: "r"}[cs], cs)
    net = _one_transition_net(inscription, cs, init, [x])
    res, back = roundtrip(net)
    assert res.untranslated == [], res.untranslated
    assert same_reachable_graph(net, back) > 1


def test_f_strings_of_negative_ints_are_written_as_python_prints_them():
    n = var("n", INT)
    top = cpn.Module("Top")
    a = top.place("A", INT, init=[-12, 3])
    b = top.place("B", STR)
    t = top.transition("T")
    top.arc(a, t, n)
    top.arc(t, b, lambda n: f"n={n}")
    net = cpn.Net(top)
    res, back = roundtrip(net)
    assert res.untranslated == []
    assert same_reachable_graph(net, back) == 4


def test_union_and_record_patterns_and_constants():
    n, d = var("n", INT), var("d", STR)
    p = var("p", PKT)
    top = cpn.Module("Top")
    a = top.place("A", PKT, init=[PKT.Data((1, "x")), PKT.Ack(2), PKT.Stop])
    b = top.place("B", PKT)
    t1 = top.transition("Data")
    top.arc(a, t1, cpn.Tuple("Data", cpn.Tuple(n, d)))
    top.arc(t1, b, lambda n, d: PKT.Ack(n + len(d)))
    t2 = top.transition("Stop")
    top.arc(a, t2, cpn.Const(PKT.Stop))
    top.arc(t2, b, lambda: PKT.Data((0, "stop")))
    net = cpn.Net(top)
    res, back = roundtrip(net)
    assert "Data(n,d)" in res.text and res.untranslated == []
    assert same_reachable_graph(net, back) > 3


def test_untranslatable_python_is_a_listed_stand_in_that_raises():
    import math

    n = var("n", INT)
    top = cpn.Module("Top")
    a = top.place("A", INT, init=[4])
    b = top.place("B", INT)
    t = top.transition("T", guard=lambda n: math.isqrt(n) > 1)
    top.arc(a, t, n)
    top.arc(t, b, n)
    res, back = roundtrip(cpn.Net(top))
    assert len(res.untranslated) == 1
    entry = res.untranslated[0]
    assert entry.startswith("Top'T, guard: ") and "math.isqrt" in entry and "stand-in pystub1" in entry
    assert "(* Python, not translated into CPN ML" in res.text
    with pytest.raises(cpn.CPNError, match="pystub1: not translated from Python"):
        back.enabled(back.initial_state)


def test_the_translator_refuses_python_that_has_no_faithful_ml():
    tr = Translator({"x": ("x", colours.REAL), "n": ("n", INT), "s": ("s", STR)})
    for fn, why in [(lambda x: x == 1.5, "equality of reals"), (lambda n: n if n else 0, "truth value"),
                    (lambda s: s * 2, "not translated"), (lambda n: str(n), "not translated")]:
        with pytest.raises(Untranslatable, match=why):
            tr.expression(fn, None)


def test_hierarchy_fusion_ports_priorities_time_and_code_segments():
    T = colours.integer("T", 0, 9, timed=True)
    n, m = var("n", T), var("m", INT)
    sub = cpn.Module("Worker")
    inp = sub.place("In", T, port="in")
    out = sub.place("Out", T, port="out")
    shared = sub.place("Count", INT, fusion="counter", init=[0])
    w = sub.transition("Work", delay=lambda n: n + 1, priority=cpn.P_HIGH, code=lambda n: n * 2 % 10,
                       outputs=["m2"], variables=[var("m2", T)])
    sub.arc(inp, w, n)
    sub.arc(w, out, lambda m2: m2, delay=3)
    sub.arc(shared, w, m)
    sub.arc(w, shared, lambda m: m + 1)
    top = cpn.Module("Top")
    a = top.place("A", T, init=cpn.TimedMultiSet([(1, 0), (2, 5)]))
    b = top.place("B", T)
    c = top.place("C", T)
    top.substitute("W1", sub, {"In": a, "Out": b})
    top.substitute("W2", sub, {"In": b, "Out": c})
    top.place("Total", INT, fusion="counter", init=[0])
    net = cpn.Net(top)
    res, back = roundtrip(net)
    assert_cpn_format(res.text)
    assert res.untranslated == []
    assert ">100<" in res.text and "@+" in res.text and "action" in res.text
    assert [_norm(p.name) for p in back.places] == [_norm(p.name) for p in net.places]
    assert same_reachable_graph(net, back) > 5


def test_save_cpn_and_the_command_line(tmp_path, capsys):
    from analysis import cli

    res = cpn.save_cpn(_classic("dining_philosophers:net"), tmp_path / "dp.cpn")
    assert res.path == os.fspath(tmp_path / "dp.cpn")
    out = tmp_path / "sp.cpn"
    assert cli.main(["export", "models.classic.simple_protocol:net", "--format", "cpn", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "every inscription was translated" in printed
    back = cpntools.load(out)
    from analysis import state_space

    assert state_space(back, progress=False).num_nodes == 428
