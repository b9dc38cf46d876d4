"""A self-contained HTML state-space report.

:func:`render_html` produces one HTML document with no external assets
(inline CSS, inline SVG): the net drawn by Graphviz, CPN Tools' five report
sections as tables, the SCC graph when it is small, a chart of the integer
bounds (matplotlib, rendered without pyplot) and the checked CTL properties
with their witness or counterexample paths.  A hierarchical net with more than
:data:`FLAT_DRAWING_LIMIT` place and transition instances is drawn page by
page (one drawing per module instance, substitution transitions linking to
their pages); a click switches a drawing between page width and full size.
When neither Graphviz's ``dot`` nor ``graphviz-pure`` is installed the
drawings are replaced by a note; everything else is still there.

>>> import cpn
>>> from analysis.explore import state_space
>>> from analysis.report import standard_report
>>> top = cpn.Module("M")
>>> a = top.place("A", cpn.UNIT, init=[()]); b = top.place("B", cpn.UNIT)
>>> t = top.transition("T"); _ = top.arc(a, t, None); _ = top.arc(t, b, None)
>>> ss = state_space(cpn.Net(top))
>>> page = render_html(standard_report(ss), ss, properties={"no deadlock": "AG not dead"}, drawings=False)
>>> page.startswith("<!DOCTYPE html>"), "Liveness Properties" in page, "counterexample" in page
(True, True, True)
"""

from __future__ import annotations

import html as _html
import io
import re
from collections.abc import Mapping, Sequence
from datetime import datetime, timezone
from typing import Any

__all__ = ["render_html", "bounds_chart_svg", "write_html"]

_LIST_LIMIT = 50
_PATH_LIMIT = 200

_CSS = """
:root { --fg:#1d2733; --muted:#5b6b7c; --line:#d7dee6; --ok:#1f7a3a; --bad:#b3261e; --accent:#2f5b8f; }
* { box-sizing: border-box; }
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; color: var(--fg);
       margin: 0; background: #f6f8fa; line-height: 1.45; }
header { background: #23364d; color: #fff; padding: 18px 32px; }
header h1 { margin: 0 0 4px 0; font-size: 22px; font-weight: 600; }
header .meta { color: #c8d3df; font-size: 13px; }
nav { background: #fff; border-bottom: 1px solid var(--line); padding: 8px 32px; font-size: 14px;
      position: sticky; top: 0; z-index: 2; }
nav a { color: var(--accent); text-decoration: none; margin-right: 18px; }
main { padding: 8px 32px 40px 32px; max-width: 1200px; }
section { background: #fff; border: 1px solid var(--line); border-radius: 6px; padding: 14px 20px;
          margin: 18px 0; }
h2 { font-size: 18px; margin: 0 0 10px 0; color: #23364d; }
h3 { font-size: 15px; margin: 14px 0 6px 0; }
table { border-collapse: collapse; font-size: 13px; margin: 6px 0 10px 0; }
th, td { border-bottom: 1px solid var(--line); padding: 4px 12px 4px 0; text-align: left; vertical-align: top; }
th { color: var(--muted); font-weight: 600; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
code, .mono { font-family: "SFMono-Regular", Menlo, Consolas, monospace; font-size: 12px; }
td.mono, .prop code { overflow-wrap: anywhere; word-break: break-word; max-width: 60em; }
.badge { display: inline-block; border-radius: 10px; padding: 1px 9px; font-size: 12px; font-weight: 600; color: #fff; }
.ok { background: var(--ok); } .bad { background: var(--bad); } .warn { background: #a86b00; }
.note { color: var(--muted); font-size: 13px; font-style: italic; }
.drawing { overflow: auto; border: 1px solid var(--line); border-radius: 4px; padding: 6px;
           background: #fff; text-align: center; }
.drawing svg { max-width: 100%; max-height: 80vh; width: auto; height: auto; }
.drawing { cursor: zoom-in; } .drawing.zoom { cursor: zoom-out; }
.drawing.zoom svg { max-width: none; max-height: none; }
details { margin: 4px 0 10px 0; } summary { cursor: pointer; color: var(--accent); font-size: 13px; }
pre { background: #f3f5f7; padding: 6px 10px; border-radius: 4px; font-size: 12px; overflow: auto; margin: 4px 0; }
.prop { border-top: 1px solid var(--line); padding: 8px 0; }
.prop:first-of-type { border-top: none; }
.decision { margin: 4px 0; font-size: 13px; }
"""


def _e(x: Any) -> str:
    return _html.escape(str(x), quote=True)


def _inline_svg(svg: str) -> str:
    """SVG text ready to inline: no XML declaration, DOCTYPE, comments or metadata."""
    svg = re.sub(r"<\?xml[^>]*\?>", "", svg)
    svg = re.sub(r"<!DOCTYPE[^>]*>", "", svg, flags=re.S)
    svg = re.sub(r"<!--.*?-->", "", svg, flags=re.S)
    svg = re.sub(r"<metadata>.*?</metadata>", "", svg, flags=re.S)
    return svg.strip()


def _report_data(report: Any) -> dict[str, Any]:
    if report is None:
        return {}
    if isinstance(report, Mapping):
        return dict(report)
    to_dict = getattr(report, "to_dict", None)
    if callable(to_dict):
        return to_dict()
    from .render_json import report_dict

    return report_dict(report)


def _nodes_text(nodes: Sequence[int]) -> str:
    nodes = list(nodes)
    if not nodes:
        return "None"
    shown = ", ".join(str(n) for n in nodes[:_LIST_LIMIT])
    if len(nodes) > _LIST_LIMIT:
        shown += f", ... ({len(nodes) - _LIST_LIMIT} more)"
    return shown


def _names_list(names: Sequence[str]) -> str:
    names = list(names)
    if not names:
        return "<p>None</p>"
    items = "".join(f"<li><code>{_e(n)}</code></li>" for n in names[:_LIST_LIMIT])
    more = f"<li class='note'>... {len(names) - _LIST_LIMIT} more</li>" if len(names) > _LIST_LIMIT else ""
    return f"<ul>{items}{more}</ul>"


def bounds_chart_svg(places: Mapping[str, Mapping[str, Any]], max_places: int = 40) -> str:
    """A horizontal bar chart of the best integer bounds per place instance (SVG text).

    Rendered with :class:`matplotlib.figure.Figure` directly, so no pyplot
    state or GUI backend is involved.
    """
    import matplotlib
    from matplotlib.figure import Figure

    names = list(places)[:max_places]
    upper = [_as_number(places[n].get("upper")) for n in names]
    lower = [_as_number(places[n].get("lower")) for n in names]
    height = max(1.6, 0.32 * len(names) + 0.9)
    with matplotlib.rc_context({"svg.fonttype": "none", "font.size": 9, "svg.hashsalt": "cpn"}):
        fig = Figure(figsize=(7.5, height))
        ax = fig.subplots()
        ys = list(range(len(names)))
        ax.barh(ys, upper, color="#9db7d5", label="upper bound")
        ax.barh(ys, lower, color="#2f5b8f", label="lower bound", height=0.5)
        ax.set_yticks(ys)
        ax.set_yticklabels(names)
        ax.invert_yaxis()
        ax.set_xlabel("tokens")
        ax.xaxis.get_major_locator().set_params(integer=True)
        for y, u in zip(ys, upper):
            ax.text(u, y, f" {u:g}", va="center", fontsize=8, color="#23364d")
        ax.legend(loc="lower right", fontsize=8, frameon=False)
        ax.spines["top"].set_visible(False)
        ax.spines["right"].set_visible(False)
        if upper:
            ax.set_xlim(0, max(max(upper) * 1.15, 1))
        fig.tight_layout()
        buf = io.StringIO()
        fig.savefig(buf, format="svg", metadata={"Date": None})
    return _inline_svg(buf.getvalue())


def _as_number(x: Any) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return 0.0


# --------------------------------------------------------------------------- sections
def _refused(d: Any) -> str | None:
    """A section that the state space's reduction does not preserve (``{"refused": why}``
    in a reduced report's dictionary): a badge and the reason, never a figure."""
    if isinstance(d, Mapping) and isinstance(d.get("refused"), str):
        return (f"<p class='refused'><span class='badge warn'>refused</span> Not preserved "
                f"{_e(d['refused'])}</p>")
    return None


def _statistics(d: Mapping[str, Any], reduced: Mapping[str, Any] | None = None) -> str:
    nodes, arcs = "Nodes", "Arcs"
    if reduced is not None and "sweep" not in reduced.get("methods", ()):
        nodes, arcs = "Nodes (reduced graph)", "Arcs (reduced graph)"
    elif reduced is not None:
        nodes, arcs = "Nodes (states swept)", "Arcs (arcs followed)"
    rows = [("Status", d.get("status")), (nodes, d.get("nodes")), (arcs, d.get("arcs")),
            ("Seconds", d.get("seconds"))]
    if reduced is None:  # the SCC graph of a reduced graph describes no preserved section
        rows += [("SCC nodes", d.get("scc_nodes")), ("SCC arcs", d.get("scc_arcs"))]
    else:
        rows += [("Full state space: nodes (orbit sizes summed)", d.get("full_nodes")),
                 ("Full state space: arcs (orbit sizes summed)", d.get("full_arcs"))]
    if d.get("stop_reason"):
        rows.insert(1, ("Stopped by", d.get("stop_reason")))
    known = {"status", "nodes", "arcs", "seconds", "scc_nodes", "scc_arcs", "stop_reason"}
    if reduced is not None:
        known |= {"scc_seconds", "full_nodes", "full_arcs"}
    rows += [(k.replace("_", " ").capitalize().replace("Scc", "SCC"), v) for k, v in d.items() if k not in known]
    body = "".join(f"<tr><th>{_e(k)}</th><td class='num'>{_e(_fmt(v))}</td></tr>" for k, v in rows if v is not None)
    return f"<table>{body}</table>"


def _reduction(r: Mapping[str, Any]) -> str:
    """What the reduction is and keeps (a reduced report's ``reduction``)."""
    rows = [("Method", r.get("title") or "+".join(r.get("methods", ()))),
            ("Preserves", ", ".join(r.get("preserves", ())) or "no report section"),
            ("CTL answered", r.get("formulas"))]
    rows += [(k, ", ".join(map(str, v)) if isinstance(v, list) else v) for k, v in (r.get("info") or {}).items()]
    body = "".join(f"<tr><th>{_e(k)}</th><td>{_e(_fmt(v))}</td></tr>" for k, v in rows if v is not None)
    return (f"<table>{body}</table><p class='note'>Sections the reduction does not preserve are marked "
            f"<i>refused</i>: they are not answered from the reduced graph.</p>")


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.3f}"
    return str(v)


def _boundedness(d: Mapping[str, Any], chart: str | None) -> str:
    refused = _refused(d)
    if refused:
        return refused
    places = d.get("places")
    if places is None:
        places = {k: v for k, v in d.items() if isinstance(v, Mapping)}
    rows = []
    for name, b in places.items():
        rows.append(
            f"<tr><td><code>{_e(name)}</code></td><td class='num'>{_e(b.get('upper', ''))}</td>"
            f"<td class='num'>{_e(b.get('lower', ''))}</td><td class='mono'>{_e(b.get('upper_multiset', ''))}</td>"
            f"<td class='mono'>{_e(b.get('lower_multiset', ''))}</td></tr>"
        )
    out = ["<h3>Best integer and multiset bounds</h3>",
           "<table><tr><th>Place instance</th><th>Upper</th><th>Lower</th><th>Upper multiset</th>"
           "<th>Lower multiset</th></tr>" + "".join(rows) + "</table>"]
    extra = [(k, v) for k, v in d.items() if k != "places" and not isinstance(v, Mapping)]
    if extra:
        out.append("<table>" + "".join(f"<tr><th>{_e(k.replace('_', ' '))}</th><td class='num'>{_e(v)}</td></tr>"
                                       for k, v in extra) + "</table>")
    if chart:
        out.append(f"<h3>Integer bounds</h3><div class='drawing'>{chart}</div>")
    return "".join(out)


def _home(d: Mapping[str, Any]) -> str:
    refused = _refused(d)
    if refused:
        return refused
    homes = list(d.get("home_markings", []))
    if d.get("all"):
        return f"<p>Home markings: all {len(homes)} nodes (every marking is a home marking).</p>"
    if not homes:
        return "<p>Home markings: none.</p>"
    return f"<p>Home markings ({len(homes)}): {_e(_nodes_text(homes))}</p>"


def _names_or_refused(x: Any) -> str:
    return _refused(x) or _names_list(x or [])


def _liveness(d: Mapping[str, Any], reduced: Mapping[str, Any] | None = None) -> str:
    tail = (f"<h3>Dead transition instances</h3>{_names_or_refused(d.get('dead_transitions', []))}"
            f"<h3>Live transition instances</h3>{_names_or_refused(d.get('live_transitions', []))}")
    refused = _refused(d.get("dead_markings"))
    if refused:
        return f"<h3>Dead markings</h3>{refused}{tail}"
    dead = list(d.get("dead_markings", []))
    markings = d.get("dead_marking_markings", {}) or {}
    head = f"Dead markings ({len(dead)})"
    if reduced is not None:
        methods = reduced.get("methods", ())
        full_dead = (reduced.get("info") or {}).get("full dead markings")
        if "symmetry" in methods:
            head = f"Dead markings: {len(dead)} representatives of orbits"
            if full_dead is not None:
                head += f" ({full_dead} in the full state space)"
        elif "sweep" in methods:
            head += ", numbered in the order the sweep found them"
        else:
            head += ", those of the full state space, numbered as in the reduced graph"
    shown = []
    for n, m in markings.items():
        rows = "".join(f"{_e(place)}: {_e(text)}\n" for place, text in m.items()) or "(empty)"
        shown.append(f"<details><summary>dead marking {_e(n)}</summary><pre>{rows}</pre></details>")
    more = ""
    if len(dead) > len(markings) and markings:
        more = (f"<p class='note'>The first {len(markings)} dead markings are shown with their markings; "
                f"<code>cpn report --show dead</code> prints them all.</p>")
    return f"<h3>{_e(head)}</h3><p>{_e(_nodes_text(dead))}</p>{''.join(shown)}{more}{tail}"


def _fairness(d: Mapping[str, Any]) -> str:
    refused = _refused(d)
    if refused:
        return refused
    per = d.get("transitions")
    if per is None:
        per = {k: v for k, v in d.items() if isinstance(v, str)}
    if d.get("infinite_sequences") is False:
        return ("<p>No infinite occurrence sequences.</p><p class='note'>The state space has no cycle, so "
                "every transition instance is (vacuously) impartial; as CPN Tools, no verdicts are listed.</p>")
    rows = "".join(f"<tr><td><code>{_e(t)}</code></td><td>{_e(v)}</td></tr>" for t, v in per.items())
    return f"<table><tr><th>Transition instance</th><th>Fairness</th></tr>{rows}</table>"


def _normalise_properties(properties: Any) -> list[tuple[str | None, Any]]:
    if properties is None:
        return []
    if isinstance(properties, Mapping):
        return [(str(k), v) for k, v in properties.items()]
    if isinstance(properties, (str, bytes)) or not isinstance(properties, Sequence):
        return [(_name_of(properties), properties)]
    return [(_name_of(p), p) for p in properties]


def _name_of(p: Any) -> str | None:
    name = getattr(p, "name", None)
    return name if isinstance(name, str) and name else None


def _formula_key(p: Any) -> str:
    f = getattr(p, "formula", p)
    return f.text() if callable(getattr(f, "text", None)) else str(f)


def _merge_properties(report: Any, extra: Any) -> list[tuple[str | None, Any]]:
    """The report's checked properties, then those of *extra* that are not already among them
    (the same result object, or the same name and formula): each property is listed once."""
    items = [(_name_of(p), p) for p in (getattr(report, "properties", None) or ())]
    seen_ids = {id(p) for _, p in items}
    seen = {(n, _formula_key(p)) for n, p in items}
    for name, p in _normalise_properties(extra):
        key = (name, _formula_key(p))
        if id(p) in seen_ids or key in seen or (name is None and any(k[1] == key[1] for k in seen)):
            continue
        seen_ids.add(id(p))
        seen.add(key)
        items.append((name, p))
    return items


def _properties(items: list[tuple[str | None, Any]], ss: Any) -> str:
    from ..logic.ctl import CTLResult, check

    net = ss.net
    out = []
    for name, p in items:
        if not isinstance(p, CTLResult) and not hasattr(p, "holds"):
            try:
                p = check(ss, p, name=name)
            except Exception as e:  # a bad formula must not lose the whole report
                out.append(f"<div class='prop'><b>{_e(name or p)}</b> <span class='badge warn'>error</span>"
                           f"<pre>{_e(type(e).__name__)}: {_e(e)}</pre></div>")
                continue
        f = getattr(p, "formula", p)
        text = f.pretty() if callable(getattr(f, "pretty", None)) else str(f)
        holds = bool(getattr(p, "holds", False))
        badge = "<span class='badge ok'>holds</span>" if holds else "<span class='badge bad'>fails</span>"
        title = f"<b>{_e(name)}</b> " if name else ""
        partial = " <span class='badge warn'>partial state space</span>" if getattr(p, "partial", False) else ""
        parts = [f"<div class='prop'>{title}{badge}{partial}<br><code>{_e(text)}</code>"]
        for d in getattr(p, "decisions", None) or ():
            where = f" in node {d.node}" if d.node != 1 else ""
            parts.append(f"<p class='decision'><b>{'holds' if d.holds else 'fails'} for {_e(d.value_text())}</b>"
                         f"{_e(where)}: <code>{_e(d.instance.pretty())}</code></p>")
        kind = getattr(p, "kind", None)
        path = list(getattr(p, "path", []) or [])
        nodes = list(getattr(p, "nodes", []) or [])
        loop = getattr(p, "loop", None)
        if kind:
            shape = "lasso: a prefix, then a cycle repeated forever" if loop is not None else "path"
            parts.append(f"<details open><summary>{_e(kind)} ({shape}, {len(path)} steps, "
                         f"from node {nodes[0] if nodes else 1})</summary>")
            rows = []
            for i, be in enumerate(path[:_PATH_LIMIT]):
                mark = " <span class='badge warn'>cycle starts</span>" if loop is not None and i == loop else ""
                rows.append(f"<tr><td class='num'>{i + 1}</td><td class='num'>{nodes[i]}</td>"
                            f"<td><code>{_e(net.format_binding(be))}</code>{mark}</td>"
                            f"<td class='num'>{nodes[i + 1]}</td></tr>")
            if len(path) > _PATH_LIMIT:
                rows.append(f"<tr><td colspan='4' class='note'>... {len(path) - _PATH_LIMIT} more steps</td></tr>")
            if rows:
                parts.append("<table><tr><th>Step</th><th>From</th><th>Binding element</th><th>To</th></tr>"
                             + "".join(rows) + "</table>")
            if loop is not None and nodes:
                parts.append(f"<p class='note'>The last node returns to node {nodes[loop]}: the cycle repeats.</p>")
            elif nodes and ss.out_degree(nodes[-1]) == 0:
                parts.append(f"<p class='note'>Node {nodes[-1]} is a dead marking: the path ends there.</p>")
            last = nodes[-1] if nodes else 1
            parts.append(f"<details><summary>marking of node {last}</summary>"
                         f"<pre>{_e(net.format_state(ss.state(last)) or '(empty)')}</pre></details>")
            parts.append("</details>")
        parts.append("</div>")
        out.append("".join(parts))
    return "".join(out) or "<p>None checked.</p>"


_ZOOM = " title='click to switch between fitting the page and full size' onclick=\"this.classList.toggle('zoom')\""

#: A hierarchical net with more place and transition instances than this is drawn page by page.
FLAT_DRAWING_LIMIT = 40


def _drawing(make: Any, what: str) -> str:
    from .draw import DrawingError

    try:
        return f"<div class='drawing'{_ZOOM}>{_inline_svg(make())}</div>"
    except DrawingError as e:
        return f"<p class='note'>The {what} is not drawn: {_e(e)}</p>"


def _net_drawings(net: Any) -> str:
    """The flat net for a small net; for a larger hierarchical one, one drawing per module
    instance (CPN Tools' pages), the top page first, substitution transitions linking down."""
    from .draw import DrawingError, module_instances, module_svg, net_svg, page_anchor

    pages = module_instances(net)
    if len(pages) == 1 or len(net.places) + len(net.transitions) <= FLAT_DRAWING_LIMIT:
        return _drawing(lambda: net_svg(net), "net")
    links = " &middot; ".join(f"<a href='#{page_anchor(m, k)}'>{_e(m)}{'' if k == 1 else f' ({k})'}</a>"
                              for m, k in pages)
    out = [f"<p class='note'>{len(pages)} module instances (pages), drawn one by one; a substitution "
           f"transition (double border) links to its module's page. Pages: {links}</p>"]
    for m, k in pages:
        try:
            svg = _inline_svg(module_svg(net, m, k))
        except DrawingError as e:
            return f"<p class='note'>The net is not drawn: {_e(e)}</p>"
        up = "" if (m, k) == pages[0] else f" <a class='note' href='#{page_anchor(*pages[0])}'>(top)</a>"
        out.append(f"<div class='page' id='{page_anchor(m, k)}'><h3>{_e(m)} (instance {k}){up}</h3>"
                   f"<div class='drawing'{_ZOOM}>{svg}</div></div>")
    return "".join(out)


# --------------------------------------------------------------------------- page
def render_html(report: Any, ss: Any, properties: Any = None, title: str | None = None,
                drawings: bool = True, max_scc_drawn: int = 100) -> str:
    """The state-space report as one self-contained HTML document.

    Parameters
    ----------
    report : StandardReport or dict
        The standard report (:func:`analysis.report.standard.standard_report`)
        or its dictionary form.
    ss : StateSpace
    properties : mapping, sequence or None
        CTL properties to show: ``{name: formula}`` or a list; each formula
        is a formula object, a formula text or an already checked
        :class:`analysis.logic.ctl.CTLResult`.  The report's own properties
        (``standard_report(ss, properties)``) are shown first; one given here
        that is already among them is not shown twice.
    title : str, optional
    drawings : bool
        Draw the net and the SCC graph with Graphviz (when ``dot`` is
        installed; otherwise a note says why they are missing).
    max_scc_drawn : int
        Draw the SCC graph only when it has at most this many nodes.
    """
    # Long by design: the page's sections in reading order; the docstring is a third of it.
    if not (isinstance(report, Mapping) or hasattr(report, "statistics")):
        raise TypeError(f"render_html needs a report (standard_report(ss)) as its first argument, got {report!r}")
    data = _report_data(report)
    net = ss.net
    # a reduced state space's report (analysis.reduce.report.ReducedReport): the page names the
    # reduction, marks the sections it does not preserve as refused and labels its figures
    reduced = data.get("reduction") if isinstance(data.get("reduction"), Mapping) else None
    what = f" ({reduced.get('title') or 'reduced'})" if reduced is not None else ""
    title = title or f"State space report: {net.name}{what}"
    stats = data.get("statistics", {})
    status = stats.get("status", getattr(ss, "status", ""))
    items = _merge_properties(report, properties)
    refused_props = [(p.get("formula"), p.get("refused")) for p in data.get("refused_properties", ()) or ()
                     if isinstance(p, Mapping)]

    if drawings:
        net_html = _net_drawings(net)
    else:
        net_html = "<p class='note'>Drawings were turned off.</p>"

    scc_html = ""
    scc_n = stats.get("scc_nodes") if reduced is None else None
    if drawings and scc_n is not None and scc_n <= max_scc_drawn:
        from .draw import scc_svg
        from ..explore.scc import scc_graph

        scc_html = ("<h3>SCC graph</h3><p class='note'>Terminal components are outlined in red; "
                    "small circles are trivial components (one node on no cycle).</p>"
                    + _drawing(lambda: scc_svg(scc_graph(ss), max_nodes=max_scc_drawn), "SCC graph"))
    elif scc_n is not None and scc_n > max_scc_drawn:
        scc_html = f"<p class='note'>The SCC graph has {scc_n} nodes (more than {max_scc_drawn}): not drawn.</p>"

    bnd = data.get("boundedness", {})
    places = {} if _refused(bnd) else bnd.get("places", {k: v for k, v in bnd.items() if isinstance(v, Mapping)})
    chart = None
    if places:
        try:
            chart = bounds_chart_svg(places)
        except ImportError:  # pragma: no cover - matplotlib is a dependency
            chart = None

    badge_cls = "ok" if status == "Full" else "warn"
    when = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    sections = [
        ("net", "Net", net_html),
        ("statistics", "Statistics", _statistics(stats, reduced) + scc_html),
    ]
    if reduced is not None:
        sections.append(("reduction", "Reduction", _reduction(reduced)))
    sections += [
        ("boundedness", "Boundedness Properties", _boundedness(bnd, chart)),
        ("home", "Home Properties", _home(data.get("home", {}))),
        ("liveness", "Liveness Properties", _liveness(data.get("liveness", {}), reduced)),
        ("fairness", "Fairness Properties", _fairness(data.get("fairness", {}))),
    ]
    if items or refused_props:
        refused_html = "".join(
            f"<div class='prop'><span class='badge warn'>refused</span><br><code>{_e(text)}</code>"
            f"<p class='note'>Not checked: {_e(why)}</p></div>" for text, why in refused_props)
        sections.append(("properties", "CTL Properties", (_properties(items, ss) if items else "") + refused_html))
    nav = "".join(f"<a href='#{sid}'>{_e(name)}</a>" for sid, name, _ in sections)
    body = "".join(f"<section id='{sid}'><h2>{_e(name)}</h2>{content}</section>" for sid, name, content in sections)
    partial_note = ""
    if status != "Full":
        why = stats.get("stop_reason") or getattr(ss, "stop_reason", None)
        partial_note = (f"<section><p><span class='badge warn'>Partial</span> The exploration stopped early"
                        f"{' (' + _e(why) + ')' if why else ''}: the properties below hold for the explored "
                        f"part of the state space only.</p></section>")
    size = (f"{_e(stats.get('nodes', ss.num_nodes))} nodes, {_e(stats.get('arcs', ss.num_arcs))} arcs")
    if reduced is not None:
        size = _e(reduced.get("title") or "reduced") + " &middot; " + size
        size += " swept" if "sweep" in reduced.get("methods", ()) else " in the reduced graph"
        if stats.get("full_nodes") is not None:
            size += (f" (full state space: {_e(stats['full_nodes'])} nodes, {_e(stats.get('full_arcs'))} arcs, "
                     f"orbit sizes summed)")
    return (
        "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'>"
        f"<title>{_e(title)}</title><style>{_CSS}</style></head><body>"
        f"<header><h1>{_e(title)}</h1><div class='meta'>net <b>{_e(net.name)}</b> &middot; "
        f"<span class='badge {badge_cls}'>{_e(status)}</span> &middot; {size} &middot; generated {when}</div></header>"
        f"<nav>{nav}</nav><main>{partial_note}{body}</main></body></html>\n"
    )


def write_html(path: str, report: Any, ss: Any, **kwargs: Any) -> None:
    """Write :func:`render_html` to *path* (UTF-8), atomically: a failure leaves
    the previous file intact."""
    from ..files import write_atomic

    write_atomic(path, render_html(report, ss, **kwargs))
