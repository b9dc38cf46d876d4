"""Checking a written .cpn file against the format CPN Tools writes.

Two sources of truth, since CPN Tools itself cannot run here:

* **CPN Tools' own files.** :func:`derive_grammar` reads the 44 files CPN
  Tools 1.5 to 3.5 wrote (``../shared/reference/cpn``) and records, for every
  element in its parent (``("place", "type")``), the attributes it always
  has, those it may have, the children it may have and the order in which
  they come.  ``tests/cpntools/cpn_format.json`` keeps a copy (checked
  against the folder when it is here), so the check runs from a clone.
* **The DTD** (format 6, ``http://cpntools.org/DTD/6/cpn.dtd``): its content
  models of the declarations (``<!ELEMENT color (id, declare?, timed?, (unit
  | bool | ...)*, layout?)>`` ...), as quoted in Access/CPN's sources, are
  :data:`DTD_DECLARATIONS`.

:func:`check` then lists every difference between a written file and both,
plus what the format implies without spelling it out: unique ids, every
``idref`` / ``subpage`` / ``portsock`` / ``instance`` reference pointing at
an element of the right kind, ports assigned only to port places of the
subpage and sockets joined by an arc to their substitution transition, the
instance tree following the substitution transitions, numeric positions.
"""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path
from typing import Iterable

#: attributes whose values CPN Tools writes from a small set (checked against it)
ENUMERATED = {("arc", "orientation"), ("port", "type"), ("fillattr", "filled"), ("textattr", "bold"),
              ("marking", "hidden"), ("trans", "explicit"), ("generator", "format")}
#: values this writer may use that the reference files happen not to contain (CPN Tools 4 arcs)
EXTRA_VALUES = {("arc", "orientation"): {"Inhibitor", "Reset"}}

#: the DTD's content models of the declarations (format 6), as regular expressions over child tags
DTD_DECLARATIONS = {
    "globbox": r"((block|color|var|ml|globref|use) )*",
    "block": r"id ((block|color|var|ml|globref|use) )*",
    "color": r"id (declare )?(timed )?((unit|bool|int|intinf|time|real|string|enum|index|product|record|list|union|"
             r"alias|subset) )*(layout )?",
    "var": r"type (id )+(layout )?",
    "ml": r"(layout )*",
    "globref": r"(id )?(ml )?(layout )?",
    "enum": r"(id )+",
    "index": r"ml ml id ",
    "product": r"(id )+",
    "record": r"(recordfield )+",
    "recordfield": r"id id ",
    "list": r"(with )?id ",
    "union": r"(unionfield )+",
    "unionfield": r"id (type )?",
    "alias": r"(id )?",
    "subset": r"(id )?(with |by )",
    "int": r"(with )?",
    "with": r"(ml (ml |and )?|id (id )?)",
}
_DECL_PARENTS = set(DTD_DECLARATIONS) - {"globbox"}


def _walk(el: ET.Element, parent: str, in_decls: bool) -> Iterable[tuple[str, ET.Element, bool]]:
    yield parent, el, in_decls
    inside = in_decls or el.tag == "globbox"
    for c in el:
        yield from _walk(c, el.tag, inside)


def derive_grammar(paths: Iterable[Path]) -> dict:
    """The element structure of the given CPN Tools files (see the module docstring)."""
    always: dict[str, set] = {}
    anyattrs: dict[str, set] = defaultdict(set)
    children: dict[str, set] = defaultdict(set)
    before: dict[str, set] = defaultdict(set)
    values: dict[str, set] = defaultdict(set)
    for path in sorted(paths):
        root = ET.parse(path).getroot()
        for parent, el, _ in _walk(root, "", False):
            key = f"{parent}/{el.tag}"
            attrs = set(el.attrib)
            always[key] = attrs if key not in always else always[key] & attrs
            anyattrs[key] |= attrs
            for a, v in el.attrib.items():
                if (el.tag, a) in ENUMERATED:
                    values[f"{key}@{a}"].add(v)
            seq = list(dict.fromkeys(c.tag for c in el))
            children[key] |= set(seq)
            for i, a in enumerate(seq):
                for b in seq[i + 1:]:
                    before[key].add(f"{a}<{b}")
    return {
        "about": "element structure of CPN Tools' own .cpn files (tests/cpntools/cpnformat.py derive_grammar)",
        "files": len(list(paths)) if not isinstance(paths, list) else len(paths),
        "always": {k: sorted(v) for k, v in sorted(always.items())},
        "any": {k: sorted(v) for k, v in sorted(anyattrs.items())},
        "children": {k: sorted(v) for k, v in sorted(children.items())},
        "before": {k: sorted(v) for k, v in sorted(before.items())},
        "values": {k: sorted(v) for k, v in sorted(values.items())},
    }


def load_grammar(path: Path) -> dict:
    return json.loads(path.read_text())


def check(text: str | bytes, grammar: dict) -> list[str]:
    """Every way the .cpn document *text* departs from CPN Tools' format (empty: none)."""
    problems: list[str] = []
    raw = text.encode("iso-8859-1") if isinstance(text, str) else text
    head = raw[:300].decode("latin-1")
    if not head.startswith('<?xml version="1.0" encoding="iso-8859-1"?>'):
        problems.append("the file does not start with CPN Tools' XML declaration (iso-8859-1)")
    if '<!DOCTYPE workspaceElements PUBLIC "-//CPN//DTD CPNXML 1.0//EN"' not in head:
        problems.append("the file lacks CPN Tools' DOCTYPE")
    root = ET.fromstring(raw)
    if root.tag != "workspaceElements":
        return problems + [f"the root is <{root.tag}>"]
    always, anyattrs = grammar["always"], grammar["any"]
    children, before, values = grammar["children"], grammar["before"], grammar["values"]
    order = {k: {tuple(p.split("<")) for p in v} for k, v in before.items()}
    for parent, el, in_decls in _walk(root, "", False):
        key = f"{parent}/{el.tag}"
        if key not in always:
            if not (in_decls and _dtd_allows(parent, el.tag)):  # CPN Tools 4's real, ... are only in the DTD
                problems.append(f"<{el.tag}> inside <{parent}>: CPN Tools never writes it there")
            elif el.attrib:
                problems.append(f"<{el.tag}> inside <{parent}> has attributes {sorted(el.attrib)}")
            continue
        missing = set(always[key]) - set(el.attrib)
        extra = set(el.attrib) - set(anyattrs[key])
        if missing:
            problems.append(f"<{el.tag}> inside <{parent}> lacks attribute(s) {sorted(missing)}")
        if extra:
            problems.append(f"<{el.tag}> inside <{parent}> has attribute(s) {sorted(extra)} CPN Tools never writes")
        for a, v in el.attrib.items():
            vk = f"{key}@{a}"
            if vk in values and v not in values[vk] and v not in EXTRA_VALUES.get((el.tag, a), set()):
                problems.append(f"<{el.tag} {a}={v!r}>: CPN Tools writes only {values[vk]}")
        seq = list(dict.fromkeys(c.tag for c in el))
        for c in seq:
            if c not in children.get(key, ()) and not (in_decls and _dtd_allows(el.tag, c)):
                problems.append(f"<{c}> inside <{el.tag}> (in <{parent}>): CPN Tools never writes it there")
        pairs = order.get(key, set())
        for i, a in enumerate(seq):
            for b in seq[i + 1:]:
                if (b, a) in pairs and (a, b) not in pairs:
                    problems.append(f"inside <{el.tag}> (in <{parent}>): <{a}> before <{b}>, CPN Tools writes "
                                    f"<{b}> first")
        if in_decls and el.tag in _DECL_PARENTS | {"globbox"} and not (el.tag in ("with", "int") and parent not in
                                                                       ("color", "int", "list", "subset")):
            model = DTD_DECLARATIONS[el.tag]
            got = "".join(c.tag + " " for c in el)
            if not re.fullmatch(model, got):
                problems.append(f"<{el.tag}> in <{parent}>: children '{got.strip()}' do not match the DTD's "
                                f"({model})")
        for a in ("x", "y", "w", "h", "headsize", "panx", "pany", "zoom"):
            if a in el.attrib:
                try:
                    float(el.attrib[a])
                except ValueError:
                    problems.append(f"<{el.tag} {a}={el.attrib[a]!r}>: not a number")
    problems += _references(root)
    return problems


def _dtd_allows(parent: str, tag: str) -> bool:
    model = DTD_DECLARATIONS.get(parent)
    return model is not None and re.search(rf"(?<![a-z]){tag}(?![a-z])", model) is not None


def _references(root: ET.Element) -> list[str]:
    problems: list[str] = []
    ids: dict[str, ET.Element] = {}
    for el in root.iter():
        i = el.get("id")
        if i is not None:
            if i in ids:
                problems.append(f"id {i} is used twice")
            ids[i] = el
    cpnet = root.find("cpnet")
    assert cpnet is not None
    pages = {p.get("id"): p for p in cpnet.findall("page")}
    place_page = {pl.get("id"): pid for pid, p in pages.items() for pl in p.findall("place")}
    trans_page = {t.get("id"): pid for pid, p in pages.items() for t in p.findall("trans")}
    for pid, p in pages.items():
        for a in p.findall("arc"):
            te, pe = a.find("transend"), a.find("placeend")
            if te is None or pe is None:
                problems.append(f"arc {a.get('id')} lacks transend/placeend")
                continue
            if trans_page.get(te.get("idref")) != pid:
                problems.append(f"arc {a.get('id')}: transend {te.get('idref')} is no transition of page {pid}")
            if place_page.get(pe.get("idref")) != pid:
                problems.append(f"arc {a.get('id')}: placeend {pe.get('idref')} is no place of page {pid}")
        for t in p.findall("trans"):
            sub = t.find("subst")
            if sub is None:
                continue
            sp = sub.get("subpage")
            if sp not in pages:
                problems.append(f"substitution transition {t.get('id')}: subpage {sp} is no page")
                continue
            connected = {a.find("placeend").get("idref") for a in p.findall("arc")  # type: ignore[union-attr]
                         if a.find("transend").get("idref") == t.get("id")}  # type: ignore[union-attr]
            for port, socket in re.findall(r"\(([^,()]+),([^,()]+)\)", sub.get("portsock", "")):
                pel = ids.get(port)
                if pel is None or place_page.get(port) != sp or pel.find("port") is None:
                    problems.append(f"substitution transition {t.get('id')}: {port} is no port place of page {sp}")
                if place_page.get(socket) != pid:
                    problems.append(f"substitution transition {t.get('id')}: socket {socket} is no place of page {pid}")
                elif socket not in connected:
                    problems.append(f"substitution transition {t.get('id')}: socket {socket} has no arc to it")
    for f in cpnet.findall("fusion"):
        for m in f.findall("fusion_elm"):
            if m.get("idref") not in place_page:
                problems.append(f"fusion set {f.get('name')}: member {m.get('idref')} is no place")
            elif ids[m.get("idref", "")].find("fusioninfo") is None:
                problems.append(f"fusion set {f.get('name')}: place {m.get('idref')} lacks <fusioninfo>")
    inst = cpnet.find("instances")
    if inst is None:
        problems.append("no <instances>")
    else:
        def visit(el: ET.Element, page: str) -> None:
            substs = [t.get("id") for t in pages[page].findall("trans") if t.find("subst") is not None]
            kids = [c.get("trans") for c in el.findall("instance")]
            if sorted(kids) != sorted(substs):  # type: ignore[type-var]
                problems.append(f"instance {el.get('id')} of page {page}: children {kids}, substitution "
                                f"transitions {substs}")
            for c in el.findall("instance"):
                t = ids.get(c.get("trans", ""))
                sub = t.find("subst") if t is not None else None
                if sub is not None and sub.get("subpage") in pages:
                    visit(c, sub.get("subpage", ""))

        for top in inst.findall("instance"):
            if top.get("page") not in pages:
                problems.append(f"instance {top.get('id')}: page {top.get('page')} is no page")
            else:
                visit(top, top.get("page", ""))
    for sh in root.iter("cpnsheet"):
        target = ids.get(sh.get("instance", ""))
        if target is None or target.tag != "instance":
            problems.append(f"cpnsheet {sh.get('id')}: instance {sh.get('instance')} is no page instance")
    return problems
