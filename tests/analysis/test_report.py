"""The standard report (analysis.report) and its renderings (text, JSON)."""

from __future__ import annotations

import json

import pytest

import cpn
import analysis
from analysis import render_json, render_text, report_dict, standard_report, state_space
from analysis.report.sections import boundedness, fairness, home_properties, liveness


def graph_net(transitions: dict[str, dict[int, int]], n: int, start: int = 0) -> cpn.Net:
    """A net whose state space is a given graph: a token on place 'At' names the
    node; transition T moves it from a to b for each a -> b in transitions[T]."""
    node = cpn.colours.integer("Node", 0, n - 1)
    x = cpn.var("x", node)
    top = cpn.Module("G")
    at = top.place("At", node, init=[start])
    for name, moves in transitions.items():
        t = top.transition(name, guard=lambda x, m=moves: x in m)
        top.arc(at, t, x)
        top.arc(t, at, lambda x, m=moves: m[x])
    return cpn.Net(top)


def verdicts(net: cpn.Net) -> dict[str, str]:
    return {k.split("'")[1].rsplit(" ", 1)[0]: v for k, v in fairness(state_space(net)).per_transition.items()}


def test_fairness_levels():
    # 0 -X-> 1, 1 <-> 2 by Y, Z: X is never enabled on the cycle: fair, not impartial
    v = verdicts(graph_net({"X": {0: 1}, "Y": {1: 2}, "Z": {2: 1}}, 3))
    assert v["X"] == "Fair" and v["Y"] == "Impartial" and v["Z"] == "Impartial"
    # 0 <-> 1 by Y, Z; X enabled in 0 only (0 -X-> 2, dead): enabled infinitely often but
    # not continuously on the cycle: just, not fair
    v = verdicts(graph_net({"X": {0: 2}, "Y": {0: 1}, "Z": {1: 0}}, 3))
    assert v["X"] == "Just"
    # X enabled in 0 and 1, both on a Y/Z cycle: no fairness
    v = verdicts(graph_net({"X": {0: 2, 1: 2}, "Y": {0: 1}, "Z": {1: 0}}, 3))
    assert v["X"] == "No Fairness"
    # a self-loop by Y is a cycle without X
    v = verdicts(graph_net({"X": {0: 1}, "Y": {0: 0}}, 2))
    assert v["X"] == "No Fairness" and v["Y"] == "Impartial"


def test_no_infinite_sequences_one_result_in_every_format():
    from analysis.report.html import render_html

    ss = state_space(graph_net({"X": {0: 1}, "Y": {1: 2}}, 3))
    f = fairness(ss)
    assert not f.infinite_sequences and f.per_transition == {}
    assert f.verdict("G'X 1") == "Impartial"                        # vacuously, by the definition
    report = standard_report(ss)
    text = render_text(report).split(" Fairness Properties\n")[1]
    assert "No infinite occurrence sequences." in text and "Impartial" not in text
    d = report_dict(report)["fairness"]
    assert d == {"transitions": {}, "infinite_sequences": False}
    page = render_html(report, ss, drawings=False)
    fair = page.split("<section id='fairness'>")[1].split("</section>")[0]
    assert "No infinite occurrence sequences." in fair and "<td>Impartial</td>" not in fair
    # a cyclic space: every format lists the same verdicts
    ss = state_space(graph_net({"X": {0: 1}, "Y": {1: 2}, "Z": {2: 1}}, 3))
    report = standard_report(ss)
    per = report.fairness.per_transition
    assert report_dict(report)["fairness"]["transitions"] == per
    page = render_html(report, ss, drawings=False)
    text = render_text(report)
    for t, v in per.items():
        assert f"<td><code>{t.replace(chr(39), '&#x27;')}</code></td><td>{v}</td>" in page
        assert any(line.startswith(f"     {t}") and line.endswith(v) for line in text.splitlines())


@pytest.mark.parametrize("seed", range(40))
def test_machine_code_fairness_agrees_with_the_numpy_version(seed):
    # random graphs of 3 transitions over 12 nodes: chains, cycles, self-loops, trivial SCCs
    import random

    from analysis.report.sections import _fairness_numpy

    rng = random.Random(seed)
    moves = {name: {a: rng.randrange(12) for a in rng.sample(range(12), rng.randint(1, 8))} for name in "XYZ"}
    ss = state_space(graph_net(moves, 12))
    assert fairness(ss) == _fairness_numpy(ss)


def test_liveness_and_home_with_two_terminal_sccs():
    # 0 -> 1 <-> 2 (Y, Z) and 0 -> 3 <-> 4 (Y, W): two terminal SCCs
    net = graph_net({"A": {0: 1}, "B": {0: 3}, "Y": {1: 2, 3: 4}, "Z": {2: 1}, "W": {4: 3}, "D": {5: 5}}, 6)
    ss = state_space(net)
    lv = liveness(ss)
    names = {n.split("'")[1].rsplit(" ", 1)[0] for n in lv.live_transitions}
    assert names == {"Y"}  # Y is inside both terminal SCCs; Z and W in one each
    assert [n.split("'")[1] for n in lv.dead_transitions] == ["D 1"]
    assert lv.dead_markings == ()
    assert home_properties(ss).home_markings == ()


def test_liveness_counts_terminal_components_the_same_both_ways(monkeypatch):
    # the boolean table of (terminal component, transition) and the sorting fallback agree
    from analysis.report import sections

    net = graph_net({"A": {0: 1}, "B": {0: 3}, "Y": {1: 2, 3: 4}, "Z": {2: 1}, "W": {4: 3}, "D": {5: 5}}, 6)
    ss = state_space(net)
    table = liveness(ss)
    monkeypatch.setattr(sections, "_SEEN_CELLS", 0)
    ss = state_space(net)
    assert liveness(ss) == table and len(table.live_transitions) == 1


def test_a_dead_terminal_node_makes_nothing_live():
    ss = state_space(graph_net({"A": {0: 1}, "B": {1: 0}, "C": {0: 2}}, 3))
    assert liveness(ss).live_transitions == ()
    assert home_properties(ss).home_markings == (ss.dead_markings()[0],)


def phil(n: int) -> cpn.Net:
    ph = cpn.colours.index("PH", 1, n)
    p = cpn.var("p", ph)
    top = cpn.Module("Phil")
    think = top.place("Think", ph, init=ph.all())
    eat = top.place("Eat", ph)
    fork = top.place("Fork", ph, init=ph.all())
    take = top.transition("Take")
    top.arc(think, take, p); top.arc(fork, take, lambda p: cpn.ms(p, ph.succ(p))); top.arc(take, eat, p)  # noqa: E702
    put = top.transition("Put")
    top.arc(eat, put, p); top.arc(put, think, p); top.arc(put, fork, lambda p: cpn.ms(p, ph.succ(p)))  # noqa: E702
    return cpn.Net(top)


def test_boundedness_of_philosophers():
    ss = state_space(phil(5))
    b = boundedness(ss)
    assert b.integer == {"Phil'Eat 1": (2, 0), "Phil'Fork 1": (5, 1), "Phil'Think 1": (5, 3)}
    ph = ss.net.place("Eat").colour_set
    assert b.upper_multiset["Phil'Eat 1"] == cpn.MultiSet(list(ph.all()))
    assert b.lower_multiset["Phil'Think 1"] == cpn.MultiSet()
    assert b.upper_multiset_text["Phil'Eat 1"] == "1`ph(1)++1`ph(2)++1`ph(3)++1`ph(4)++1`ph(5)"
    assert b.lower_multiset_text["Phil'Eat 1"] == "empty"
    assert b.max_tokens_in_place == 1 and b.max_tokens_per_marking == 10


def test_report_is_frozen_and_complete():
    r = standard_report(state_space(phil(5)))
    assert (r.statistics.nodes, r.statistics.arcs, r.statistics.scc_nodes, r.statistics.scc_arcs) == (11, 30, 1, 0)
    assert r.home.all_nodes and r.liveness.live_transitions == ("Phil'Put 1", "Phil'Take 1")
    with pytest.raises(AttributeError):
        r.net_name = "x"  # type: ignore[misc]


def test_text_layout_has_cpn_tools_sections():
    text = render_text(standard_report(state_space(phil(5))), generated="today")
    for head in ("CPN Tools state space report for:", " Statistics", "  State Space", "     Nodes:  11",
                 "     Arcs:   30", "     Status: Full", "  Scc Graph", " Boundedness Properties",
                 "  Best Integer Bounds", "Upper      Lower", "  Best Upper Multi-set Bounds",
                 "  Best Lower Multi-set Bounds", " Home Properties", "  Home Markings\n     All",
                 " Liveness Properties", "  Dead Markings\n     None", "  Dead Transition Instances\n     None",
                 "  Live Transition Instances\n     All", " Fairness Properties",
                 "     Phil'Put 1         Impartial"):
        assert head in text, head
    assert "     Phil'Eat 1             2          0" in text
    assert "1`ph(1)++\n1`ph(2)++" in text


def test_partial_status_is_reported():
    r = standard_report(state_space(phil(5), max_nodes=3))
    assert r.statistics.status == "Partial" and r.statistics.stop_reason == "max_nodes"
    assert "Status: Partial (max_nodes)" in render_text(r)


def test_json_schema():
    d = json.loads(render_json(standard_report(state_space(phil(5)))))
    assert set(d) == {"schema", "net", "statistics", "boundedness", "home", "liveness", "fairness"}
    assert {"nodes", "arcs", "status", "seconds", "scc_nodes", "scc_arcs"} <= set(d["statistics"])
    assert d["statistics"]["nodes"] == 11
    assert d["boundedness"]["max_tokens_in_place"] == 1 and d["boundedness"]["max_tokens_per_marking"] == 10
    assert d["boundedness"]["places"]["Phil'Eat 1"] == {
        "upper": 2, "lower": 0, "upper_multiset": "1`ph(1)++1`ph(2)++1`ph(3)++1`ph(4)++1`ph(5)",
        "lower_multiset": "empty"}
    assert d["liveness"]["dead_markings"] == [] and d["home"]["all"] is True
    assert d["fairness"]["transitions"] == {"Phil'Put 1": "Impartial", "Phil'Take 1": "Impartial"}


def test_json_with_properties():
    class Result:  # the shape of analysis.logic.ctl results
        formula = "AG true"
        holds = False
        kind = "counterexample"
        nodes = [1, 2]
        path: list = []

    ss = state_space(phil(5))
    d = json.loads(render_json(standard_report(ss, [Result()])))
    assert d["properties"] == [{"name": None, "formula": "AG true", "holds": False, "partial": False,
                                "instance": None, "decisions": [], "witness": None,
                                "counterexample": [1, 2], "path": []}]


def _named_results(ss):
    return {"no deadlock": "AG not dead",
            "each eats": "forall p in PH: EF count(\"Phil'Eat 1\", p) = 1",
            "never two": "forall p in PH: AG count(\"Phil'Eat 1\", p) + tokens(\"Phil'Eat 1\") <= 2"}


def test_property_names_and_deciding_values_in_every_format():
    from analysis.report.html import render_html

    ss = state_space(phil(5))
    report = standard_report(ss, _named_results(ss))      # a mapping: checked here, under its names
    names = [r.name for r in report.properties]
    assert names == ["no deadlock", "each eats", "never two"]
    holds = {r.name: r.holds for r in report.properties}
    assert holds == {"no deadlock": True, "each eats": True, "never two": False}
    failing = report.properties[2]
    assert failing.instance == {"p": ss.net.place("Phil'Eat 1").colour_set(1)}

    text = render_text(report, generated="now")
    props = text.split(" Properties\n")[-1]
    for name in names:
        assert f"     {name}" in props
    assert "fails for p = ph(1): AG" in props and "counterexample: nodes 1 ->" in props

    d = report_dict(report)
    assert [p["name"] for p in d["properties"]] == names
    bad = d["properties"][2]
    assert bad["holds"] is False and bad["instance"] == {"p": 1}
    assert bad["decisions"][0]["text"] == "p = ph(1)" and bad["decisions"][0]["holds"] is False
    assert json.loads(render_json(report))["properties"][0]["name"] == "no deadlock"

    page = render_html(report, ss, drawings=False)
    for name in names:
        assert page.count(f"<b>{name}</b>") == 1
    assert "fails for p = ph(1)" in page


def test_html_lists_each_property_once_when_also_passed_separately():
    from analysis.logic.ctl import check
    from analysis.report.html import render_html

    ss = state_space(phil(5))
    results = [check(ss, "AG not dead", name="no deadlock"), check(ss, "EF dead")]
    report = standard_report(ss, results)
    page = render_html(report, ss, properties=results, drawings=False)
    assert page.count("class='prop'") == 2
    page = render_html(report, ss, properties={"no deadlock": "AG not dead", "extra": "AG true"}, drawings=False)
    assert page.count("class='prop'") == 3 and page.count("<b>no deadlock</b>") == 1


def test_report_methods_and_print():
    ss = state_space(phil(5))
    report = standard_report(ss)
    assert report.text(generated="x") == render_text(report, generated="x")
    assert str(report).startswith("CPN Tools state space report for:")
    assert json.loads(report.json()) == report_dict(report) == report.to_dict()
    assert report.html(ss, drawings=False).startswith("<!DOCTYPE html>")


def test_public_names():
    documented = {
        "state_space", "StateSpace", "scc_graph", "SCCGraph", "standard_report", "StandardReport",
        "statistics", "boundedness", "home_properties", "liveness", "fairness", "Statistics",
        "Boundedness", "HomeProperties", "LivenessProperties", "FairnessProperties", "render_text",
        "render_json", "report_dict", "reachable", "search_nodes", "search_arcs", "upper_integer_bound",
        "lower_integer_bound", "upper_multiset_bound", "lower_multiset_bound", "home_markings",
        "is_home_marking", "dead_markings", "shortest_path", "nodes_in_path", "replay", "NoPathError",
    }
    assert set(analysis.__all__) >= documented
    for name in analysis.__all__:
        assert hasattr(analysis, name), name


def test_dead_markings_with_their_markings_and_long_lists_summarised():
    from analysis.report.html import render_html
    from analysis.report.sections import DEAD_MARKINGS_SHOWN

    # node 0 fans out to 30 dead nodes 1..30
    ss = state_space(graph_net({f"T{i}": {0: i} for i in range(1, 31)}, 31))
    report = standard_report(ss)
    dead = list(report.liveness.dead_markings)
    assert len(dead) == 30 and len(report.liveness.dead_marking_texts) == DEAD_MARKINGS_SHOWN
    first = dead[0]
    at = ss.state(first).marking[0]
    assert report.liveness.dead_marking_texts[first] == (("G'At 1", at.text(ss.net.places[0].colour_set.show)),)
    text = render_text(report)
    section = text.split("  Dead Markings\n")[1].split("Dead Transition")[0]
    assert "(30 dead markings; the first 20 shown, the JSON report lists them all)" in section
    assert section.count("Dead marking ") == 3 and f"Dead marking {first}:\n       G'At 1: " in section
    assert "(27 more dead markings not shown: cpn report --show dead prints them all)" in section
    d = report_dict(report)["liveness"]
    assert d["dead_markings"] == dead and len(d["dead_marking_markings"]) == DEAD_MARKINGS_SHOWN
    assert d["dead_marking_markings"][str(first)] == {"G'At 1": at.text(ss.net.places[0].colour_set.show)}
    page = render_html(report, ss, drawings=False)
    assert page.count("<details><summary>dead marking ") == DEAD_MARKINGS_SHOWN
    assert "--show dead</code> prints them all" in page
