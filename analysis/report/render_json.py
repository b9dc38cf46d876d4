"""The standard report as JSON.

Schema (``"schema": "cpn-report/1"``); place and transition instances are
keyed by their CPN Tools names (``"Module'Name 1"``), in name order::

    {
      "schema": "cpn-report/1",
      "net": str,
      "statistics": {
        "nodes": int, "arcs": int, "seconds": float,
        "status": "Full" | "Partial",
        "stop_reason": null | "max_nodes" | "max_arcs" | "max_seconds"
                       | "predicate" | "interrupted" | "branching",
        "scc_nodes": int, "scc_arcs": int, "scc_seconds": float,
        "backend": "python" | "compiled",  # which backend explored the space
        "backend_note": null | str         # why not the compiled one
      },
      "boundedness": {
        "places": {PLACE: {"upper": int, "lower": int,
                           "upper_multiset": str, "lower_multiset": str}},
                           # multisets in CPN Tools text: 1`ph(1)++2`ph(3), or "empty"
        "max_tokens_in_place": int,     # most copies of one colour on one place
        "max_tokens_per_marking": int   # most tokens in one marking
      },
      "home": {"home_markings": [int], "all": bool},
      "liveness": {"dead_markings": [int],            # node numbers
                   "dead_marking_markings": {NODE: {PLACE: str}},   # the first 20, non-empty places
                                                                   # ("time" too for a timed net)
                   "dead_transitions": [TRANSITION],
                   "live_transitions": [TRANSITION]},
      "fairness": {"transitions": {TRANSITION: "Impartial" | "Fair" | "Just" | "No Fairness"},
                   "infinite_sequences": bool},   # false: no cycle, and "transitions" is {}
      "properties": [                                 # only when formulas were checked
        {"name": str | null,                          # the property's name, if it has one
         "formula": str, "holds": bool, "partial": bool,
         "instance": {VARIABLE: value} | null,        # quantified values of the deciding instance
         "decisions": [{"values": {VARIABLE: value}, "text": str, "instance": str,
                        "node": int, "holds": bool}], # per quantifier, outermost first
         "witness": [int] | null, "counterexample": [int] | null,
         "path": [str]}                               # binding elements, CPN Tools text
      ]
    }

>>> import cpn, json
>>> from analysis.explore import state_space
>>> from analysis.report import standard_report
>>> top = cpn.Module("Top")
>>> a = top.place("A", cpn.UNIT, init=[()]); b = top.place("B", cpn.UNIT)
>>> t = top.transition("T"); _ = top.arc(a, t, None); _ = top.arc(t, b, None)
>>> d = json.loads(render_json(standard_report(state_space(cpn.Net(top)))))
>>> d["statistics"]["nodes"], d["liveness"]["dead_markings"], d["boundedness"]["places"]["Top'B 1"]["upper"]
(2, [2], 1)
"""

from __future__ import annotations

import json
import re
import uuid
from typing import TYPE_CHECKING, Any

from .properties import property_decisions, property_evidence, property_name

if TYPE_CHECKING:
    from .standard import StandardReport

__all__ = ["render_json", "report_dict", "SCHEMA"]

#: the ``"schema"`` field of every JSON report: its format name and version
SCHEMA = "cpn-report/1"


def report_dict(report: StandardReport) -> dict[str, Any]:
    """The report as plain JSON-ready data (see the module docstring for the schema)."""
    st = report.statistics
    b = report.boundedness
    d: dict[str, Any] = {
        "schema": SCHEMA,
        "net": report.net_name,
        "statistics": {
            "nodes": st.nodes, "arcs": st.arcs, "seconds": round(st.seconds, 6), "status": st.status,
            "stop_reason": st.stop_reason, "scc_nodes": st.scc_nodes, "scc_arcs": st.scc_arcs,
            "scc_seconds": round(st.scc_seconds, 6), "backend": st.backend, "backend_note": st.backend_note,
        },
        "boundedness": {
            "places": {
                name: {"upper": up, "lower": low,
                       "upper_multiset": b.upper_multiset_text.get(name, ""),
                       "lower_multiset": b.lower_multiset_text.get(name, "")}
                for name, (up, low) in b.integer.items()
            },
            "max_tokens_in_place": b.max_tokens_in_place,
            "max_tokens_per_marking": b.max_tokens_per_marking,
        },
        "home": {"home_markings": list(report.home.home_markings), "all": report.home.all_nodes},
        "liveness": {
            "dead_markings": list(report.liveness.dead_markings),
            "dead_marking_markings": {str(n): dict(m) for n, m in report.liveness.dead_marking_texts.items()},
            "dead_transitions": list(report.liveness.dead_transitions),
            "live_transitions": list(report.liveness.live_transitions),
        },
        "fairness": {
            "transitions": dict(report.fairness.per_transition),
            "infinite_sequences": report.fairness.infinite_sequences,
        },
    }
    if report.properties:
        d["properties"] = [_property(r) for r in report.properties]
    return d


def _jsonable(v: Any) -> Any:
    """Token values as JSON: numbers, strings, booleans and null as they are, tuples as lists, else text."""
    if v is None or isinstance(v, (bool, str)):
        return v
    if isinstance(v, int):
        return int(v)
    if isinstance(v, float):
        return v
    if isinstance(v, (tuple, list)):
        return [_jsonable(x) for x in v]
    return repr(v)


def _property(r: Any) -> dict[str, Any]:
    text, holds, witness, counter, path = property_evidence(r)
    decisions = property_decisions(r)
    for d in decisions:
        d["values"] = {k: _jsonable(v) for k, v in d["values"].items()}
    instance: dict[str, Any] | None = None
    if decisions:
        instance = {}
        for d in decisions:
            for k, v in d["values"].items():
                instance.setdefault(k, v)
    return {"name": property_name(r), "formula": text, "holds": holds, "partial": bool(getattr(r, "partial", False)),
            "instance": instance, "decisions": decisions,
            "witness": witness, "counterexample": counter, "path": [repr(be) for be in path]}


def render_json(report: StandardReport, indent: int | None = 2) -> str:
    """The report as a JSON document.

    Long lists of node numbers (a state space where every node is a home
    marking lists millions) are written on one line each: the same document,
    made by :mod:`json`'s C encoder instead of its indenting one, which is
    pure Python and takes seconds per million numbers.
    """
    d = report_dict(report)
    if indent is None:
        return json.dumps(d, ensure_ascii=False) + "\n"
    return dumps_indented(d, indent) + "\n"


_ONE_LINE = 64  # lists of more integers than this are written on one line


def dumps_indented(value: Any, indent: int = 2) -> str:
    """``json.dumps(value, indent=indent)``, with each list of more than 64
    integers on one line.

    >>> print(dumps_indented({"a": list(range(70)), "b": [1, 2]}, 1)[:40])
    {
     "a": [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 1
    >>> json.loads(dumps_indented({"a": list(range(70))})) == {"a": list(range(70))}
    True
    """
    token = f"@cpn-list-{uuid.uuid4().hex}-"
    lists: list[str] = []

    def pack(x: Any) -> Any:
        if isinstance(x, dict):
            return {k: pack(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            if len(x) > _ONE_LINE and set(map(type, x)) == {int}:
                lists.append(json.dumps(list(x)))
                return f"{token}{len(lists) - 1}"
            return [pack(v) for v in x]
        return x

    text = json.dumps(pack(value), indent=indent, ensure_ascii=False)
    if not lists:
        return text
    return re.sub(f'"{re.escape(token)}(\\d+)"', lambda m: lists[int(m.group(1))], text)
