"""The simple protocol, CPN Tools sample net (state-space version).

Source: ``cpntools-samples/SimpleProtocol/SimpleProtocol_OG.cpn`` (page
``Top``; its empty ``StateSpaceQueries`` page is left out).  CPN ML
declarations::

    colset INT = int;
    colset DATA = string;
    colset INTxDATA = product INT * DATA;
    var n, k : INT;
    var p, str : DATA;
    val stop = "########";
    colset Ten0 = int with 0..10;
    colset Ten1 = int with 1..10;
    var s : Ten0;
    var r : Ten1;
    colset BOOL = bool;
    var Ok : BOOL;
    colset E = with e;

(``Ten0``, ``Ten1``, ``s`` and ``r`` are declared but not used by this page.)
A sender transmits four packets ``(1,"Modellin")``, ``(2,"g and An")``,
``(3,"alysis##")``, ``(4,"########")`` over a lossy network to a receiver
that acknowledges each with the number of the packet it expects next.
``Limit`` (initially ``2`e``) bounds the packets and acknowledgements in
transit: ``Send Packet`` takes a token, a loss (``Ok = false``) or
``Receive Acknow.`` gives it back.

=================  =========================================================
Send Packet        ``Send (n,p)`` (double arc), ``NextSend n`` (in and out),
                   ``Limit e`` -> ``A (n,p)``
Transmit Packet    ``A (n,p)`` -> ``B (if Ok then 1`(n,p) else empty)``,
                   ``Limit (if Ok then empty else 1`e)``
Receive Packet     ``B (n,p)``, ``NextRec k``, ``Received str`` ->
                   ``NextRec``, ``C``: ``if n=k then k+1 else k``;
                   ``Received (if n=k andalso p<>stop then str^p else str)``
Transmit Acknow.   ``C n`` -> ``D (if Ok then 1`n else empty)``,
                   ``Limit (if Ok then empty else 1`e)``
Receive Acknow.    ``D n``, ``NextSend k`` -> ``NextSend n``, ``Limit e``
=================  =========================================================

``Ok`` is a free variable of ``Transmit Packet`` and ``Transmit Acknow.``:
each of its two values is a binding element of its own.

Deviations: ``limit``, the number of tokens on ``Limit``, is a parameter.
State space with ``limit = 2``: 428 nodes, 1130 arcs, one dead marking
(CPN Tools: the same).

>>> net = net()
>>> net.place("Limit").name, len(net.tokens(net.initial_state, "Limit"))
("Top'Limit 1", 2)
>>> s1 = net.fire(net.initial_state, net.binding_element("Send Packet", n=1, p="Modellin"))
>>> [net.format_binding(be) for be, _ in net.successors(s1) if be.transition.label == "Top'Transmit Packet"]
['(Top\\'Transmit Packet 1, <n=1,p="Modellin",Ok=false>)', '(Top\\'Transmit Packet 1, <n=1,p="Modellin",Ok=true>)']
"""

from __future__ import annotations

import cpn
from cpn import colours, empty, ms, var

__all__ = ["PACKETS", "STOP", "net"]

#: ``val stop = "########"``
STOP = "########"
#: The initial marking of ``Send``.
PACKETS = ((1, "Modellin"), (2, "g and An"), (3, "alysis##"), (4, "########"))


def net(limit: int = 2) -> cpn.Net:
    """The simple protocol with ``limit`` tokens on ``Limit`` (CPN Tools: 2)."""
    if not isinstance(limit, int) or limit < 0:
        raise ValueError(f"net(limit): a non-negative number of tokens, got {limit!r}")
    INT = colours.INT
    DATA = colours.string("DATA")
    INTxDATA = colours.product("INTxDATA", INT, DATA)
    Ten0 = colours.integer("Ten0", 0, 10)
    Ten1 = colours.integer("Ten1", 1, 10)
    BOOL = colours.BOOL
    E = colours.enum("E", "e")
    n, k = var("n", INT), var("k", INT)
    p, str_ = var("p", DATA), var("str", DATA)
    Ok = var("Ok", BOOL)
    e = cpn.Const("e")
    unused = [var("s", Ten0), var("r", Ten1)]  # declared in the CPN model, not used

    top = cpn.Module("Top", declarations=[Ok, *unused])
    A = top.place("A", INTxDATA)
    D = top.place("D", INT)
    B = top.place("B", INTxDATA)
    next_send = top.place("NextSend", INT, init=[1])
    send = top.place("Send", INTxDATA, init=PACKETS)
    received = top.place("Received", DATA, init=[""])
    next_rec = top.place("NextRec", INT, init=[1])
    C = top.place("C", INT)
    lim = top.place("Limit", E, init=ms(*["e"] * limit))

    send_packet = top.transition("Send Packet")
    top.arc(send, send_packet, (n, p), both=True)
    top.arc(send_packet, next_send, n)
    top.arc(next_send, send_packet, n)
    top.arc(lim, send_packet, e)
    top.arc(send_packet, A, (n, p))

    rec_ack = top.transition("Receive Acknow.")
    top.arc(next_send, rec_ack, k)
    top.arc(rec_ack, next_send, n)
    top.arc(D, rec_ack, n)
    top.arc(rec_ack, lim, e)

    transmit_packet = top.transition("Transmit Packet")
    top.arc(A, transmit_packet, (n, p))
    top.arc(transmit_packet, B, lambda Ok, n, p: ms((n, p)) if Ok else empty)
    top.arc(transmit_packet, lim, lambda Ok: empty if Ok else ms("e"))

    receive_packet = top.transition("Receive Packet")
    top.arc(B, receive_packet, (n, p))
    top.arc(next_rec, receive_packet, k)
    top.arc(receive_packet, next_rec, lambda n, k: k + 1 if n == k else k)
    top.arc(receive_packet, C, lambda n, k: k + 1 if n == k else k)
    top.arc(received, receive_packet, str_)
    top.arc(receive_packet, received, lambda n, k, p, str: str + p if n == k and p != STOP else str)

    transmit_ack = top.transition("Transmit Acknow.")
    top.arc(C, transmit_ack, n)
    top.arc(transmit_ack, D, lambda Ok, n: ms(n) if Ok else empty)
    top.arc(transmit_ack, lim, lambda Ok: empty if Ok else ms("e"))
    return cpn.Net(top, name="SimpleProtocol")
