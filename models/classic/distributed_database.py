"""Distributed database, the CPN Tools sample net (Jensen's classic).

Source: ``cpntools-samples/DistributedDataBase/DistributedDataBase_OG.cpn``
(page ``Top``; its empty ``StateSpaceQueries`` page is left out).  CPN ML
declarations::

    val n = 3;
    colset DBM = index d with 1..n;
    colset PR = product DBM * DBM;
    fun diff (x,y) = (x<>y);
    colset MES = subset PR by diff;
    colset E = with e;
    fun Mes(s) = PR.mult(1`s, DBM.all() -- 1`s);
    var s, r : DBM;

``n`` database managers; one at a time (token ``e`` on ``Passive``) updates
its copy and sends a message to every other manager (``Mes(s)``), waits
until all have acknowledged, then becomes inactive again.

==================  =========================================================
Send Mes            ``Inactive s``, ``Passive e``, ``Unused Mes(s)`` ->
                    ``Sent Mes(s)``, ``Active e``, ``Waiting s``
Rec Mes             ``Sent (s,r)``, ``Inactive r`` -> ``Received (s,r)``,
                    ``Performing r``
Send Ack            ``Performing r``, ``Received (s,r)`` ->
                    ``Acknowledged (s,r)``, ``Inactive r``
Rec Ack             ``Waiting s``, ``Active e``, ``Acknowledged Mes(s)`` ->
                    ``Inactive s``, ``Passive e``, ``Unused Mes(s)``
==================  =========================================================

Deviations: ``n`` is a parameter.  ``DistributedDataBase.cpn`` (``n = 4``) is
the same net with longer transition names ("Update and Send Messages",
"Receive a Message", "Send an Acknowledgment", "Receive all
Acknowledgments"); the names of the ``_OG`` file are used for every ``n``.
State space: 28 nodes / 42 arcs for ``n = 3``, 109 / 224 for ``n = 4``
(CPN Tools: the same).

>>> net = net()
>>> [t.name for t in net.transitions]
["Top'Send Mes 1", "Top'Rec Mes 1", "Top'Send Ack 1", "Top'Rec Ack 1"]
>>> s1 = net.fire(net.initial_state, net.enabled(net.initial_state)[0])
>>> print(net.tokens(s1, "Sent"))
1`(d(1),d(2))++1`(d(1),d(3))
"""

from __future__ import annotations

import cpn
from cpn import colours, var

__all__ = ["net"]


def net(n: int = 3) -> cpn.Net:
    """The distributed database with ``n`` database managers (``n >= 2``)."""
    if n < 2:
        raise ValueError(f"net(n): at least 2 database managers, got {n}")
    DBM = colours.index("DBM", 1, n, label="d")
    PR = colours.product("PR", DBM, DBM)

    def diff(xy):
        return xy[0] != xy[1]

    MES = colours.subset("MES", PR, diff)
    E = colours.enum("E", "e")
    s, r = var("s", DBM), var("r", DBM)
    e = cpn.Const("e")

    def Mes(s):
        """PR.mult(1`s, DBM.all() -- 1`s): a message from s to every other manager."""
        return cpn.MultiSet([(s, d) for d in DBM.all() if d != s])

    top = cpn.Module("Top")
    sent = top.place("Sent", MES)
    performing = top.place("Performing", DBM)
    received = top.place("Received", MES)
    inactive = top.place("Inactive", DBM, init=DBM.all())
    active = top.place("Active", E)
    waiting = top.place("Waiting", DBM)
    acknowledged = top.place("Acknowledged", MES)
    unused = top.place("Unused", MES, init=MES.all())
    passive = top.place("Passive", E, init=["e"])

    send_mes = top.transition("Send Mes")
    top.arc(inactive, send_mes, s)
    top.arc(passive, send_mes, e)
    top.arc(unused, send_mes, Mes)
    top.arc(send_mes, sent, Mes)
    top.arc(send_mes, active, e)
    top.arc(send_mes, waiting, s)

    rec_mes = top.transition("Rec Mes")
    top.arc(sent, rec_mes, (s, r))
    top.arc(inactive, rec_mes, r)
    top.arc(rec_mes, received, (s, r))
    top.arc(rec_mes, performing, r)

    send_ack = top.transition("Send Ack")
    top.arc(performing, send_ack, r)
    top.arc(received, send_ack, (s, r))
    top.arc(send_ack, acknowledged, (s, r))
    top.arc(send_ack, inactive, r)

    rec_ack = top.transition("Rec Ack")
    top.arc(waiting, rec_ack, s)
    top.arc(active, rec_ack, e)
    top.arc(acknowledged, rec_ack, Mes)
    top.arc(rec_ack, inactive, s)
    top.arc(rec_ack, passive, e)
    top.arc(rec_ack, unused, Mes)
    return cpn.Net(top, name="DistributedDataBase")
