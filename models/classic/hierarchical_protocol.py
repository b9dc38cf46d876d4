"""The hierarchical protocol with two receivers, CPN Tools sample net.

Source: ``cpntools-samples/HierarchicalProtocol/HierarchicalProtocol.cpn``.
Four pages: ``Top`` with substitution transitions ``Sender`` (page
``Sender``), ``Network`` (page ``Network``), ``RecNo1`` and ``RecNo2`` (both
page ``Receiver``: one module, two instances).  CPN ML declarations::

    colset INT = int;
    colset DATA = string;
    colset INTxDATA = product INT * DATA;
    colset INTxINT = product INT * INT;
    var n, k, n1, n2 : INT;
    var p, str : DATA;
    val stop = "########";
    colset Ten0 = int with 0..10;
    colset Ten1 = int with 1..10;
    var s : Ten0;
    var r, r1, r2 : Ten1;
    fun Ok(s:Ten0, r:Ten1) = (r<=s);
    fun imin(i:int, j:int) = if (i<j) then i else j;

Port/socket assignment (port -> socket on ``Top``):

* ``Sender``: ``A`` (Out) -> ``A``, ``D`` (In) -> ``D``;
* ``Network``: ``A`` (In) -> ``A``, ``B1``/``B2`` (Out) -> ``B1``/``B2``,
  ``C1``/``C2`` (In) -> ``C1``/``C2``, ``D`` (Out) -> ``D``;
* ``RecNo1``: ``B`` (In) -> ``B1``, ``C`` (Out) -> ``C1``,
  ``Received`` (I/O) -> ``Received1``; ``RecNo2`` likewise with ``B2``,
  ``C2``, ``Received2``.

Page ``Sender``: ``Send Packet`` reads ``(n,p)`` from ``Send`` (eight packets,
double arc), reads ``NextSend n`` and puts ``(n,p)`` on ``A``; ``Receive
Acknow.`` takes ``NextSend k`` and ``1`(n1,1)++1`(n2,2)`` from ``D`` and puts
``imin(n1,n2)`` on ``NextSend``.  Page ``Network``: ``Transmit Packet``
reads ``SP s`` (initially 8), takes ``A (n,p)`` and puts ``(n,p)`` on ``B1``
if ``Ok(s,r1)`` and on ``B2`` if ``Ok(s,r2)``; ``Transmit Acknow1``/``2``
read ``SA1``/``SA2 s``, take ``C1``/``C2 n`` and put ``(n,1)``/``(n,2)`` on
``D`` if ``Ok(s,r)``.  ``r``, ``r1``, ``r2`` are free variables over
``Ten1`` (each value a binding element).  Page ``Receiver``: ``Receive
Packet`` as in the simple protocol.

Deviations: the arcs between ``Top``'s sockets and its substitution
transitions carry no inscriptions in CPN Tools either; here the hierarchy is
given by the port/socket assignment alone.  The state space is infinite (the
sender may send without bound), as in CPN Tools.

>>> net = net()
>>> [t.name for t in net.transitions]  # doctest: +NORMALIZE_WHITESPACE
["Sender'Send Packet 1", "Sender'Receive Acknow. 1", "Network'Transmit Packet 1",
 "Network'Transmit Acknow1 1", "Network'Transmit Acknow2 1", "Receiver'Receive Packet 1",
 "Receiver'Receive Packet 2"]
>>> net.place("Receiver'Received 2").name
"Top'Received2 1"
"""

from __future__ import annotations

import cpn
from cpn import colours, empty, ms, var
from cpn.inscriptions import Tuple

__all__ = ["PACKETS", "STOP", "net"]

#: ``val stop = "########"``
STOP = "########"
#: The initial marking of ``Sender'Send``.
PACKETS = (
    (1, "Modellin"), (2, "g and An"), (3, "alysis b"), (4, "y Means "),
    (5, "of Colou"), (6, "red Petr"), (7, "i Nets##"), (8, "########"),
)


def Ok(s: int, r: int) -> bool:
    """``fun Ok(s:Ten0, r:Ten1) = (r<=s)``"""
    return r <= s


def imin(i: int, j: int) -> int:
    """``fun imin(i:int, j:int) = if (i<j) then i else j``"""
    return min(j, i)


def net() -> cpn.Net:
    """The hierarchical protocol of CPN Tools, as shipped."""
    # Long by design: a net's description: one place, transition or arc per line.
    INT = colours.INT
    DATA = colours.string("DATA")
    INTxDATA = colours.product("INTxDATA", INT, DATA)
    INTxINT = colours.product("INTxINT", INT, INT)
    n, k, n1, n2 = (var(x, INT) for x in ("n", "k", "n1", "n2"))
    p, str_ = var("p", DATA), var("str", DATA)
    Ten0 = colours.integer("Ten0", 0, 10)
    Ten1 = colours.integer("Ten1", 1, 10)
    s = var("s", Ten0)
    r, r1, r2 = (var(x, Ten1) for x in ("r", "r1", "r2"))

    # -- page Sender ----------------------------------------------------------
    sender = cpn.Module("Sender")
    next_send = sender.place("NextSend", INT, init=[1])
    send = sender.place("Send", INTxDATA, init=PACKETS)
    sD = sender.place("D", INTxINT, port="in")
    sA = sender.place("A", INTxDATA, port="out")
    send_packet = sender.transition("Send Packet")
    rec_ack = sender.transition("Receive Acknow.")
    sender.arc(send, send_packet, (n, p), both=True)
    sender.arc(next_send, rec_ack, k)
    sender.arc(rec_ack, next_send, lambda n1, n2: imin(n1, n2))
    sender.arc(next_send, send_packet, n)
    sender.arc(send_packet, next_send, n)
    sender.arc(send_packet, sA, (n, p))
    sender.arc(sD, rec_ack, Tuple(n1, 1) + Tuple(n2, 2))

    # -- page Network ---------------------------------------------------------
    network = cpn.Module("Network", declarations=[r, r1, r2])
    SP = network.place("SP", Ten0, init=[8])
    SA1 = network.place("SA1", Ten0, init=[8])
    nC1 = network.place("C1", INT, port="in")
    nB2 = network.place("B2", INTxDATA, port="out")
    nB1 = network.place("B1", INTxDATA, port="out")
    SA2 = network.place("SA2", Ten0, init=[8])
    nC2 = network.place("C2", INT, port="in")
    nD = network.place("D", INTxINT, port="out")
    nA = network.place("A", INTxDATA, port="in")
    transmit_packet = network.transition("Transmit Packet")
    transmit_ack1 = network.transition("Transmit Acknow1")
    transmit_ack2 = network.transition("Transmit Acknow2")
    network.arc(SA1, transmit_ack1, s, both=True)
    network.arc(SP, transmit_packet, s, both=True)
    network.arc(nA, transmit_packet, (n, p))
    network.arc(transmit_packet, nB2, lambda s, r2, n, p: ms((n, p)) if Ok(s, r2) else empty)
    network.arc(nC1, transmit_ack1, n)
    network.arc(transmit_ack1, nD, lambda s, r, n: ms((n, 1)) if Ok(s, r) else empty)
    network.arc(transmit_packet, nB1, lambda s, r1, n, p: ms((n, p)) if Ok(s, r1) else empty)
    network.arc(SA2, transmit_ack2, s, both=True)
    network.arc(nC2, transmit_ack2, n)
    network.arc(transmit_ack2, nD, lambda s, r, n: ms((n, 2)) if Ok(s, r) else empty)

    # -- page Receiver --------------------------------------------------------
    receiver = cpn.Module("Receiver")
    next_rec = receiver.place("NextRec", INT, init=[1])
    rC = receiver.place("C", INT, port="out")
    rReceived = receiver.place("Received", DATA, init=[""], port="io")
    rB = receiver.place("B", INTxDATA, port="in")
    receive_packet = receiver.transition("Receive Packet")
    receiver.arc(next_rec, receive_packet, k)
    receiver.arc(receive_packet, next_rec, lambda n, k: k + 1 if n == k else k)
    receiver.arc(rB, receive_packet, (n, p))
    receiver.arc(receive_packet, rReceived, lambda n, k, p, str: str + p if n == k and p != STOP else str)
    receiver.arc(receive_packet, rC, lambda n, k: k + 1 if n == k else k)
    receiver.arc(rReceived, receive_packet, str_)

    # -- page Top -------------------------------------------------------------
    top = cpn.Module("Top")
    D = top.place("D", INTxINT)
    A = top.place("A", INTxDATA)
    received1 = top.place("Received1", DATA, init=[""])
    B1 = top.place("B1", INTxDATA)
    C1 = top.place("C1", INT)
    B2 = top.place("B2", INTxDATA)
    C2 = top.place("C2", INT)
    received2 = top.place("Received2", DATA, init=[""])
    top.substitute("Sender", sender, {"A": A, "D": D})
    top.substitute("Network", network, {"C2": C2, "B1": B1, "B2": B2, "A": A, "C1": C1, "D": D})
    top.substitute("RecNo1", receiver, {"B": B1, "Received": received1, "C": C1})
    top.substitute("RecNo2", receiver, {"Received": received2, "C": C2, "B": B2})
    return cpn.Net(top, name="HierarchicalProtocol")
