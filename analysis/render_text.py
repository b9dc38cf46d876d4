"""The standard report as text, in the layout of CPN Tools' "Save report".

Sections are headed by a title line and a rule of dashes; names longer than
the first column push their value to the next line, indented, and multi-set
bounds continue on new lines after each ``++`` -- as CPN Tools prints them.

>>> import cpn
>>> from analysis.statespace import state_space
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
<BLANKLINE>
  Scc Graph
     Nodes:  2
     Arcs:   1
     Secs:   0
<BLANKLINE>
<BLANKLINE>
>>> "  Dead Markings\\n     [2]" in text
True
"""

from __future__ import annotations

import time as _time
from collections.abc import Iterable
from typing import Any

from .report import StandardReport, property_evidence

__all__ = ["render_text"]

_RULE = "-" * 72
_COL = 25  # column at which values start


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


def _node_list(nodes: Iterable[int], width: int = 67) -> list[str]:
    items = [str(n) for n in nodes]
    if not items:
        return ["     None"]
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
            f"     Secs:   {_secs(st.seconds)}", f"     Status: {status}",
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
    out += ["     All"] if h.all_nodes else _node_list(h.home_markings)

    lv = report.liveness
    out += _title("Liveness Properties")
    out += ["", "  Dead Markings"] + _node_list(lv.dead_markings)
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


def _property_lines(r: Any) -> list[str]:
    text, holds, witness, counter, _ = property_evidence(r)
    lines = _named(text, "true" if holds else "false")
    nodes, label = (counter, "counterexample") if not holds else (witness, "witness")
    if nodes:
        lines.append(" " * (_COL - 1) + f"{label}: nodes " + " -> ".join(str(n) for n in nodes))
    return lines
