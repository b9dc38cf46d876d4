"""CPN Tools models: reading ``.cpn`` files with their CPN ML.

:func:`load` reads a CPN Tools file (the XML format CPN Tools 2 to 4 write)
into a compiled :class:`CPNToolsNet` -- a :class:`cpn.Net` -- translating its
CPN ML declarations and inscriptions into the engine's Python inscriptions
once, at load time (:mod:`cpn.cpntools.translate`).  ``net.source(t)`` shows
a transition's ML next to its Python.  Keyword arguments override ``val``
and ``globref`` declarations, or the initial marking of a place::

    net = cpn.load_cpn("7-2LimitProtocol.cpn", Limit=2)        # place Limit: 2`()
    net = cpn.load_cpn("DiningPhilosophers.cpn", n=4)          # val n = 4

Anything the reader does not support -- synchronous channels, file I/O,
Comms/CPN, message sequence charts, timestamp patterns -- is refused with a
:class:`CPNToolsError` naming the file, the page, the element and the ML
text, with a caret under the offending token.

>>> net = loads('''<workspaceElements><cpnet><globbox>
...   <ml id="v">val n = 3;</ml>
...   <color id="c"><id>PH</id><index><ml>1</ml><ml>n</ml><id>ph</id></index></color>
...   <var id="x"><type><id>PH</id></type><id>p</id></var></globbox>
...   <page id="g"><pageattr name="Ring"/>
...     <place id="a"><text>A</text><type><text>PH</text></type><initmark><text>PH.all()</text></initmark></place>
...     <trans id="t"><text>Move</text><cond><text>[p &lt;&gt; ph(n)]</text></cond></trans>
...     <arc id="i" orientation="PtoT"><transend idref="t"/><placeend idref="a"/><annot><text>p</text></annot></arc>
...     <arc id="o" orientation="TtoP"><transend idref="t"/><placeend idref="a"/><annot><text>ph(n)</text></annot></arc>
...   </page><instances><instance id="r" page="g"/></instances></cpnet></workspaceElements>''', name="ring")
>>> net.enabled(net.initial_state)
[(Ring'Move 1, <p=ph(1)>), (Ring'Move 1, <p=ph(2)>)]
>>> print(net.source("Move").splitlines()[2])
#   ML | [p <> ph(n)]
>>> loads('''<workspaceElements><cpnet><globbox><ml id="v">val n = 3 +;</ml></globbox>
...   <page id="g"><pageattr name="P"/><place id="a"><text>A</text><type><text>INT</text></type>
...   <initmark><text>1`n</text></initmark></place></page></cpnet></workspaceElements>''')
Traceback (most recent call last):
...
cpn.cpntools.errors.MLError: model.cpn: page P, place A, initial marking: 'n' is declared, but its declaration cannot be used: expected an expression, found ';' (model.cpn: declaration 'val n = 3 +;')
    1`n
      ^
"""

from __future__ import annotations

import os
from typing import Any

from .builder import build_net
from .document import CpnDocument, parse_document
from .errors import CPNToolsError, MLError, Unsupported
from .model import CPNToolsNet
from .writer import WriteResult, dumps, save

__all__ = ["load", "loads", "save", "dumps", "WriteResult", "CPNToolsError", "MLError", "Unsupported",
           "CPNToolsNet", "parse_document", "CpnDocument"]


def loads(data: str | bytes, name: str = "model", **overrides: Any) -> CPNToolsNet:
    """The net of the contents of a ``.cpn`` file (*name* names it in messages)."""
    path = name if name.endswith(".cpn") else name + ".cpn"
    try:
        doc = parse_document(data)
    except CPNToolsError as e:
        raise CPNToolsError(f"{os.path.basename(path)}: {e}") from None
    return build_net(doc, path, overrides)


def load(path: str | os.PathLike, **overrides: Any) -> CPNToolsNet:
    """The net of a CPN Tools ``.cpn`` file.

    ``overrides`` replace ``val`` / ``globref`` declarations by name (a
    Python value, or CPN ML text such as ``'1`(1,"a")'``), or set the initial
    marking of a place (by name or ``Page'Place``: CPN ML text, a multiset, or
    an int *k* for a unit place, meaning ``k`()``).
    """
    p = os.fspath(path)
    try:
        with open(p, "rb") as f:
            data = f.read()
    except OSError as e:
        raise CPNToolsError(f"cannot read {p!r}: {e.strerror}") from None
    except ValueError as e:  # a path no file can have (a null byte in it)
        raise CPNToolsError(f"cannot read {p!r}: {e}") from None
    try:
        doc = parse_document(data)
    except CPNToolsError as e:
        raise CPNToolsError(f"{os.path.basename(p)}: {e}") from None
    return build_net(doc, p, overrides)
