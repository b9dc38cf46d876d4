"""The standard report as text, in the layout of CPN Tools' "Save report".

Sections are headed by a title line and a rule of dashes; names longer than
the first column push their value to the next line, indented, and multi-set
bounds continue on new lines after each ``++`` -- as CPN Tools prints them.

>>> import cpn
>>> from analysis.explore import state_space
>>> from analysis.report import standard_report
>>> top = cpn.Module("Top")
>>> a = top.place("A", cpn.UNIT, init=[()]); b = top.place("B", cpn.UNIT)
>>> t = top.transition("T"); _ = top.arc(a, t, None); _ = top.arc(t, b, None)
>>> text = render_text(standard_report(state_space(cpn.Net(top))), generated="now")
>>> print(text.split("Boundedness")[0])  # doctest: +NORMALIZE_WHITESPACE
CPN Tools state space report for:
Top
Report generated: now
<BLANKLINE>
<BLANKLINE>
 Statistics
------------------------------------------------------------------------
<BLANKLINE>
  State Space
     Nodes:  2
     Arcs:   1
     Secs:   0
     Status: Full
     Backend: compiled
<BLANKLINE>
  Scc Graph
     Nodes:  2
     Arcs:   1
     Secs:   0
<BLANKLINE>
<BLANKLINE>
>>> print(text.split("  Dead Markings")[1].split("Dead Transition")[0].strip())
[2]
     Dead marking 2:
       Top'B 1: 1`()
"""

from __future__ import annotations

import time as _time
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

import textwrap

from .properties import property_decisions, property_evidence, property_name

if TYPE_CHECKING:
    from .standard import StandardReport

__all__ = ["render_text"]

_RULE = "-" * 72
_COL = 25  # column at which values start
_DEAD_SHOWN_TEXT = 3  # dead markings shown with their marking in the text report


def _title(name: str) -> list[str]:
    return ["", "", f" {name}", _RULE]


def _named(name: str, value: str) -> list[str]:
    head = "     " + name
    if len(head) < _COL - 1:
        return [head.ljust(_COL - 1) + value]
    return [head, " " * (_COL - 1) + value]


def _multiset_lines(name: str, text: str) -> list[str]:
    parts = text.split("++")
    body = "++\n".join(parts)
    first, *rest = body.split("\n")
    return _named(name, first) + rest


#: Node lists longer than this are summarised: the count and the first few.
LIST_LIMIT = 20


def _node_list(nodes: Iterable[int], width: int = 67, limit: int = LIST_LIMIT, what: str = "nodes") -> list[str]:
    items = [str(n) for n in nodes]
    if not items:
        return ["     None"]
    if len(items) > limit:
        head = _node_list(items[:limit], width, limit)
        head[-1] = head[-1][:-1] + ",...]"
        return head + [f"     ({len(items)} {what}; the first {limit} shown, the JSON report lists them all)"]
    lines: list[str] = []
    cur = "     ["
    for i, s in enumerate(items):
        piece = s + ("," if i < len(items) - 1 else "]")
        if len(cur) + len(piece) > width and cur.strip() not in ("[", ""):
            lines.append(cur)
            cur = "     "
        cur += piece
    lines.append(cur)
    return lines


def _secs(x: float) -> str:
    return str(int(x))


def render_text(report: StandardReport, *, source: str | None = None, generated: str | None = None) -> str:
    """The report as CPN Tools' text.

    *source* replaces the net name on the second line (CPN Tools prints the
    model file); *generated* replaces the time stamp (pass a fixed string for
    reproducible output).
    """
    st = report.statistics
    b = report.boundedness
    out: list[str] = [
        "CPN Tools state space report for:",
        source or report.net_name,
        f"Report generated: {generated or _time.strftime('%a %b %d %H:%M:%S %Y')}",
    ]
    out += _title("Statistics")
    status = st.status if not st.stop_reason or st.status == "Full" else f"{st.status} ({st.stop_reason})"
    out += ["", "  State Space", f"     Nodes:  {st.nodes}", f"     Arcs:   {st.arcs}",
            f"     Secs:   {_secs(st.seconds)}", f"     Status: {status}", f"     Backend: {st.backend}",
            "", "  Scc Graph", f"     Nodes:  {st.scc_nodes}", f"     Arcs:   {st.scc_arcs}",
            f"     Secs:   {_secs(st.scc_seconds)}"]
    if st.status != "Full":
        out += ["", f"  Warning: the state space is Partial ({st.stop_reason}). The properties below",
                "  describe the explored part only; home, liveness and fairness results and",
                "  checked formulas are not conclusive for the full net."]

    out += _title("Boundedness Properties")
    out += ["", "  Best Integer Bounds", " " * 28 + "Upper      Lower"]
    if not b.integer and st.nodes == 0:
        out += ["     (no node was explored: no bounds)"]
    for name, (up, low) in b.integer.items():
        out += _named(name, f"    {str(up).ljust(10)} {low}")
    out += ["", "  Best Upper Multi-set Bounds"]
    for name, text in b.upper_multiset_text.items():
        out += _multiset_lines(name, text)
    out += ["", "  Best Lower Multi-set Bounds"]
    for name, text in b.lower_multiset_text.items():
        out += _multiset_lines(name, text)

    out += _title("Home Properties")
    out += ["", "  Home Markings"]
    h = report.home
    out += ["     All"] if h.all_nodes else _node_list(h.home_markings, what="home markings")

    lv = report.liveness
    out += _title("Liveness Properties")
    out += ["", "  Dead Markings"] + _node_list(lv.dead_markings, what="dead markings")
    shown = list(lv.dead_marking_texts.items())[:_DEAD_SHOWN_TEXT]
    for n, marking in shown:
        out += [f"     Dead marking {n}:"]
        out += [f"       {place}: {text}" for place, text in marking] or ["       (empty)"]
    if len(lv.dead_markings) > len(shown):
        out += [f"     ({len(lv.dead_markings) - len(shown)} more dead markings not shown: "
                "cpn report --show dead prints them all)"]
    out += ["", "  Dead Transition Instances"]
    out += ["     " + n for n in lv.dead_transitions] or ["     None"]
    out += ["", "  Live Transition Instances"]
    if lv.live_transitions and len(lv.live_transitions) == lv.num_transitions:
        out += ["     All"]
    else:
        out += ["     " + n for n in lv.live_transitions] or ["     None"]

    out += _title("Fairness Properties")
    f = report.fairness
    if not f.infinite_sequences:
        out += ["     No infinite occurrence sequences."]
    else:
        for name, verdict in f.per_transition.items():
            out += _named(name, verdict)

    if report.properties:
        out += _title("Properties")
        for r in report.properties:
            out += _property_lines(r)
    return "\n".join(out) + "\n"


def _wrapped(text: str, indent: str, width: int = 100) -> list[str]:
    return textwrap.wrap(text, width=width, initial_indent=indent, subsequent_indent=indent + "  ",
                         break_long_words=False, break_on_hyphens=False) or [indent]


def _property_lines(r: Any) -> list[str]:
    """A property: its name (or formula) and result, the whole formula, the deciding
    quantifier values and the witness or counterexample nodes."""
    text, holds, witness, counter, _ = property_evidence(r)
    name = property_name(r)
    verdict = "true" if holds else "false"
    if getattr(r, "partial", False):
        verdict += " (Partial state space)"
    lines = [""]
    if name:
        lines += _named(name, verdict)
        lines += _wrapped(text, "       ")
    elif len(text) <= _COL - 6:
        lines += _named(text, verdict)
    else:
        lines += _wrapped(text, "     ") + [" " * (_COL - 1) + verdict]
    for d in property_decisions(r):
        where = f" in node {d['node']}" if d["node"] != 1 else ""
        lines += _wrapped(f"{'holds' if d['holds'] else 'fails'} for {d['text']}{where}: {d['instance']}",
                          "       ")
    nodes, label = (counter, "counterexample") if not holds else (witness, "witness")
    if nodes:
        lines += _node_list_line(f"{label}: nodes ", nodes)
    return lines


def _node_list_line(head: str, nodes: list[int], limit: int = 40) -> list[str]:
    shown = " -> ".join(str(n) for n in nodes[:limit])
    if len(nodes) > limit:
        shown += f" -> ... ({len(nodes) - limit} more)"
    return _wrapped(head + shown, "       ")
