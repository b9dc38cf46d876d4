"""networkx and DOT exports (analysis.report.export) and drawings (analysis.report.draw)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest

import cpn
from analysis.report import draw
from analysis.report.draw import (
    DrawingError,
    SVGDisplay,
    callable_text,
    inscription_text,
    net_dot,
    net_svg,
    scc_svg,
    show_net,
    state_space_svg,
)
from analysis.report.export import scc_to_dot, scc_to_networkx, to_dot, to_networkx
from analysis.explore.scc import scc_graph
from analysis.explore import state_space

needs_dot = pytest.mark.skipif(not draw.dot_available(),
                               reason="neither Graphviz 'dot' nor graphviz-pure (pip install graphviz-pure) is installed")


def philosophers(n=3):
    PH = cpn.colours.index("PH", 1, n)
    p = cpn.var("p", PH)
    top = cpn.Module("Phil")
    think = top.place("Think", PH, init=PH.all())
    eat = top.place("Eat", PH)
    sticks = top.place("Sticks", PH, init=PH.all())
    take, put = top.transition("Take", guard=lambda p: p != 0), top.transition("Put")
    top.arc(think, take, p); top.arc(take, eat, p)
    top.arc(sticks, take, lambda p: cpn.ms(p, PH.succ(p)))
    top.arc(eat, put, p); top.arc(put, think, p)
    top.arc(put, sticks, lambda p: cpn.ms(p, PH.succ(p)))
    return cpn.Net(top)


def hierarchical():
    PH = cpn.colours.index("PH", 1, 2)
    p = cpn.var("p", PH)
    sub = cpn.Module("Stage")
    i = sub.place("In", PH, port="in")
    o = sub.place("Out", PH, port="out")
    log = sub.place("Log", cpn.UNIT, fusion="Log")
    t = sub.transition("Work")
    sub.arc(i, t, p); sub.arc(t, o, p); sub.arc(t, log, None)
    top = cpn.Module("Line")
    a = top.place("Raw", PH, init=PH.all())
    m = top.place("Half", PH)
    b = top.place("Done", PH)
    g = top.place("Gate", cpn.UNIT, init=[()])
    top.substitute("First", sub, {"In": a, "Out": m})
    top.substitute("Second", sub, {"In": m, "Out": b})
    chk = top.transition("Check")
    top.arc(g, chk, None, both=True)
    top.arc(b, chk, 2 * p)
    top.inhibitor(a, chk)
    top.reset(m, chk)
    return cpn.Net(top)


def test_networkx_counts_and_attributes():
    ss = state_space(philosophers())
    g = to_networkx(ss)
    assert g.number_of_nodes() == ss.num_nodes
    assert g.number_of_edges() == ss.num_arcs
    assert g.nodes[1]["initial"] and "Phil'Think 1: 1`ph(1)++1`ph(2)++1`ph(3)" in g.nodes[1]["marking"]
    src, dst, be = ss.arc(1)
    data = g.get_edge_data(src, dst)[1]
    assert data["transition"] == "Phil'Take 1" and data["binding"] == ss.net.format_binding(be)
    assert not any(d for _, d in g.nodes(data="dead"))


def test_networkx_keeps_parallel_arcs_and_dead_nodes():
    top = cpn.Module("Par")
    B = cpn.colours.index("B", 1, 2)
    x = cpn.var("x", B)
    a = top.place("A", cpn.UNIT, init=[()])
    c = top.place("C", cpn.UNIT)
    t = top.transition("T", guard=lambda x: True, variables=[x])  # two bindings, one successor: two arcs
    top.arc(a, t, None); top.arc(t, c, None)
    ss = state_space(cpn.Net(top))
    assert (ss.num_nodes, ss.num_arcs) == (2, 2)
    g = to_networkx(ss)
    assert g.number_of_edges() == 2 and g.number_of_edges(1, 2) == 2
    assert g.nodes[2]["dead"]


def test_scc_networkx():
    ss = state_space(philosophers())
    scc = scc_graph(ss)
    g = scc_to_networkx(scc)
    assert g.number_of_nodes() == scc.num_nodes and g.number_of_edges() == scc.num_arcs
    assert sum(d for _, d in g.nodes(data="size")) == ss.num_nodes


def test_dot_text():
    ss = state_space(philosophers())
    text = to_dot(ss)
    assert text.count(" -> ") == ss.num_arcs
    assert all(f"  n{n} [" in text for n in ss.nodes())
    small = to_dot(ss, max_nodes=2)
    assert "more nodes not drawn" in small and "n3 [" not in small
    assert scc_to_dot(scc_graph(ss)).startswith('digraph "SCC graph"')


def test_inscription_and_callable_texts():
    PH = cpn.colours.index("PH", 1, 3)
    p = cpn.var("p", PH)
    assert inscription_text(p) == "p"
    assert inscription_text(2 * p + (p, 1)) == "2`p ++ (p,1)"
    assert inscription_text(cpn.ms(PH(1), PH(1)), PH.show) == "2`ph(1)"
    assert callable_text(lambda p: cpn.ms(PH.succ(p))) == "cpn.ms(PH.succ(p))"

    def bump(n):
        """Docstrings are skipped."""
        return n + 1

    def complex_(n):
        k = n * 2
        return k

    assert callable_text(bump) == "n + 1"
    assert callable_text(complex_) == "complex_(n)"
    assert callable_text(len) == "len(obj)"


def test_net_dot_structure():
    net = hierarchical()
    d = net_dot(net)
    assert 'subgraph "cluster_Stage_1"' in d and 'subgraph "cluster_Stage_2"' in d and "via Line'First" in d
    assert "dir=both" in d and "arrowhead=odot" in d and 'label="reset"' in d and "2`p" in d
    assert "1`ph(1)++1`ph(2)" in d  # the initial marking


@needs_dot
def test_net_svg_is_xml_with_place_names():
    net = philosophers()
    svg = net_svg(net)
    root = ET.fromstring(svg)
    assert root.tag.endswith("svg")
    for name in ("Think", "Eat", "Sticks", "Take", "Put"):
        assert name in svg
    s1 = net.fire(net.initial_state, net.enabled(net.initial_state)[0])
    assert "1`ph(1)" in net_svg(net, s1)
    ET.fromstring(net_svg(hierarchical()))
    ss = state_space(net)
    ET.fromstring(state_space_svg(ss))
    ET.fromstring(scc_svg(scc_graph(ss)))
    shown = show_net(net)
    assert isinstance(shown, SVGDisplay) and shown._repr_svg_() == shown.svg


def test_missing_renderer_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(draw.shutil, "which", lambda name, path=None: None)
    assert draw.renderer() is None and not draw.dot_available()
    with pytest.raises(DrawingError, match="neither Graphviz's 'dot' program nor 'graphviz-pure' is on the PATH; "
                                           "pip install graphviz-pure"):
        net_svg(philosophers())
    with pytest.raises(RuntimeError):
        state_space_svg(state_space(philosophers()))


@pytest.mark.skipif(draw._beside_python("graphviz-pure") is None and draw.shutil.which("graphviz-pure") is None,
                    reason="graphviz-pure (a dependency: pip install -e .) is not installed")
def test_graphviz_pure_draws_when_dot_is_missing(monkeypatch):
    real = draw.shutil.which
    monkeypatch.setattr(draw.shutil, "which", lambda name, path=None: None if name == "dot" else real(name, path=path))
    assert draw.renderer().endswith("graphviz-pure")
    net = philosophers()
    for svg in (net_svg(net), net_svg(hierarchical()), state_space_svg(state_space(net)),
                scc_svg(scc_graph(state_space(net)))):
        root = ET.fromstring(svg)
        assert root.tag.endswith("svg") and "graphviz-pure" in svg
    assert "Think" in net_svg(net)


# --------------------------------------------------------------------------- one drawing per page
def test_module_dot_draws_one_page_with_substitution_boxes_and_ports():
    from cpn.errors import UnknownElementError

    net = hierarchical()
    assert draw.module_instances(net) == [("Line", 1), ("Stage", 1), ("Stage", 2)]
    top = draw.module_dot(net, "Line")
    assert top.count("peripheries=2") == 2                       # First and Second
    assert 'URL="#page-Stage-1"' in top and 'URL="#page-Stage-2"' in top
    assert "Check" in top and "Work" not in top                  # only this page's transitions
    stage2 = draw.module_dot(net, "Stage", 2)
    assert "Work" in stage2 and "[In]" in stage2 and "[Out]" in stage2 and "[fusion Log]" in stage2
    assert "via Line'Second" in stage2
    with pytest.raises(UnknownElementError, match=r"no instance 3 of module 'Stage'; its module instances: "
                                                  r"Line \(instance 1\), Stage \(instance 1\), Stage \(instance 2\)"):
        draw.module_dot(net, "Stage", 3)


def test_the_controller_is_drawn_page_by_page_with_links():
    from analysis.report.html import render_html
    from analysis.report import standard_report
    from models.controller import MODULES, net as controller

    n = controller()
    pages = draw.module_instances(n)
    assert [m for m, _ in pages] == ["Top", *MODULES]
    top = draw.module_dot(n, "Top")
    assert top.count("peripheries=2") == len(MODULES)
    for m in MODULES:
        assert f'URL="#{draw.page_anchor(m, 1)}"' in top
        page = draw.module_dot(n, m)
        ours = [t.name.split("'")[1].rsplit(" ", 1)[0] for t in n.transitions if t.name.startswith(m + "'")]
        assert ours and all(f'label="{t}' in page for t in ours)
    if draw.dot_available():
        svg = draw.module_svg(n, "Top")
        assert ET.fromstring(svg).tag.endswith("svg") and svg.count('href="#page-') == len(MODULES)
        ss = state_space(n)
        html = render_html(standard_report(ss), ss)
        assert html.count("<div class='page' id='page-") == len(pages)
        assert "onclick=\"this.classList.toggle('zoom')\"" in html


def test_small_hierarchical_net_keeps_the_flat_drawing(monkeypatch):
    from analysis.report.html import render_html
    from analysis.report import standard_report

    calls = []
    monkeypatch.setattr(draw, "net_svg", lambda net, state=None: calls.append(net) or "<svg></svg>")
    ss = state_space(hierarchical())
    page = render_html(standard_report(ss), ss)
    assert calls and "class='page'" not in page
