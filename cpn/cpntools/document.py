"""Reading the XML of a CPN Tools ``.cpn`` file (DTD format 5) into plain data.

A ``.cpn`` file is ``<workspaceElements><cpnet>`` with a ``<globbox>`` of
declarations (``<color>``, ``<var>``, ``<ml>``, ``<globref>``, ``<channel>``,
nested in ``<block>`` s), ``<page>`` s of ``<place>``, ``<trans>`` and
``<arc>`` elements, ``<fusion>`` sets, the ``<instances>`` tree and
``<monitorblock>`` s.  Graphics are ignored.  The XML is parsed without
entity expansion: a document that declares entities is refused (no
"billion laughs"), and external DTDs are never fetched.

>>> doc = parse_document(b'''<?xml version="1.0"?><workspaceElements><cpnet><globbox>
...   <color id="c"><id>E</id><enum><id>e</id></enum></color></globbox>
...   <page id="p"><pageattr name="Top"/>
...     <place id="a"><text>Ready
... Now</text><type><text>E</text></type><initmark><text>1`e</text></initmark></place>
...     <trans id="t"><text>Go</text><cond><text/></cond></trans>
...     <arc id="x" orientation="PtoT"><transend idref="t"/><placeend idref="a"/><annot><text>e</text></annot></arc>
...   </page><instances><instance id="i" page="p"/></instances></cpnet></workspaceElements>''')
>>> [(p.name, p.type, p.init) for p in doc.pages["p"].places], doc.prime_pages
([('Ready_Now', 'E', '1`e')], ['p'])
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

from .errors import CPNToolsError

__all__ = ["CpnDocument", "Page", "PlaceElement", "TransElement", "ArcElement", "Declaration", "Monitor",
           "parse_document", "cpn_name"]

PORT_TYPES = {"In": "in", "Out": "out", "I/O": "io"}


def cpn_name(text: str | None, fallback: str) -> str:
    """The name CPN Tools gives a node in reports: its text with each run of
    white space replaced by ``_`` (``"Packets\\nTo Send"`` -> ``Packets_To_Send``).

    >>> cpn_name(" Receive\\n Packet ", "ID1")
    'Receive_Packet'
    """
    name = re.sub(r"\s+", "_", (text or "").strip()).replace("'", "_")
    return name or fallback


def _text(el: ET.Element | None) -> str:
    """The ``<text>`` of an inscription element (empty when absent)."""
    if el is None:
        return ""
    t = el.find("text")
    if t is None or t.text is None:
        return ""
    return t.text


@dataclass
class Declaration:
    """One declaration of the ``<globbox>``: a ``<color>``, ``<var>``, ``<ml>``, ``<globref>`` or
    ``<channel>`` (its *kind*), with its XML *element*, the *text* CPN Tools shows and the name of
    the ``<block>`` it is in."""

    kind: str  # color var ml globref channel
    element: ET.Element
    id: str
    text: str  # what CPN Tools shows (the layout, or the ML text)
    block: str = ""


@dataclass
class PlaceElement:
    """A ``<place>`` of a page: its *name* (:func:`cpn_name` of its *text*), colour set *type*,
    initial marking *init* (CPN ML text), *port* kind (``"in"``, ``"out"``, ``"io"`` or ``None``)
    and *fusion* set."""

    id: str
    name: str
    text: str
    type: str
    init: str
    port: str | None
    fusion: str | None
    page: str


@dataclass
class TransElement:
    """A ``<trans>`` of a page: its inscriptions as CPN ML text (*guard*, *time*, *code*,
    *priority*, *channel*) and, for a substitution transition, its *subpage* and the ``(port,
    socket)`` place ids of *portsock*."""

    id: str
    name: str
    text: str
    guard: str
    time: str
    code: str
    priority: str
    channel: str
    subpage: str | None
    portsock: list[tuple[str, str]]
    page: str


@dataclass
class ArcElement:
    """An ``<arc>``: its *orientation* (``"PtoT"``, ``"TtoP"``, ``"BOTHDIR"``; CPN Tools 4 also
    writes inhibitor and reset arcs), the *trans* and *place* ids it joins and its inscription
    *annot* (CPN ML text)."""

    id: str
    orientation: str
    trans: str
    place: str
    annot: str
    page: str


@dataclass
class Page:
    """A ``<page>``: its places, transitions and arcs (:attr:`empty` when it has no node)."""

    id: str
    name: str
    places: list[PlaceElement] = field(default_factory=list)
    transitions: list[TransElement] = field(default_factory=list)
    arcs: list[ArcElement] = field(default_factory=list)

    @property
    def empty(self) -> bool:
        return not self.places and not self.transitions


@dataclass
class Monitor:
    """A monitor of a ``<monitorblock>``: its *type*, the ``(node id, page instance id)`` *nodes* it
    observes, its ML functions by name (*declarations*) and *options*."""

    id: str
    name: str
    type: str
    description: str
    nodes: list[tuple[str, str]]  # (node id, page instance id)
    element: ET.Element
    disabled: bool = False
    declarations: dict[str, str] = field(default_factory=dict)  # "Predicate" -> ML text
    options: dict[str, str] = field(default_factory=dict)


@dataclass
class CpnDocument:
    """A whole ``.cpn`` file as plain data (:func:`parse_document`): declarations, pages by id, the
    instance tree of the prime pages, monitors."""

    declarations: list[Declaration]
    pages: dict[str, Page]
    #: (page id, [(transition id, child tree), ...]) for each prime page instance
    instances: list[tuple[str, list]]
    monitors: list[Monitor]
    version: str = ""
    #: page instance id -> (page id, instance number), numbered in pre-order as CPN Tools does
    page_instances: dict[str, tuple[str, int]] = field(default_factory=dict)

    @property
    def prime_pages(self) -> list[str]:
        return [p for p, _ in self.instances]


def _parse_xml(data: bytes | str) -> ET.Element:
    raw = data.encode("latin-1", "replace") if isinstance(data, str) else data
    head = raw[:4096]
    if b"<!ENTITY" in raw or b"<!ENTITY" in head:
        raise CPNToolsError("the file declares XML entities (<!ENTITY>); refused, as entity expansion "
                            "can blow up (a .cpn file never needs them)")
    try:
        return ET.fromstring(data)
    except ET.ParseError as e:
        line, col = getattr(e, "position", (None, None))
        raise CPNToolsError(f"bad XML (not well-formed) at line {line}, column {col}: {e}") from None


def parse_document(data: bytes | str) -> CpnDocument:
    """The net of a ``.cpn`` file's contents."""
    # Long by design: one pass over the .cpn XML tree, element kinds in document order.
    root = _parse_xml(data)
    if root.tag != "workspaceElements":
        raise CPNToolsError(f"the root element is <{root.tag}>, expected <workspaceElements> (a CPN Tools .cpn file)")
    gen = root.find("generator")
    version = gen.get("version", "") if gen is not None else ""
    net = root.find("cpnet")
    if net is None:
        raise CPNToolsError("the file has no <cpnet> element")
    decls: list[Declaration] = []

    def walk(el: ET.Element, block: str) -> None:
        for d in el:
            if d.tag == "block":
                walk(d, d.findtext("id") or block)
            elif d.tag in ("color", "var", "globref", "channel"):
                lay = d.find("layout")
                decls.append(Declaration(d.tag, d, d.get("id", ""), (lay.text if lay is not None else "") or "", block))
            elif d.tag == "ml":
                lay = d.find("layout")
                text = "".join(d.itertext()) if lay is None else (d.text or "")
                decls.append(Declaration("ml", d, d.get("id", ""), (d.text or "") if lay is not None else text, block))
            elif d.tag == "use":
                decls.append(Declaration("use", d, d.get("id", ""), d.findtext("ml") or "", block))

    for gb in net.findall("globbox"):
        walk(gb, "")

    pages: dict[str, Page] = {}
    for pg in net.findall("page"):
        pid = pg.get("id", "")
        attr = pg.find("pageattr")
        pname = cpn_name(attr.get("name") if attr is not None else None, pid)
        page = Page(pid, pname)
        for p in pg.findall("place"):
            port = p.find("port")
            ptype = None
            if port is not None:
                t = port.get("type", "")
                if t not in PORT_TYPES:
                    raise CPNToolsError(f"page {pname}, place {cpn_name(p.findtext('text'), p.get('id', ''))}: "
                                        f"unknown port type {t!r}; expected In, Out or I/O")
                ptype = PORT_TYPES[t]
            fus = p.find("fusioninfo")
            text = p.findtext("text") or ""
            page.places.append(PlaceElement(
                p.get("id", ""), cpn_name(text, p.get("id", "")), text, _text(p.find("type")).strip(),
                _text(p.find("initmark")), ptype, fus.get("name") if fus is not None else None, pid))
        for t in pg.findall("trans"):
            sub = t.find("subst")
            portsock: list[tuple[str, str]] = []
            subpage = None
            if sub is not None:
                subpage = sub.get("subpage")
                portsock = re.findall(r"\(\s*([^,()\s]+)\s*,\s*([^,()\s]+)\s*\)", sub.get("portsock", ""))
            text = t.findtext("text") or ""
            page.transitions.append(TransElement(
                t.get("id", ""), cpn_name(text, t.get("id", "")), text, _text(t.find("cond")), _text(t.find("time")),
                _text(t.find("code")), _text(t.find("priority")), _text(t.find("channel")), subpage, portsock, pid))
        for a in pg.findall("arc"):
            te, pe = a.find("transend"), a.find("placeend")
            if te is None or pe is None:
                raise CPNToolsError(f"page {pname}: arc {a.get('id')} lacks <transend> or <placeend>")
            page.arcs.append(ArcElement(a.get("id", ""), a.get("orientation", ""), te.get("idref", ""),
                                        pe.get("idref", ""), _text(a.find("annot")), pid))
        pages[pid] = page

    instances: list[tuple[str, list]] = []
    page_instances: dict[str, tuple[str, int]] = {}
    counts: dict[str, int] = {}
    subpage_of = {t.id: t.subpage for p in pages.values() for t in p.transitions if t.subpage}

    def number(el: ET.Element, page: str) -> None:
        counts[page] = counts.get(page, 0) + 1
        page_instances[el.get("id", "")] = (page, counts[page])

    def tree(el: ET.Element) -> list:
        out = []
        for c in el.findall("instance"):
            sub = subpage_of.get(c.get("trans", ""))
            if sub is not None:
                number(c, sub)
            out.append((c.get("trans", ""), tree(c)))
        return out

    inst = net.find("instances")
    if inst is not None:
        for i in inst.findall("instance"):
            if i.get("page") in pages:
                number(i, i.get("page", ""))
                instances.append((i.get("page", ""), tree(i)))
    if not instances:  # no instance tree: the pages no substitution transition refers to are prime
        used = {t.subpage for p in pages.values() for t in p.transitions if t.subpage}
        instances = [(pid, []) for pid in pages if pid not in used]

    monitors: list[Monitor] = []
    for mb in net.iter("monitorblock"):
        for m in mb.findall("monitor"):
            nodes = [(n.get("idref", ""), n.get("pageinstanceidref", "")) for n in m.findall("node")]
            decl = {d.get("name", ""): (d.findtext("ml") or "") for d in m.findall("declaration")}
            opts = {o.get("name", ""): o.get("value", "") for o in m.findall("option")}
            monitors.append(Monitor(m.get("id", ""), m.get("name", ""), m.get("type", ""),
                                    m.get("typedescription", ""), nodes, m, m.get("disabled") == "true", decl, opts))
    return CpnDocument(decls, pages, instances, monitors, version, page_instances)
