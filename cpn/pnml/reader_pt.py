"""Reading P/T nets (``ptnet``) as coloured nets over :data:`cpn.UNIT`.

Each place gets the colour set UNIT and holds ``n`()`` tokens; an arc of
weight *n* gets the inscription ``n * Const(())``.  A missing initial marking
is 0 and a missing inscription is 1.

>>> from cpn.pnml.document import parse_document
>>> doc = parse_document('''<pnml><net id="n" type="http://www.pnml.org/version-2009/grammar/ptnet"><page id="g">
...   <place id="p"><initialMarking><text>2</text></initialMarking></place>
...   <transition id="t"/>
...   <arc id="a" source="p" target="t"><inscription><text>2</text></inscription></arc>
... </page></net></pnml>''')
>>> net = build_pt(doc)
>>> [len(m) for m in net.initial_state.marking], len(net.successors(net.initial_state))
([2], 1)
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from ..colours import UNIT
from ..gcpause import paused_gc
from ..inscriptions import Const, Copies
from ..module import Module
from ..multiset import MultiSet
from ..net import Net
from .document import Document, child, describe, integer, local, module_name, node_names, text_of
from .errors import PNMLError

__all__ = ["build_pt_module", "build_pt", "natural"]


def natural(owner: ET.Element, label: str, default: int, positive: bool) -> int:
    """The integer in ``<label><text>n</text></label>`` of *owner* (or *default* when absent)."""
    lab = child(owner, label)
    if lab is None:
        return default
    text = text_of(lab)
    if text is None:
        raise PNMLError(f"{describe(owner)}: <{label}> has no <text>; expected <{label}><text>n</text></{label}>")
    n = integer(text, describe(owner), f"<{label}> text")
    if n < (1 if positive else 0):
        raise PNMLError(
            f"{describe(owner)}: <{label}> is {n}; expected a {'positive' if positive else 'non-negative'} integer"
        )
    return n


#: labels of high-level nets; in a net typed ptnet they mean the type URI is wrong
_HIGH_LEVEL = {"place": ("type", "hlinitialMarking"), "arc": ("hlinscription",), "transition": ("condition",)}
_LABELS = frozenset(label for labels in _HIGH_LEVEL.values() for label in labels)


def _refuse_high_level(doc: Document) -> None:
    """A ``ptnet`` with high-level labels is not read as a P/T net with those labels ignored."""
    if doc.tags is not None and not doc.declarations and not any(local(t) in _LABELS for t in doc.tags):
        return  # no element has a high-level label's tag (one look at the document's distinct tags)
    found = [(el, local(c.tag)) for el in doc.element.iter() if local(el.tag) in _HIGH_LEVEL
             for c in el if local(c.tag) in _HIGH_LEVEL[local(el.tag)]]
    if doc.declarations:
        found.insert(0, (doc.element, "declaration"))
    if found:
        el, label = found[0]
        raise PNMLError(
            f"{describe(el)} has <{label}>, a high-level label, but the net type is {doc.net_type!r} (a P/T net); "
            f"expected <initialMarking>/<inscription> with <text>, or the net type "
            f"http://www.pnml.org/version-2009/grammar/symmetricnet"
        )


def build_pt_module(doc: Document) -> Module:
    """The module of a P/T net document."""
    with paused_gc():  # a large net is millions of objects (cpn.gcpause)
        _refuse_high_level(doc)
        top = Module(module_name(doc))
        pnames = node_names(doc.places)
        tnames = node_names(doc.transitions)
        places = {}
        for node in doc.places:
            el = node.element
            n = natural(el, "initialMarking", 0, positive=False) if len(el) else 0
            places[node.id] = top.place(pnames[node.id], UNIT, init=MultiSet({(): n}))
        transitions = {node.id: top.transition(tnames[node.id]) for node in doc.transitions}
        weights: dict[int, object] = {1: Const(())}  # one inscription object per weight: double arcs are recognised
        arcs = []
        for arc in doc.arcs:
            el = arc.element
            w = natural(el, "inscription", 1, positive=True) if len(el) else 1  # no child: no <inscription>
            ins = weights.get(w)
            if ins is None:
                ins = weights[w] = Copies(w, Const(()))
            if arc.source in places:
                arcs.append((places[arc.source], transitions[arc.target], ins))
            else:
                arcs.append((transitions[arc.source], places[arc.target], ins))
        top.add_arcs(arcs)
    return top


def build_pt(doc: Document) -> Net:
    """The compiled net of a P/T net document."""
    return Net(build_pt_module(doc), name=doc.net_id)
