"""Exporting a state space and its SCC graph: networkx graphs and DOT text.

>>> import cpn
>>> from analysis.explore import state_space
>>> top = cpn.Module("M")
>>> a = top.place("A", cpn.UNIT, init=[()]); b = top.place("B", cpn.UNIT)
>>> t = top.transition("T")
>>> _ = top.arc(a, t, None); _ = top.arc(t, b, None)
>>> ss = state_space(cpn.Net(top))
>>> g = to_networkx(ss)
>>> g.number_of_nodes(), g.number_of_edges()
(2, 1)
>>> g.nodes[2]["marking"], g.nodes[2]["dead"]
("M'B 1: 1`()", True)
>>> list(g.edges(keys=True, data="transition"))
[(1, 2, 1, "M'T 1")]
>>> print(to_dot(ss).splitlines()[0])
digraph "state space of M" {
"""

from __future__ import annotations

from typing import Any

__all__ = ["to_networkx", "scc_to_networkx", "to_dot", "scc_to_dot", "dot_escape", "marking_label"]


def marking_label(ss: Any, n: int, max_lines: int = 8, max_chars: int = 60) -> str:
    """Node *n*'s marking as CPN Tools text, cut to *max_lines* lines of *max_chars*."""
    text = ss.net.format_state(ss.state(n))
    lines = text.splitlines() or ["(empty)"]
    out = [ln if len(ln) <= max_chars else ln[: max_chars - 3] + "..." for ln in lines[:max_lines]]
    if len(lines) > max_lines:
        out.append(f"... {len(lines) - max_lines} more places")
    return "\n".join(out)


def to_networkx(ss: Any) -> Any:
    """The state space as a :class:`networkx.MultiDiGraph`.

    Nodes are the state-space node numbers with attributes ``marking`` (CPN
    Tools text, one place instance a line), ``dead``, ``initial`` and ``time``
    (model time).  Edges are keyed by arc number, with attributes ``arc``,
    ``transition`` (the transition instance name) and ``binding`` (the binding
    element as CPN Tools prints it).  Every node and arc is included.
    """
    import networkx as nx

    net = ss.net
    g = nx.MultiDiGraph(name=f"state space of {net.name}", status=ss.status)
    for n in ss.nodes():
        s = ss.state(n)
        g.add_node(n, marking=net.format_state(s), dead=ss.out_degree(n) == 0 and _expanded(ss, n),
                   initial=n == 1, time=s.time)
    for a in ss.arcs():
        src, dst, be = ss.arc(a)
        g.add_edge(src, dst, key=a, arc=a, transition=be.transition.name, binding=net.format_binding(be))
    return g


def scc_to_networkx(scc: Any) -> Any:
    """The SCC graph as a :class:`networkx.DiGraph`: node attributes ``members``
    (state-space nodes), ``size``, ``terminal`` and ``trivial``."""
    import networkx as nx

    g = nx.DiGraph(name="SCC graph")
    for c in range(1, scc.num_nodes + 1):
        m = scc.members(c)
        g.add_node(c, members=m, size=len(m), terminal=scc.is_terminal(c), trivial=scc.is_trivial(c))
    for c in range(1, scc.num_nodes + 1):
        for d in scc.successors(c):
            g.add_edge(c, d)
    return g


def dot_escape(text: str, left: bool = True) -> str:
    """Escape text for a double-quoted DOT string; multi-line text is
    left-justified (``left=True``) or centred."""
    s = str(text).replace("\\", "\\\\").replace('"', '\\"')
    lines = s.split("\n")
    if not left:
        return "\\n".join(lines)
    return "\\l".join(lines) + ("\\l" if len(lines) > 1 else "")


def _expanded(ss: Any, n: int) -> bool:
    f = getattr(ss, "is_expanded", None)
    return True if f is None else bool(f(n))


def to_dot(ss: Any, max_nodes: int = 200, markings: bool = True, max_lines: int = 8) -> str:
    """DOT text of the state space (the first *max_nodes* nodes and the arcs among them).

    The initial node is drawn bold, dead markings as double octagons, nodes
    that a Partial exploration did not expand dashed.  Node labels are the
    node number and (if *markings*) the marking; arc labels are the binding
    elements.
    """
    net = ss.net
    shown = min(ss.num_nodes, max_nodes)
    out = [f'digraph "{dot_escape("state space of " + net.name)}" {{',
           '  graph [fontname="Helvetica", fontsize=10];',
           '  node [shape=box, style="rounded", fontname="Helvetica", fontsize=9];',
           '  edge [fontname="Helvetica", fontsize=8];']
    for n in range(1, shown + 1):
        label = f"{n}"
        if markings:
            label += "\n" + marking_label(ss, n, max_lines=max_lines)
        attrs = [f'label="{dot_escape(label)}"']
        if n == 1:
            attrs.append("penwidth=2.5")
        if ss.out_degree(n) == 0:
            attrs.append("shape=doubleoctagon" if _expanded(ss, n) else 'style="dashed"')
        out.append(f"  n{n} [{', '.join(attrs)}];")
    for a in ss.arcs():
        src, dst, be = ss.arc(a)
        if src <= shown and dst <= shown:
            out.append(f'  n{src} -> n{dst} [label="{dot_escape(net.format_binding(be))}"];')
    if shown < ss.num_nodes:
        more = ss.num_nodes - shown
        out.append(f'  more [shape=plaintext, label="... {more} more nodes not drawn (max_nodes={max_nodes})"];')
    out.append("}")
    return "\n".join(out) + "\n"


def scc_to_dot(scc: Any, max_nodes: int = 100) -> str:
    """DOT text of the SCC graph: each component labelled with its number and
    size; terminal components drawn bold, trivial ones as small circles."""
    shown = min(scc.num_nodes, max_nodes)
    out = ['digraph "SCC graph" {',
           '  graph [nodesep=0.25, ranksep=0.3];',
           '  node [fontname="Helvetica", fontsize=9];',
           '  edge [arrowsize=0.6];']
    for c in range(1, shown + 1):
        m = scc.members(c)
        if scc.is_trivial(c):
            label = f"{c}"
            attrs = ["shape=circle", "width=0.3", "fixedsize=false", "fontsize=8", "margin=0.02",
                     f'tooltip="SCC {c}: node {m[0]}"']
        else:
            nodes = ", ".join(map(str, m[:6])) + (" ..." if len(m) > 6 else "")
            label = f"SCC {c}\n{len(m)} nodes: {nodes}"
            attrs = ["shape=ellipse", 'style=filled', 'fillcolor="#eef2fb"']
        if scc.is_terminal(c):
            attrs.append('penwidth=2.5, color="#b03030"')
        out.append(f'  c{c} [label="{dot_escape(label, left=False)}", {", ".join(attrs)}];')
    for c in range(1, shown + 1):
        for d in scc.successors(c):
            if d <= shown:
                out.append(f"  c{c} -> c{d};")
    if shown < scc.num_nodes:
        out.append(f'  more [shape=plaintext, label="... {scc.num_nodes - shown} more components"];')
    out.append("}")
    return "\n".join(out) + "\n"
