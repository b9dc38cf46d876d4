"""Reading the net-type independent part of a PNML document.

A PNML file holds ``<pnml><net id type>`` with one or more (nested) pages of
places, transitions, arcs and reference nodes, and, for high-level nets,
declarations.  This module parses the XML, merges the pages, resolves
``referencePlace`` / ``referenceTransition`` nodes to the node they stand for
and ignores graphics and tool-specific blocks.  The readers for P/T nets
(:mod:`cpn.pnml.reader_pt`) and symmetric nets
(:mod:`cpn.pnml.reader_symmetric`) build on the result.

>>> doc = parse_document('''<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml">
...   <net id="n" type="http://www.pnml.org/version-2009/grammar/ptnet">
...     <page id="p1"><place id="a"/><transition id="t"/></page>
...     <page id="p2"><referencePlace id="ra" ref="a"/><arc id="e" source="ra" target="t"/></page>
...   </net></pnml>''')
>>> doc.kind, [p.id for p in doc.places], [(a.source, a.target) for a in doc.arcs]
('pt', ['a'], [('a', 't')])
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import lru_cache

from ..gcpause import paused_gc
from .errors import PNMLError

__all__ = ["Node", "ArcNode", "Document", "parse_document", "local", "describe", "child", "children", "text_of",
           "integer", "net_kind", "MAX_STRUCTURE_DEPTH", "MAX_DIGITS"]

NET_TYPES = {
    "ptnet": "pt",
    "symmetricnet": "symmetric",
    # High-level nets are read with the symmetric-net reader: whatever goes beyond
    # symmetric nets is reported element by element as unsupported.
    "highlevelnet": "symmetric",
    "pt-hlpng": "symmetric",
}

#: the net type URIs of ISO/IEC 15909-2 (the whole URI is checked, not its last segment)
_TYPE_URI = re.compile(r"https?://www\.pnml\.org/version-2009/grammar/([a-z-]+?)(?:\.pntd)?/?")

#: the deepest nesting of elements inside one ``<structure>`` (a term or a sort) that is read;
#: the Model Checking Contest models nest at most 10 deep
MAX_STRUCTURE_DEPTH = 100

#: the most digits in a number of a PNML file (a count, a multiplicity, a range bound)
MAX_DIGITS = 30

_DECIMAL = re.compile(r"[+-]?[0-9]+")


def integer(text: str | None, where: str, what: str) -> int:
    """The integer written in *text*: ASCII digits with an optional sign, nothing else.

    ``1_0``, ``٣`` (an Arabic-Indic digit), ``1e3`` and blanks inside are
    refused, as is a number of more than :data:`MAX_DIGITS` digits.

    >>> integer(" 12 ", "<place>", "initial marking")
    12
    >>> integer("1_0", "<place>", "initial marking")
    Traceback (most recent call last):
    ...
    cpn.pnml.errors.PNMLError: <place>: initial marking '1_0' is not an integer; expected decimal digits 0-9
    """
    t = (text or "").strip()
    if not _DECIMAL.fullmatch(t):
        raise PNMLError(f"{where}: {what} {text!r} is not an integer; expected decimal digits 0-9")
    if len(t.lstrip("+-")) > MAX_DIGITS:
        raise PNMLError(f"{where}: {what} has {len(t.lstrip('+-'))} digits; at most {MAX_DIGITS} are read")
    return int(t)


def net_kind(net: ET.Element) -> str:
    """``"pt"`` or ``"symmetric"`` for the type URI of *net*, else :class:`PNMLError`."""
    ntype = net.get("type")
    if not ntype:
        raise PNMLError(f"{describe(net)} has no type attribute; expected a ptnet or symmetricnet type URI")
    m = _TYPE_URI.fullmatch(ntype.strip())
    if m is None or m.group(1) not in NET_TYPES:
        raise PNMLError(
            f"{describe(net)}: unknown net type {ntype!r}; expected "
            "http://www.pnml.org/version-2009/grammar/ptnet or .../symmetricnet"
        )
    return NET_TYPES[m.group(1)]


def check_depth(net: ET.Element, tags: frozenset[str] | None = None) -> None:
    """Refuse a ``<structure>`` nested deeper than :data:`MAX_STRUCTURE_DEPTH` (iteratively:
    the nesting itself must not exhaust the stack).  Only labels are walked; *tags* (the
    tags of the elements under *net*, :func:`element_tags`) tells at once that a P/T net has
    no structures."""
    if tags is None:
        tags = element_tags(net)
    if not any(local(t) == "structure" for t in tags):
        return  # a P/T net has no structures
    for tag in ("place", "transition", "arc", "declaration"):
        for owner in net.iterfind(f".//{{*}}{tag}"):
            for st in owner.iterfind(".//{*}structure"):
                stack = [(c, 1) for c in st]
                while stack:
                    el, depth = stack.pop()
                    if depth > MAX_STRUCTURE_DEPTH:
                        raise PNMLError(
                            f"{describe(owner)}: a term or sort nested more than {MAX_STRUCTURE_DEPTH} elements "
                            f"deep (at {describe(el)}); expected a shallower term"
                        )
                    stack.extend((c, depth + 1) for c in el)


def element_tags(el: ET.Element) -> frozenset[str]:
    """The distinct tags (with their namespaces) of *el* and the elements under it: one pass,
    after which a question such as "has the net a ``<structure>``?" costs nothing.

    >>> sorted(element_tags(ET.fromstring("<net><page><place/><place/></page></net>")))
    ['net', 'page', 'place']
    """
    return frozenset({e.tag for e in el.iter()})


@lru_cache(maxsize=4096)
def local(tag: str) -> str:
    """The tag without its XML namespace (memoised: a document repeats a few tags many times).

    >>> local("{http://www.pnml.org/version-2009/grammar/pnml}place"), local("place")
    ('place', 'place')
    """
    return tag.rsplit("}", 1)[-1] if "}" in tag else tag


def describe(el: ET.Element) -> str:
    """``<tag id="...">`` for error messages (the id, or the attributes)."""
    tag = local(el.tag)
    if el.get("id") is not None:
        return f'<{tag} id="{el.get("id")}">'
    attrs = " ".join(f'{k}="{v}"' for k, v in el.attrib.items())
    return f"<{tag}{' ' + attrs if attrs else ''}>"


def children(el: ET.Element, tag: str | None = None) -> list[ET.Element]:
    """Child elements (namespace-free tag *tag*), graphics and tool-specific blocks skipped."""
    out = []
    for c in el:
        t = local(c.tag)
        if t in ("graphics", "toolspecific"):
            continue
        if tag is None or t == tag:
            out.append(c)
    return out


def child(el: ET.Element, tag: str) -> ET.Element | None:
    """The first child element with tag *tag*, or None."""
    for c in el:
        if local(c.tag) == tag:
            return c
    return None


def text_of(el: ET.Element | None) -> str | None:
    """The ``<text>`` of a label element (stripped), or None."""
    if el is None:
        return None
    t = child(el, "text")
    if t is None or t.text is None:
        return None
    return t.text.strip()


@dataclass
class Node:
    """A place or transition of the net (after merging pages)."""

    id: str
    kind: str  # "place" | "transition"
    element: ET.Element
    name: str | None = None


@dataclass
class ArcNode:
    """An arc; ``source`` and ``target`` are already resolved to place/transition ids."""

    id: str
    source: str
    target: str
    element: ET.Element


@dataclass
class Document:
    """A PNML net, its pages merged and reference nodes resolved."""

    net_id: str
    kind: str  # "pt" | "symmetric"
    net_type: str
    element: ET.Element
    name: str | None = None
    places: list[Node] = field(default_factory=list)
    transitions: list[Node] = field(default_factory=list)
    arcs: list[ArcNode] = field(default_factory=list)
    declarations: list[ET.Element] = field(default_factory=list)
    nodes: dict[str, Node] = field(default_factory=dict)
    #: the distinct tags of the elements under the net (:func:`element_tags`); None: not collected
    tags: frozenset[str] | None = None


def _parse_xml(text: str | bytes) -> ET.Element:
    try:
        return ET.fromstring(text)
    except ET.ParseError as e:
        line, col = getattr(e, "position", (None, None))
        raise PNMLError(f"bad XML (not well-formed) at line {line}, column {col}: {e}") from None


def parse_document(text: str | bytes, net_id: str | None = None) -> Document:
    """Parse PNML text into a :class:`Document`.

    *net_id* chooses a net when the file holds several (default: the only one).
    """
    with paused_gc():  # the tree and the nodes are millions of objects for a large net (cpn.gcpause)
        root = _parse_xml(text)
        net = _choose_net(root, net_id)
        nid = net.get("id")
        if not nid:
            raise PNMLError("<net> has no id attribute; expected <net id=\"...\" type=\"...\">")
        kind = net_kind(net)
        tags = element_tags(net)
        check_depth(net, tags)
        doc = Document(nid, kind, net.get("type"), net, name=text_of(child(net, "name")), tags=tags)  # type: ignore[arg-type]
        refs: dict[str, tuple[str, str, ET.Element]] = {}  # id -> (kind, ref, element)
        raw_arcs = _visit_pages(net, doc, refs)
        _resolve_arcs(doc, refs, raw_arcs)
    return doc


def _choose_net(root: ET.Element, net_id: str | None) -> ET.Element:
    if local(root.tag) != "pnml":
        raise PNMLError(f"the root element is {describe(root)}, expected <pnml>")
    nets = [c for c in root if local(c.tag) == "net"]
    if not nets:
        raise PNMLError("the <pnml> element contains no <net>")
    if net_id is not None:
        chosen = [n for n in nets if n.get("id") == net_id]
        if not chosen:
            raise PNMLError(f"no <net id=\"{net_id}\">; the file has {[n.get('id') for n in nets]}")
        return chosen[0]
    if len(nets) > 1:
        raise PNMLError(
            f"the file holds {len(nets)} nets {[n.get('id') for n in nets]}; choose one with net_id="
        )
    return nets[0]


def _visit_pages(net: ET.Element, doc: Document, refs: dict[str, tuple[str, str, ET.Element]]) -> list[ET.Element]:
    """Note the nodes of every page (pages nest arbitrarily deep: an explicit stack, in
    document order) in *doc* and *refs*; the arcs, unresolved."""
    raw_arcs: list[ET.Element] = []
    seen: dict[str, ET.Element] = {}
    nodes = doc.nodes
    places, transitions = doc.places, doc.transitions
    note_arc = raw_arcs.append
    loc = local

    def note_id(el: ET.Element) -> str:
        i = el.get("id")
        if not i:
            raise PNMLError(f"{describe(el)} has no id attribute; every {local(el.tag)} needs one")
        if i in seen:
            raise PNMLError(f"duplicate id {i!r}: {describe(seen[i])} and {describe(el)}")
        seen[i] = el
        return i

    todo = [iter(net)]
    while todo:
        for el in todo[-1]:
            tag = loc(el.tag)
            if tag == "arc" or tag == "place" or tag == "transition":
                i = el.get("id")
                if not i or i in seen:
                    note_id(el)  # raises
                seen[i] = el  # type: ignore[index]
                if tag == "arc":
                    note_arc(el)
                    continue
                name = None
                for c in el:  # text_of(child(el, "name")), inline
                    if loc(c.tag) == "name":
                        name = text_of(c)
                        break
                node = Node(i, tag, el, name)  # type: ignore[arg-type]
                nodes[i] = node  # type: ignore[index]
                (places if tag == "place" else transitions).append(node)
            elif tag == "page":
                note_id(el)
                todo.append(iter(el))
                break  # into the page; the loop over this level resumes after it
            elif tag in ("referencePlace", "referenceTransition"):
                i = note_id(el)
                ref = el.get("ref")
                if not ref:
                    raise PNMLError(f"{describe(el)} has no ref attribute; expected the id of a node")
                refs[i] = ("place" if tag == "referencePlace" else "transition", ref, el)
            elif tag == "declaration":
                doc.declarations.append(el)
            # name, graphics, toolspecific and unknown labels are ignored
        else:
            todo.pop()
    return raw_arcs


def _resolve_arcs(doc: Document, refs: dict[str, tuple[str, str, ET.Element]], raw_arcs: list[ET.Element]) -> None:
    """Append the arcs to *doc*, their ends resolved through reference nodes and checked."""
    nodes = doc.nodes

    def resolve(i: str, where: ET.Element) -> Node:
        path = [i]
        while i in refs:
            kind, ref, el = refs[i]
            if ref in path:
                raise PNMLError(f"{describe(el)}: reference cycle {' -> '.join(path + [ref])}")
            if ref in nodes and nodes[ref].kind != kind:
                raise PNMLError(f"{describe(el)} refers to {ref!r}, which is a {nodes[ref].kind}, expected a {kind}")
            if ref not in nodes and ref not in refs:
                raise PNMLError(f"{describe(el)} refers to {ref!r}, which is no {kind} of the net")
            path.append(ref)
            i = ref
        if i not in nodes:
            raise PNMLError(f"{describe(where)} refers to {i!r}, which is no place or transition of the net")
        return nodes[i]

    get = nodes.get
    out = doc.arcs.append
    for el in raw_arcs:
        src = el.get("source")
        tgt = el.get("target")
        if not src or not tgt:
            raise PNMLError(f"{describe(el)} has no {'source' if not src else 'target'} attribute")
        # a place or transition (not a reference: ids are unique) is looked up at once
        s = get(src) or resolve(src, el)
        t = get(tgt) or resolve(tgt, el)
        if s.kind == t.kind:
            raise PNMLError(
                f"{describe(el)} connects {s.kind} {s.id!r} to {t.kind} {t.id!r}; "
                "an arc must connect a place and a transition"
            )
        out(ArcNode(el.get("id"), s.id, t.id, el))  # type: ignore[arg-type]


def node_names(nodes: list[Node]) -> dict[str, str]:
    """Engine names for PNML nodes: the ``<name>`` when it is unique among
    *nodes*, else the id; quotes (which the engine reserves) become ``_``.

    >>> import xml.etree.ElementTree as ET
    >>> e = ET.Element("place")
    >>> node_names([Node("p1", "place", e, "A"), Node("p2", "place", e, "A"), Node("p3", "place", e, "B")])
    {'p1': 'p1', 'p2': 'p2', 'p3': 'B'}
    """
    names = [n.name.replace("'", "_").strip() if n.name else "" for n in nodes]  # quotes made _, blanks stripped
    ids = [n.id.replace("'", "_").strip() for n in nodes]
    count: dict[str, int] = {}
    for nm in names:
        if nm:
            count[nm] = count.get(nm, 0) + 1
    id_set = set(ids)
    out: dict[str, str] = {}
    for n, nm, i in zip(nodes, names, ids):
        out[n.id] = nm if nm and count[nm] == 1 and (nm == i or nm not in id_set) else i
    return out


def module_name(doc: Document) -> str:
    """A module name for the net: its id, quotes replaced."""
    return doc.net_id.replace("'", "_")
