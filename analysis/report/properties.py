"""Checked CTL properties as the report shows them: text, verdict, evidence, deciding values.

A property is anything with ``holds`` (an :class:`analysis.logic.ctl.CTLResult` or alike);
formulas and formula texts given to a report are checked here (:func:`checked`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..logic.ctl import check

__all__ = ['property_evidence', 'property_name', 'property_decisions', 'checked']


def property_evidence(r: Any) -> tuple[str, bool, list[int] | None, list[int] | None, list[Any]]:
    """``(formula text, holds, witness nodes, counterexample nodes, path)`` of a
    checked property (an :class:`analysis.logic.ctl.CTLResult` or alike)."""
    f = getattr(r, "formula", r)
    text = f.pretty() if callable(getattr(f, "pretty", None)) else f.text() if callable(getattr(f, "text", None)) \
        else str(f)
    holds = bool(getattr(r, "holds", False))
    kind = getattr(r, "kind", None)
    nodes = getattr(r, "nodes", None)
    witness = getattr(r, "witness", None)
    counter = getattr(r, "counterexample", None)
    if kind == "witness" and nodes is not None:
        witness = nodes
    elif kind == "counterexample" and nodes is not None:
        counter = nodes
    witness = None if witness is None else [int(n) for n in witness]
    counter = None if counter is None else [int(n) for n in counter]
    return text, holds, witness, counter, list(getattr(r, "path", None) or [])


def property_name(r: Any) -> str | None:
    """The name a checked property was given (``check(..., name=...)``, a net's declared properties)."""
    name = getattr(r, "name", None)
    return name if isinstance(name, str) and name else None


def property_decisions(r: Any) -> list[dict[str, Any]]:
    """The quantifier values that decide a checked property, outermost first:
    ``[{"values": {var: value}, "text": "(c, k) = (2, 0)", "instance": formula text,
    "node": int, "holds": bool}]`` (empty when no quantifier decided)."""
    out = []
    for d in getattr(r, "decisions", None) or ():
        out.append({"values": dict(d.values), "text": d.value_text(), "instance": d.instance.pretty(),
                    "node": int(d.node), "holds": bool(d.holds)})
    return out


def checked(properties: Any, ss: Any) -> tuple[Any, ...]:
    """Checked results from results, formulas or texts, or a mapping ``{name: any of those}``."""
    if isinstance(properties, Mapping):
        items = [(str(k), v) for k, v in properties.items()]
    elif isinstance(properties, (str, bytes)):
        items = [(None, properties)]
    else:
        items = [(None, p) for p in properties]
    out = []
    for name, p in items:
        if not hasattr(p, "holds"):
            p = check(ss, p, name=name)
        elif name and not property_name(p):
            try:
                p.name = name
            except AttributeError:
                pass
        out.append(p)
    return tuple(out)

