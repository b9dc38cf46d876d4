"""The self-contained HTML report (analysis.report.html)."""

from __future__ import annotations

import html
import re
import xml.etree.ElementTree as ET
from html.parser import HTMLParser

import pytest

import cpn
from analysis.report import draw
from analysis.logic.ctl import check
from analysis.report.html import bounds_chart_svg, render_html, write_html
from analysis.report.render_json import report_dict
from analysis.report import standard_report
from analysis.explore import state_space

SECTIONS = ("Statistics", "Boundedness Properties", "Home Properties", "Liveness Properties",
            "Fairness Properties")


def ring_ss():
    """Philosophers with a deadlock: each takes the left chopstick, then the right."""
    PH = cpn.colours.index("PH", 1, 2)
    p = cpn.var("p", PH)
    top = cpn.Module("Ring")
    think = top.place("Think", PH, init=PH.all())
    left = top.place("HasLeft", PH)
    eat = top.place("Eat", PH)
    sticks = top.place("Sticks", PH, init=PH.all())
    t1, t2, t3 = top.transition("TakeLeft"), top.transition("TakeRight"), top.transition("Put")
    top.arc(think, t1, p); top.arc(sticks, t1, p); top.arc(t1, left, p)
    top.arc(left, t2, p); top.arc(sticks, t2, lambda p: PH.succ(p)); top.arc(t2, eat, p)
    top.arc(eat, t3, p); top.arc(t3, think, p); top.arc(t3, sticks, lambda p: cpn.ms(p, PH.succ(p)))
    return state_space(cpn.Net(top))


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags = []
        self.urls = []
        self.stack = []
        self.errors = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        for k, v in attrs:
            if k in ("src", "href", "xlink:href") and v:
                self.urls.append(v)
        if tag not in ("meta", "br", "img", "input", "link", "path", "polygon", "ellipse", "polyline",
                       "rect", "line", "use", "circle"):
            self.stack.append(tag)

    def handle_startendtag(self, tag, attrs):
        self.tags.append(tag)
        for k, v in attrs:
            if k in ("src", "href", "xlink:href") and v:
                self.urls.append(v)

    def handle_endtag(self, tag):
        if tag in ("path", "polygon", "ellipse", "polyline", "rect", "line", "use", "circle"):
            return
        if self.stack and self.stack[-1] == tag:
            self.stack.pop()
        else:
            self.errors.append(tag)


def parse_page(page):
    c = _Collect()
    c.feed(page)
    c.close()
    return c


@pytest.fixture(scope="module")
def page_and_ss():
    ss = ring_ss()
    rep = standard_report(ss)
    page = render_html(rep, ss, properties={
        "no deadlock": "AG not dead",
        "can eat": 'EF marked("Eat")',
        "eating ends": 'AG (marked("Eat") -> AF not marked("Eat"))',
        "typo": 'EF marked("Eats")',
    }, title="Ring <test>")
    return page, ss


def test_sections_and_structure(page_and_ss):
    page, ss = page_and_ss
    for s in SECTIONS + ("CTL Properties",):
        assert f"<h2>{s}</h2>" in page
    c = parse_page(page)
    assert not c.errors and not c.stack, (c.errors, c.stack[-5:])
    assert "Ring &lt;test&gt;" in page  # escaped title


def test_self_contained(page_and_ss):
    page, _ = page_and_ss
    c = parse_page(page)
    assert all(u.startswith("#") for u in c.urls), c.urls
    assert not re.search(r"""(src|href)\s*=\s*["']?https?:""", page)
    assert "<link" not in page and "<script" not in page


def test_properties_with_paths(page_and_ss):
    page, ss = page_and_ss
    r = check(ss, "AG not dead")
    assert not r
    assert "no deadlock" in page and "counterexample" in page
    for be in r.path:
        assert html.escape(ss.net.format_binding(be)) in page
    assert "witness" in page
    assert "UnknownElementError" in page or "CTLNameError" in page  # a bad formula shows its error
    assert "dead marking" in page


@pytest.mark.skipif(not draw.dot_available(), reason="neither Graphviz 'dot' nor graphviz-pure is installed")
def test_drawings_inline(page_and_ss):
    page, _ = page_and_ss
    assert page.count("<svg") >= 3  # net, SCC graph, bounds chart
    assert "Think" in page and "<?xml" not in page and "<!DOCTYPE svg" not in page


def test_degrades_without_dot(monkeypatch):
    monkeypatch.setattr(draw.shutil, "which", lambda name, path=None: None)
    ss = ring_ss()
    page = render_html(standard_report(ss), ss)
    assert "is not drawn" in page and "pip install graphviz-pure" in page
    for s in SECTIONS:
        assert f"<h2>{s}</h2>" in page
    assert page.count("<svg") == 1  # only the bounds chart


def test_dict_report_and_checked_results(tmp_path):
    ss = ring_ss()
    d = report_dict(standard_report(ss))
    r = check(ss, 'EF marked("Eat")')
    page = render_html(d, ss, properties=[r, "AG EF initial"], drawings=False)
    for s in SECTIONS:
        assert f"<h2>{s}</h2>" in page
    assert "EF marked(&quot;Eat&quot;)" in page
    out = tmp_path / "r.html"
    write_html(str(out), standard_report(ss), ss, drawings=False)
    with pytest.raises(TypeError, match="needs a report"):
        render_html(None, ss)
    assert "<h2>Liveness Properties</h2>" in out.read_text()


def test_partial_space_is_marked():
    ss = state_space(ring_ss().net, max_nodes=2)
    page = render_html(standard_report(ss), ss, drawings=False)
    assert "Partial" in page and "explored part" in page


def test_bounds_chart_is_svg():
    svg = bounds_chart_svg({"Top'A 1": {"upper": 3, "lower": 1}, "Top'B 1": {"upper": 0, "lower": 0}})
    root = ET.fromstring(svg)
    assert root.tag.endswith("svg") and "Top'A 1" in svg
