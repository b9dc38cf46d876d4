"""The standard report of a reduced state space: what is preserved, and the rest refused.

:func:`reduced_report` is what :func:`analysis.standard_report` gives for a
state space explored with ``reduce=``.  It has CPN Tools' five sections; a
section the reduction does not preserve holds the refusal instead of an
answer, and every rendering says so.  The statistics name the reduction,
what it preserves, and, for symmetry, the full state space's node and arc
counts (orbit sizes summed).

:func:`section` is the hook of the report's section functions
(:func:`analysis.boundedness`, ...): it refuses a section that is not
preserved, computes one that the reduction answers in its own way (the
multiset bounds of a symmetry quotient, every section of a sweep-line
run), and otherwise lets the section be computed from the reduced graph.
"""

from __future__ import annotations

import copy
import html as _html
import json
import time as _time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from .errors import ReductionRefused

if TYPE_CHECKING:
    from .errors import Reduction

__all__ = ["ReducedReport", "Refused", "reduced_report", "section"]


@dataclass(frozen=True)
class Refused:
    """A report section that the reduction does not preserve."""

    section: str
    message: str

    def __bool__(self) -> bool:
        return False


def _plain(ss: Any) -> Any:
    """*ss* without its reduction: the section functions then compute from its graph as is."""
    c = copy.copy(ss)
    c.reduction = None
    return c


def section(ss: Any, name: str) -> Any:
    """The section *name* (``"boundedness"``, ``"home"``, ``"liveness"``,
    ``"fairness"``) of reduced *ss*; raises :class:`ReductionRefused` if it is
    not preserved."""
    r: Reduction = ss.reduction
    if hasattr(ss, "sweep_section"):
        return ss.sweep_section(name)
    if name == "liveness":
        for part in ("dead markings", "dead transitions", "live transitions"):
            r.require(part)
    else:
        r.require(name)
    from ..report import sections as rep

    plain = _plain(ss)
    if name == "boundedness" and r.symmetric:
        from .symmetry import symmetric_boundedness

        return symmetric_boundedness(ss, rep.boundedness(plain))
    fn = {"boundedness": rep.boundedness, "home": rep.home_properties, "liveness": rep.liveness,
          "fairness": rep.fairness}[name]
    return fn(plain)


@dataclass(frozen=True)
class ReducedReport:
    """The standard report of a reduced state space (see the module docstring)."""

    net_name: str
    reduction: Reduction
    statistics: Any
    boundedness: Any
    home: Any
    dead_markings: Any                 # tuple of node numbers, or Refused
    dead_marking_texts: dict
    dead_transitions: Any              # tuple of names, or Refused
    live_transitions: Any
    num_transitions: int
    fairness: Any
    full_nodes: int | None = None      # symmetry: orbit sizes summed
    full_arcs: int | None = None
    properties: tuple = field(default=())
    refused_properties: tuple = field(default=())   # (formula text, message)
    extra: dict = field(default_factory=dict)

    @property
    def liveness(self) -> Any:
        """The liveness section as :class:`analysis.report.LivenessProperties` (or :class:`Refused`)."""
        for part in (self.dead_markings, self.dead_transitions, self.live_transitions):
            if isinstance(part, Refused):
                return part
        from ..report.sections import LivenessProperties

        return LivenessProperties(self.dead_markings, self.dead_transitions, self.live_transitions,
                                  self.num_transitions, self.dead_marking_texts)

    # -- renderings ------------------------------------------------------------------
    def text(self, *, source: str | None = None, generated: str | None = None) -> str:
        # Long by design: the reduced report's text, section by section in CPN Tools' order.
        from ..report.render_text import _multiset_lines, _named, _node_list, _property_lines, _secs, _title

        st = self.statistics
        r = self.reduction
        out = ["CPN Tools state space report for:", source or self.net_name,
               f"Report generated: {generated or _time.strftime('%a %b %d %H:%M:%S %Y')}"]
        out += _title("Statistics")
        status = st.status if not st.stop_reason or st.status == "Full" else f"{st.status} ({st.stop_reason})"
        out += ["", f"  State Space ({r.title()})", f"     Nodes:  {st.nodes}", f"     Arcs:   {st.arcs}",
                f"     Secs:   {_secs(st.seconds)}", f"     Status: {status}", f"     Backend: {st.backend}"]
        if self.full_nodes is not None:
            out += ["", "  Full State Space (orbit sizes summed)", f"     Nodes:  {self.full_nodes}",
                    f"     Arcs:   {self.full_arcs}"]
        for k, v in self.extra.items():
            out += [f"     {k}: {v}"]
        if st.scc_nodes is not None:
            out += ["", "  Scc Graph (of the reduced graph)", f"     Nodes:  {st.scc_nodes}",
                    f"     Arcs:   {st.scc_arcs}", f"     Secs:   {_secs(st.scc_seconds)}"]
        out += ["", "  Reduction", f"     Method:    {r.name}",
                f"     Preserves: {', '.join(r.preserves) or 'no report section'}"]
        out += _wrap(f"CTL: {r.formulas}", "     ")
        for k, v in r.info.items():
            if k in ("permuted places",):
                continue
            out += _wrap(f"{k}: {_show(v)}", "     ")
        if st.status != "Full":
            out += ["", f"  Warning: the state space is Partial ({st.stop_reason}): the sections below",
                    "  describe the explored part only."]

        out += _title("Boundedness Properties")
        b = self.boundedness
        if isinstance(b, Refused):
            out += _refused_lines(b)
        else:
            out += ["", "  Best Integer Bounds", " " * 28 + "Upper      Lower"]
            for name, (up, low) in b.integer.items():
                out += _named(name, f"    {str(up).ljust(11)}{low}")
            out += ["", "  Best Upper Multi-set Bounds"]
            for name, text in b.upper_multiset_text.items():
                out += _multiset_lines(name, text)
            out += ["", "  Best Lower Multi-set Bounds"]
            for name, text in b.lower_multiset_text.items():
                out += _multiset_lines(name, text)

        out += _title("Home Properties")
        h = self.home
        if isinstance(h, Refused):
            out += _refused_lines(h)
        else:
            out += ["", "  Home Markings"]
            out += ["     All"] if h.all_nodes else _node_list(h.home_markings, what="home markings")

        out += _title("Liveness Properties")
        d = self.dead_markings
        if isinstance(d, Refused):
            out += _refused_lines(d)
        else:
            head = "  Dead Markings" + (" (representatives of orbits)" if r.symmetric else "")
            if "sweep" in r.methods:
                head = "  Dead Markings (found by the sweep, numbered in the order found)"
            elif r.methods == ("stubborn",) or "stubborn" in r.methods:
                head += " (the full state space's, numbered as in the reduced graph)"
            out += ["", head] + _node_list(d, what="dead markings")
            for n, marking in list(self.dead_marking_texts.items())[:3]:
                out += [f"     Dead marking {n}:"]
                out += [f"       {place}: {text}" for place, text in marking] or ["       (empty)"]
        out += ["", "  Dead Transition Instances"]
        if isinstance(self.dead_transitions, Refused):
            out += _refused_lines(self.dead_transitions, head=False)
        else:
            out += ["     " + n for n in self.dead_transitions] or ["     None"]
        out += ["", "  Live Transition Instances"]
        lv = self.live_transitions
        if isinstance(lv, Refused):
            out += _refused_lines(lv, head=False)
        elif lv and len(lv) == self.num_transitions:
            out += ["     All"]
        else:
            out += ["     " + n for n in lv] or ["     None"]

        out += _title("Fairness Properties")
        f = self.fairness
        if isinstance(f, Refused):
            out += _refused_lines(f)
        elif not f.infinite_sequences:
            out += ["     No infinite occurrence sequences."]
        else:
            for name, verdict in f.per_transition.items():
                out += _named(name, verdict)
        if self.properties or self.refused_properties:
            out += _title("Properties")
            for p in self.properties:
                out += _property_lines(p)
            for text, why in self.refused_properties:
                out += [""] + _wrap(f"{text}: not checked: {why}", "     ")
        return "\n".join(out) + "\n"

    def to_dict(self) -> dict[str, Any]:
        from ..report.render_json import SCHEMA, _property

        st = self.statistics
        r = self.reduction

        def part(x: Any, fn: Any) -> Any:
            return {"refused": x.message} if isinstance(x, Refused) else fn(x)

        d: dict[str, Any] = {
            "schema": SCHEMA, "net": self.net_name,
            "statistics": {"nodes": st.nodes, "arcs": st.arcs, "seconds": round(st.seconds, 6), "status": st.status,
                           "stop_reason": st.stop_reason, "scc_nodes": st.scc_nodes, "scc_arcs": st.scc_arcs,
                           "scc_seconds": round(st.scc_seconds, 6) if st.scc_seconds is not None else None,
                           "backend": st.backend, "backend_note": st.backend_note,
                           "full_nodes": self.full_nodes, "full_arcs": self.full_arcs,
                           **{k: v for k, v in self.extra.items()}},
            "reduction": {"methods": list(r.methods), "title": r.title(), "preserves": list(r.preserves), "formulas": r.formulas,
                          "info": {k: _jsonable(v) for k, v in r.info.items() if k != "permuted places"}},
            "boundedness": part(self.boundedness, lambda b: {
                "places": {name: {"upper": up, "lower": low,
                                  "upper_multiset": b.upper_multiset_text.get(name, ""),
                                  "lower_multiset": b.lower_multiset_text.get(name, "")}
                           for name, (up, low) in b.integer.items()},
                "max_tokens_in_place": b.max_tokens_in_place, "max_tokens_per_marking": b.max_tokens_per_marking}),
            "home": part(self.home, lambda h: {"home_markings": list(h.home_markings), "all": h.all_nodes}),
            "liveness": {
                "dead_markings": part(self.dead_markings, list),
                "dead_marking_markings": {str(n): dict(m) for n, m in self.dead_marking_texts.items()},
                "dead_transitions": part(self.dead_transitions, list),
                "live_transitions": part(self.live_transitions, list),
            },
            "fairness": part(self.fairness, lambda f: {"transitions": dict(f.per_transition),
                                                       "infinite_sequences": f.infinite_sequences}),
        }
        if self.properties:
            d["properties"] = [_property(p) for p in self.properties]
        if self.refused_properties:
            d["refused_properties"] = [{"formula": t, "refused": m} for t, m in self.refused_properties]
        return d

    def json(self, indent: int | None = 2) -> str:
        from ..report.render_json import dumps_indented

        if indent is None:
            return json.dumps(self.to_dict(), ensure_ascii=False) + "\n"
        return dumps_indented(self.to_dict(), indent) + "\n"

    def html(self, ss: Any = None, **kwargs: Any) -> str:
        """The report as one self-contained page (:func:`analysis.report.html.render_html`, given
        *ss*, the reduced state space): the reduction named, preserved sections as tables with
        the full state space's figures where the reduction gives them, the others marked refused.
        Without *ss*, a page with the text report."""
        if ss is not None:
            from ..report.html import render_html

            return render_html(self, ss, **kwargs)
        title = f"State space report: {self.net_name} ({self.reduction.title()})"
        return ("<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
                f"<title>{_html.escape(title)}</title><style>body{{font-family:sans-serif;margin:2em}}"
                "pre{background:#f6f6f6;padding:1em}</style></head><body>"
                f"<h1>{_html.escape(title)}</h1><p>{_html.escape(self.reduction.describe())}</p>"
                f"<pre>{_html.escape(self.text())}</pre></body></html>\n")

    def __str__(self) -> str:
        return self.text()


def _wrap(text: str, indent: str) -> list[str]:
    import textwrap

    return textwrap.wrap(text, width=100, initial_indent=indent, subsequent_indent=indent + "  ",
                         break_long_words=False, break_on_hyphens=False) or [indent]


def _refused_lines(x: Refused, head: bool = True) -> list[str]:
    return ([""] if head else []) + _wrap(f"Not preserved {x.message}", "     ")


def _show(v: Any) -> str:
    if isinstance(v, (tuple, list)):
        return ", ".join(str(x) for x in v) or "none"
    return str(v)


def _jsonable(v: Any) -> Any:
    if isinstance(v, (tuple, list)):
        return [_jsonable(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    return str(v)


def _try(r: Reduction, what: str, fn: Any) -> Any:
    try:
        return fn()
    except ReductionRefused:
        return Refused(what, r.short(what))


def reduced_report(ss: Any, properties: Any = ()) -> ReducedReport:
    """The standard report of reduced *ss* (a state space explored with
    ``reduce=``, or a sweep-line result): preserved sections answered, the
    others :class:`Refused`; *properties* as for :func:`analysis.standard_report`,
    those the reduction does not preserve listed as refused."""
    from ..report import sections as rep

    r: Reduction = ss.reduction
    if hasattr(ss, "sweep_report"):
        return ss.sweep_report(properties)
    checked, refused = _properties(ss, properties)
    stats = rep.statistics(_plain(ss))
    plain = _plain(ss)

    def dead() -> tuple:
        r.require("dead markings")
        return tuple(plain.dead_markings())

    def dead_t() -> tuple:
        r.require("dead transitions")
        return rep.liveness(plain).dead_transitions

    def live_t() -> tuple:
        r.require("live transitions")
        return rep.liveness(plain).live_transitions

    d = _try(r, "the dead markings", dead)
    texts = {n: rep.marking_text(plain, n) for n in d[:rep.DEAD_MARKINGS_SHOWN]} if not isinstance(d, Refused) \
        else {}
    full_nodes = r.info.get("full nodes")
    full_arcs = r.info.get("full arcs")
    return ReducedReport(
        ss.net.name, r, stats,
        _try(r, "boundedness", lambda: section(ss, "boundedness")),
        _try(r, "the home markings", lambda: section(ss, "home")),
        d, texts, _try(r, "the dead transition instances", dead_t), _try(r, "the live transition instances", live_t),
        len(ss.net.transitions), _try(r, "fairness", lambda: section(ss, "fairness")),
        full_nodes, full_arcs, checked, refused,
    )


def _properties(ss: Any, properties: Any) -> tuple[tuple, tuple]:
    """Checked results, and ``(text, why)`` of those refused."""
    from collections.abc import Mapping

    if isinstance(properties, Mapping):
        items = [(str(k), v) for k, v in properties.items()]
    elif isinstance(properties, (str, bytes)):
        items = [(None, properties)]
    else:
        items = [(None, p) for p in properties]
    out, refused = [], []
    for name, p in items:
        if hasattr(p, "holds"):
            out.append(p)
            continue
        from ..logic.ctl import check

        try:
            out.append(check(ss, p, name=name))
        except ReductionRefused as e:
            text = p if isinstance(p, str) else getattr(p, "pretty", lambda: str(p))()
            refused.append(((f"{name}: " if name else "") + text, getattr(e, "reason", None) or str(e)))
    return tuple(out), tuple(refused)
