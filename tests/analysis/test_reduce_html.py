"""The HTML page of a reduced state space's report (symmetry, stubborn sets, the sweep-line).

The page must name the reduction, show the preserved sections with the full
state space's figures where the reduction gives them (symmetry's orbit sizes
summed), mark every refused section as refused with the reason, and never
show a figure that is only true of the reduced graph as if it were the
state space's (the home markings or SCC graph of a stubborn-set graph, a
bare node count without saying it is the reduced graph's).
"""

from __future__ import annotations

import html as _html
import re

import pytest

from analysis import boundedness, liveness, standard_report, state_space
from analysis.report.html import render_html
from models.classic import timed_protocol
from models.classic.philosophers import coloured

SECTIONS = ("statistics", "reduction", "boundedness", "home", "liveness", "fairness")


def _sections(page: str) -> dict[str, str]:
    found = dict(re.findall(r"<section id='(\w+)'><h2>[^<]*</h2>(.*?)</section>", page, flags=re.S))
    return {k: _text(v) for k, v in found.items()}


def _text(fragment: str) -> str:
    fragment = re.sub(r"<(svg|style)\b.*?</\1>", " ", fragment, flags=re.S)
    return re.sub(r"\s+", " ", _html.unescape(re.sub(r"<[^>]+>", " ", fragment))).strip()


def _rows(section_html: str) -> dict[str, str]:
    return {_text(k): _text(v) for k, v in re.findall(r"<tr><th>(.*?)</th><td[^>]*>(.*?)</td></tr>", section_html)}


def _raw_section(page: str, sid: str) -> str:
    return re.search(rf"<section id='{sid}'>(.*?)</section>", page, flags=re.S).group(1)


def _assert_refused(text: str, what: str) -> None:
    assert "refused" in text and "Not preserved by" in text, text
    assert f"explore without reduce= for {what}" in text, text


@pytest.fixture(scope="module")
def symmetry():
    net = coloured(6)
    q = state_space(net, reduce="symmetry")
    rep = standard_report(q, {"deadlock free": "AG not dead", "starts": "initial"})
    return net, q, rep, state_space(net)


@pytest.mark.parametrize("via", ["render_html", "report.html"])
def test_symmetry_page_names_the_reduction_and_gives_the_full_figures(symmetry, via):
    net, q, rep, full = symmetry
    page = render_html(rep, q, drawings=False) if via == "render_html" else rep.html(q, drawings=False)
    assert page.startswith("<!DOCTYPE html>")
    head = _text(re.search(r"<header>(.*?)</header>", page, flags=re.S).group(1))
    assert "reduced by symmetry" in head
    assert f"{q.num_nodes} nodes, {q.num_arcs} arcs in the reduced graph" in head
    assert f"full state space: {full.num_nodes} nodes, {full.num_arcs} arcs" in head
    s = _sections(page)
    assert set(SECTIONS) <= set(s)
    rows = _rows(_raw_section(page, "statistics"))
    assert rows["Nodes (reduced graph)"] == str(q.num_nodes)
    assert rows["Arcs (reduced graph)"] == str(q.num_arcs)
    assert rows["Full state space: nodes (orbit sizes summed)"] == str(full.num_nodes) == "198"
    assert rows["Full state space: arcs (orbit sizes summed)"] == str(full.num_arcs)
    assert "Nodes" not in rows and "SCC nodes" not in rows and "SCC arcs" not in rows
    red = _rows(_raw_section(page, "reduction"))
    assert red["Method"] == "reduced by symmetry" and red["symmetry group"] == "PH: 6 rotations"
    assert "boundedness" in red["Preserves"] and "fairness" not in red["Preserves"]
    # preserved: the full state space's bounds and liveness
    b = boundedness(full)
    bounds = _raw_section(page, "boundedness")
    for name, (up, low) in b.integer.items():
        assert re.search(rf"<code>{re.escape(_html.escape(name, quote=True))}</code></td><td class='num'>{up}</td>"
                         rf"<td class='num'>{low}</td>", bounds), name
    assert "refused" not in s["boundedness"]
    lv = liveness(full)
    assert f"Dead markings: 1 representatives of orbits ({len(lv.dead_markings)} in the full state space)" \
        in s["liveness"]
    assert "refused" not in s["liveness"]
    # not preserved: refused, with the reason, and no figure
    _assert_refused(s["home"], "the home markings")
    _assert_refused(s["fairness"], "fairness")
    assert "Home markings" not in s["home"] and "Transition instance" not in s["fairness"]
    # formulas: the preserved one answered, the refused one listed as refused with its reason
    props = _text(_raw_section(page, "properties"))
    assert "deadlock free fails" in props
    assert "refused starts: initial Not checked:" in props and "initial" in props


def test_stubborn_page_refuses_all_but_the_dead_markings():
    net = coloured(6)
    ss = state_space(net, reduce="stubborn")
    full = state_space(net)
    page = render_html(standard_report(ss, ["AG not dead", 'AG EF marked("Eat")']), ss)   # drawings on
    s = _sections(page)
    head = _text(re.search(r"<header>(.*?)</header>", page, flags=re.S).group(1))
    assert "reduced by stubborn sets" in head and f"{ss.num_nodes} nodes, {ss.num_arcs} arcs in the reduced graph" \
        in head
    rows = _rows(_raw_section(page, "statistics"))
    assert rows["Nodes (reduced graph)"] == str(ss.num_nodes) and "Nodes" not in rows
    # the reduced graph's SCC graph describes nothing the reduction keeps: neither counted nor drawn
    assert "SCC" not in s["statistics"] and "Terminal components" not in page
    for sid, what in [("boundedness", "boundedness"), ("home", "the home markings"), ("fairness", "fairness")]:
        _assert_refused(s[sid], what)
    assert "Best integer" not in s["boundedness"] and "Integer bounds" not in s["boundedness"]
    assert "Home markings" not in s["home"]
    live = s["liveness"]
    _assert_refused(live, "the dead transition instances")
    _assert_refused(live, "the live transition instances")
    (dead,) = ss.dead_markings()
    assert {ss.state(dead)} == {full.state(n) for n in full.dead_markings()}
    assert f"Dead markings (1), those of the full state space, numbered as in the reduced graph {dead}" in live
    props = _text(_raw_section(page, "properties"))
    assert "AG not dead" in props and "fails" in props
    assert 'refused AG EF marked("Eat") Not checked: stubborn sets for deadlocks keep only the dead markings' in props


def test_sweep_page_gives_bounds_and_dead_markings_and_refuses_the_rest():
    tp = timed_protocol.net(packets=("a",), net_delay=(25, 26), success=10)
    sw = state_space(tp, reduce="sweep")
    full = state_space(tp)
    page = standard_report(sw, ["AG not dead"]).html(sw)
    s = _sections(page)
    head = _text(re.search(r"<header>(.*?)</header>", page, flags=re.S).group(1))
    assert "reduced by the sweep-line" in head and f"{sw.num_nodes} nodes, {sw.num_arcs} arcs swept" in head
    rows = _rows(_raw_section(page, "statistics"))
    assert rows["Nodes (states swept)"] == str(full.num_nodes) and rows["Peak states stored"] == str(sw.peak_stored)
    b = boundedness(full)
    bounds = _raw_section(page, "boundedness")
    for name, (up, low) in b.integer.items():
        assert re.search(rf"<code>{re.escape(_html.escape(name, quote=True))}</code></td><td class='num'>{up}</td>"
                         rf"<td class='num'>{low}</td>", bounds), name
    n_dead = len(full.dead_markings())
    assert f"Dead markings ({n_dead}), numbered in the order the sweep found them" in s["liveness"]
    for sid, what in [("home", "the home markings"), ("fairness", "fairness")]:
        _assert_refused(s[sid], what)
    _assert_refused(s["liveness"], "the dead transition instances")
    _assert_refused(s["liveness"], "the live transition instances")
    props = _text(_raw_section(page, "properties"))
    assert "refused AG not dead Not checked: by the sweep-line" in props and "holds" not in props and "fails" not in props


def test_cli_report_reduce_html(tmp_path):
    from analysis.cli import main

    out = tmp_path / "r.html"
    code = main(["report", "models.classic.philosophers:coloured", "--param", "n=5", "--reduce", "symmetry",
                 "--format", "html", "--out", str(out), "--no-progress"])
    assert code == 0
    s = _sections(out.read_text())
    assert "reduced by symmetry" in s["reduction"]
    _assert_refused(s["fairness"], "fairness")
