"""PNML (ISO/IEC 15909-2): reading and writing P/T nets and symmetric nets.

:func:`load` / :func:`loads` read a PNML document into a compiled
:class:`cpn.Net`: a P/T net (``ptnet``) becomes a net over :data:`cpn.UNIT`
(see :mod:`cpn.pnml.reader_pt`); a symmetric net (``symmetricnet``) becomes a
coloured net, not unfolded (see :mod:`cpn.pnml.reader_symmetric`).
:func:`dump` / :func:`dumps` write a net back (see :mod:`cpn.pnml.writer`).
Malformed or unsupported input raises :class:`PNMLError`, naming the element.

>>> import cpn
>>> from cpn import pnml
>>> top = cpn.Module("M")
>>> a = top.place("A", cpn.UNIT, init=cpn.ms((), ()))
>>> t = top.transition("T")
>>> _ = top.arc(a, t)
>>> net = pnml.loads(pnml.dumps(cpn.Net(top)))
>>> len(net.successors(net.initial_state))
1
>>> pnml.loads("<pnml><net id='n' type='foo'/></pnml>")
Traceback (most recent call last):
...
cpn.pnml.errors.PNMLError: <net id="n">: unknown net type 'foo'; expected http://www.pnml.org/version-2009/grammar/ptnet or .../symmetricnet
"""

from __future__ import annotations

import os
from typing import IO, Any

from ..net import Net
from .document import Document, parse_document
from .errors import PNMLError
from .reader_pt import build_pt
from .reader_symmetric import build_symmetric
from .writer import dump, dumps

__all__ = ["load", "loads", "dump", "dumps", "PNMLError", "parse_document", "Document"]


def loads(text: str | bytes, net_id: str | None = None) -> Net:
    """The net of PNML text (*net_id* chooses one of several nets)."""
    doc = parse_document(text, net_id)
    if doc.kind == "pt":
        return build_pt(doc)
    return build_symmetric(doc)


def load(path_or_file: str | os.PathLike | IO[Any], net_id: str | None = None) -> Net:
    """The net of a PNML file, given by path or as an open (text or binary) file."""
    if hasattr(path_or_file, "read"):
        return loads(path_or_file.read(), net_id)  # type: ignore[union-attr]
    try:
        with open(path_or_file, "rb") as f:  # type: ignore[arg-type]
            data = f.read()
    except OSError as e:
        raise PNMLError(f"cannot read PNML file {os.fspath(path_or_file)!r}: {e.strerror}") from None  # type: ignore[arg-type]
    except ValueError as e:  # a path no file can have (a null byte in it)
        raise PNMLError(f"cannot read PNML file {os.fspath(path_or_file)!r}: {e}") from None  # type: ignore[arg-type]
    try:
        return loads(data, net_id)
    except PNMLError as e:
        raise PNMLError(f"{os.fspath(path_or_file)}: {e}") from None  # type: ignore[arg-type]
