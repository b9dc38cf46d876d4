"""Fuzzing the PNML reader with structure-aware mutations of the MCC models.

A mutation works on the XML tree: delete, duplicate or move an element, nest
an element in copies of itself (deep pages, deep terms), set an attribute or
a text to a hostile value (huge, negative, non-ASCII digits, ``1_0``, empty),
rename a tag, or change the net type.  Whatever comes out, reading it (and a
bounded exploration of what was read) ends quickly with a net or with a
:class:`cpn.CPNError` -- a :class:`PNMLError` naming the element.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

import pytest
from hypothesis import given
from hypothesis import strategies as st

import cpn
from analysis import state_space
from cpn import pnml

from ._support import LONG, QUICK, ends_well

ROOT = Path(__file__).resolve().parents[2]
_DIRS = [ROOT / "tests" / "data" / "mcc", ROOT.parent / "shared" / "reference" / "mcc"]
MCC = next((d for d in _DIRS if d.is_dir()), None)
pytestmark = pytest.mark.skipif(MCC is None, reason="no MCC models")


def _models() -> dict[str, bytes]:
    out = {}
    if MCC is None:
        return out
    for f in sorted(MCC.glob("*/model.pnml")):
        data = f.read_bytes()
        if len(data) < 40_000:  # the small instances: a mutation is read in milliseconds
            out[f.parent.name] = data
    return out


MODELS = _models()

HOSTILE = st.sampled_from([
    "", " ", "-1", "0", "1", "2", "1_0", "\u0663", "\uff11", "1e3", "0x10", "9" * 40, "9" * 5000, "-" + "9" * 400,
    "1000000000", "2147483648", "9223372036854775808", "nan", "inf", "true", "x", "'", '"', "<", "&amp;",
    "http://www.pnml.org/version-2009/grammar/ptnet", "http://www.pnml.org/version-2009/grammar/symmetricnet",
    "http://evil.example/ptnet", "ptnet", "symmetricnet", "\x00", "a" * 1000,
]) | st.text(max_size=20)

TAGS = st.sampled_from(["page", "place", "transition", "arc", "add", "subtract", "successor", "predecessor",
                        "numberof", "tuple", "all", "empty", "variable", "useroperator", "dotconstant",
                        "finiteintrange", "productsort", "usersort", "namedsort", "variabledecl", "subterm",
                        "structure", "text", "initialMarking", "hlinitialMarking", "inscription",
                        "hlinscription", "condition", "type", "and", "or", "not", "equality", "lessthan",
                        "cyclicenumeration", "feconstant", "referencePlace", "declaration", "bogus"])


def _elements(root: ET.Element) -> list[tuple[ET.Element, ET.Element]]:
    """(parent, child) pairs of the tree."""
    return [(p, c) for p in root.iter() for c in p]


def _plain(root: ET.Element) -> ET.Element:
    """The tree with namespaces dropped from the tags (the reader ignores them)."""
    for el in root.iter():
        if isinstance(el.tag, str) and el.tag.startswith("{"):
            el.tag = el.tag[el.tag.index("}") + 1:]
    return root


def _copy(root: ET.Element) -> ET.Element:
    """A deep copy made iteratively (``copy.deepcopy`` recurses)."""
    def shallow(el: ET.Element) -> ET.Element:
        c = ET.Element(el.tag, dict(el.attrib))
        c.text, c.tail = el.text, el.tail
        return c

    top = shallow(root)
    stack = [(root, top)]
    while stack:
        src, dst = stack.pop()
        for child in src:
            c = shallow(child)
            dst.append(c)
            stack.append((child, c))
    return top


def _serialize(root: ET.Element) -> bytes:
    """XML text of *root*, written iteratively (``ET.tostring`` recurses: 2000-deep pages would not print)."""
    out: list[str] = []
    stack: list[tuple[ET.Element, bool]] = [(root, False)]
    while stack:
        el, closing = stack.pop()
        if closing:
            out.append(f"</{el.tag}>")
            if el.tail:
                out.append(escape(el.tail))
            continue
        attrs = "".join(f" {k}={quoteattr(v)}" for k, v in el.attrib.items())
        out.append(f"<{el.tag}{attrs}>")
        if el.text:
            out.append(escape(el.text))
        stack.append((el, True))
        stack.extend((c, False) for c in reversed(list(el)))
    return "".join(out).encode("utf-8", "surrogatepass")


@st.composite
def mutated(draw: st.DrawFn) -> bytes:
    name = draw(st.sampled_from(sorted(MODELS)))
    root = _plain(ET.fromstring(MODELS[name]))
    for _ in range(draw(st.integers(1, 4))):
        pairs = _elements(root)
        if not pairs:
            break
        parent, el = pairs[draw(st.integers(0, len(pairs) - 1))]
        op = draw(st.sampled_from(["delete", "duplicate", "attr", "text", "nest", "rename", "move", "type"]))
        if op == "delete":
            parent.remove(el)
        elif op == "duplicate":
            parent.append(_copy(el))
        elif op == "attr":
            key = draw(st.sampled_from(sorted(el.attrib) or ["id"]) | st.sampled_from(
                ["id", "ref", "source", "target", "value", "start", "end", "declaration", "refvariable", "type"]))
            el.set(key, draw(HOSTILE))
        elif op == "text":
            el.text = draw(HOSTILE)
        elif op == "nest":  # the element inside N copies of a wrapper: deep pages, deep terms
            depth = draw(st.sampled_from([2, 10, 60, 200, 2_000]))
            wrapper = draw(TAGS)
            inner = el
            for _ in range(depth):
                w = ET.Element(_ns(el.tag) + wrapper)
                if wrapper == "page":
                    w.set("id", f"fz{id(w)}")
                w.append(inner)
                inner = w
            parent.remove(el)
            parent.append(inner)
        elif op == "rename":
            el.tag = _ns(el.tag) + draw(TAGS)
        elif op == "move":
            parent.remove(el)
            target = pairs[draw(st.integers(0, len(pairs) - 1))][1]
            target.append(el)
        else:
            for net in root.iter():
                if net.tag == "net":
                    net.set("type", draw(HOSTILE))
    return _serialize(root)


def _ns(tag: str) -> str:
    return tag[: tag.index("}") + 1] if tag.startswith("{") else ""


def _read_and_explore(data: bytes) -> None:
    with ends_well((cpn.CPNError,), 60, data[:2000]):
        try:
            net = pnml.loads(data)
        except pnml.PNMLError as e:
            msg = str(e)
            assert "<" in msg or "'" in msg or "line" in msg, f"the error names no element or position: {msg}"
            raise
        # the Python backend: the compiled one would compile a kernel per mutated net
        ss = state_space(net, max_nodes=100, max_seconds=2, backend="python")
        assert ss.num_nodes >= 1


@pytest.mark.skipif(not MODELS, reason="no small MCC models")
@QUICK
@given(data=mutated())
def test_fuzz_pnml_reader(fuzz_count, data):
    fuzz_count()
    _read_and_explore(data)


@pytest.mark.slow
@pytest.mark.skipif(not MODELS, reason="no small MCC models")
@LONG
@given(data=mutated())
def test_fuzz_pnml_reader_long(fuzz_count, data):
    fuzz_count()
    _read_and_explore(data)


@QUICK
@given(text=st.binary(max_size=300) | st.text(max_size=300).map(str.encode))
def test_fuzz_pnml_bytes(fuzz_count, text):
    fuzz_count()
    with ends_well((cpn.CPNError,), 10, text):
        pnml.loads(text)


def test_large_pt_net_loads_in_linear_time():
    """The fuzz corpus's large input (issue 13, "quadratic loading"): a P/T net of 10 000 places
    and transitions loads in seconds, not minutes (transitions compile when first used)."""
    import time

    n = 10_000
    body = "".join(f'<place id="p{i}"><initialMarking><text>1</text></initialMarking></place>'
                   f'<transition id="t{i}"/><arc id="a{i}" source="p{i}" target="t{i}"/>'
                   f'<arc id="b{i}" source="t{i}" target="p{(i + 1) % n}"/>' for i in range(n))
    text = f'<pnml><net id="big" type="http://www.pnml.org/version-2009/grammar/ptnet"><page id="g">{body}</page></net></pnml>'
    t0 = time.perf_counter()
    net = pnml.loads(text)
    elapsed = time.perf_counter() - t0
    assert len(net.places) == n and len(net.transitions) == n
    assert elapsed < 60, f"{n} places and transitions took {elapsed:.1f} s to load"
    assert [len(m) for m in net.initial_state.marking[:3]] == [1, 1, 1]


@pytest.mark.slow
def test_large_pt_net_of_50_mb_loads():
    """The issue's 50 MB P/T net (92 000 places and transitions) loads within 2 minutes."""
    import time

    n = 92_000
    pad = "<graphics><position x='1' y='2'/></graphics>" * 3
    body = "".join(f'<place id="p{i}"><name><text>place number {i}</text>{pad}</name>{pad}'
                   f'<initialMarking><text>1</text></initialMarking></place>'
                   f'<transition id="t{i}"><name><text>transition {i}</text></name>{pad}</transition>'
                   f'<arc id="a{i}" source="p{i}" target="t{i}">{pad}</arc>'
                   f'<arc id="b{i}" source="t{i}" target="p{(i + 1) % n}">{pad}</arc>' for i in range(n))
    text = f'<pnml><net id="big" type="http://www.pnml.org/version-2009/grammar/ptnet"><page id="g">{body}</page></net></pnml>'
    assert len(text) > 40_000_000
    t0 = time.perf_counter()
    net = pnml.loads(text)
    assert len(net.places) == n and time.perf_counter() - t0 < 120
