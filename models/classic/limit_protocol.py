"""The protocol with a limit on the packets in transit (CPN book, chapter 7).

Source: ``cpnbook/chapter7/7-2LimitProtocol.cpn`` (page ``Protocol``), from
Jensen & Kristensen, *Coloured Petri Nets* (2009), section 7.2.  CPN ML
declarations::

    colset UNIT = unit;  colset INT = int;  colset BOOL = bool;
    colset STRING = string;
    colset DATA = STRING;
    colset NO = INT;
    colset NOxDATA = product NO * DATA;
    var n, k : NO;
    var d, data : DATA;
    var success : BOOL;
    val AllPackets = 1`(1,"COL") ++ 1`(2,"OUR") ++ 1`(3,"ED ") ++
                     1`(4,"PET") ++ 1`(5,"RI ") ++ 1`(6,"NET");

Initial marking: ``Packets To Send = AllPackets``, ``Data Received = 1`""``,
``NextSend = NextRec = 1`1``, ``Limit = 3`()``.

=================  =========================================================
Send Packet        ``Packets To Send (n,d)``, ``NextSend n`` (double arcs),
                   ``Limit ()`` -> ``A (n,d)``
Transmit Packet    ``A (n,d)`` -> ``B (if success then 1`(n,d) else empty)``,
                   ``Limit (if success then empty else 1`())``
Receive Packet     ``B (n,d)``, ``Data Received data``, ``NextRec k`` ->
                   ``Data Received (if n=k then data^d else data)``,
                   ``NextRec``, ``C``: ``if n=k then k+1 else k``
Transmit Ack       ``C n`` -> ``D (if success then 1`n else empty)``,
                   ``Limit (if success then empty else 1`())``
Receive Ack        ``D n``, ``NextSend k`` -> ``NextSend n``, ``Limit ()``
=================  =========================================================

``success`` is a free variable of the two transmit transitions: both values
are binding elements of their own.

Deviations: ``limit`` (tokens on ``Limit``) and ``packets`` (how many packets
``Packets To Send`` holds) are parameters.  The first six packets are those of
``AllPackets``; further packets (``packets > 6``) carry the data
``"P07"``, ``"P08"``, ... (the data do not change the state space: the string
on ``Data Received`` is determined by ``NextRec``).  State spaces (CPN Tools
and the CPN book give the same): ``limit=3, packets=6``: 13,215 nodes /
52,784 arcs, one dead marking; ``limit=1, packets=10``: 81 / 110;
``limit=2, packets=1``: 26 / 53.

>>> net = net(limit=2, packets=1)
>>> print(net.format_state(net.initial_state))
Protocol'Packets To Send 1: 1`(1,"COL")
Protocol'Data Received 1: 1`""
Protocol'NextSend 1: 1`1
Protocol'NextRec 1: 1`1
Protocol'Limit 1: 2`()
"""

from __future__ import annotations

import cpn
from cpn import colours, empty, ms, var

__all__ = ["all_packets", "net"]

_BOOK_DATA = ("COL", "OUR", "ED ", "PET", "RI ", "NET")


def all_packets(packets: int = 6) -> tuple[tuple[int, str], ...]:
    """The packets to send: ``AllPackets`` of the book for ``packets = 6``.

    >>> all_packets(2)
    ((1, 'COL'), (2, 'OUR'))
    >>> all_packets(8)[6:]
    ((7, 'P07'), (8, 'P08'))
    """
    return tuple((i, _BOOK_DATA[i - 1] if i <= len(_BOOK_DATA) else f"P{i:02d}") for i in range(1, packets + 1))


def net(limit: int = 3, packets: int = 6) -> cpn.Net:
    """The limit protocol with ``limit`` tokens on ``Limit`` and ``packets`` packets to send."""
    if not isinstance(limit, int) or limit < 0:
        raise ValueError(f"net(limit=...): a non-negative number of tokens, got {limit!r}")
    if not isinstance(packets, int) or packets < 0:
        raise ValueError(f"net(packets=...): a non-negative number of packets, got {packets!r}")
    UNIT = colours.UNIT
    INT = colours.INT
    BOOL = colours.BOOL
    STRING = colours.STRING
    DATA = colours.alias("DATA", STRING)
    NO = colours.alias("NO", INT)
    NOxDATA = colours.product("NOxDATA", NO, DATA)
    n, k = var("n", NO), var("k", NO)
    d, data = var("d", DATA), var("data", DATA)
    success = var("success", BOOL)
    unit = cpn.Const(())

    top = cpn.Module("Protocol", declarations=[success])
    to_send = top.place("Packets To Send", NOxDATA, init=all_packets(packets))
    B = top.place("B", NOxDATA)
    data_received = top.place("Data Received", DATA, init=[""])
    next_send = top.place("NextSend", NO, init=[1])
    A = top.place("A", NOxDATA)
    D = top.place("D", NO)
    C = top.place("C", NO)
    next_rec = top.place("NextRec", NO, init=[1])
    lim = top.place("Limit", UNIT, init=ms(*[()] * limit))

    send_packet = top.transition("Send Packet")
    transmit_packet = top.transition("Transmit Packet")
    receive_packet = top.transition("Receive Packet")
    transmit_ack = top.transition("Transmit Ack")
    receive_ack = top.transition("Receive Ack")

    top.arc(to_send, send_packet, (n, d), both=True)
    top.arc(transmit_packet, B, lambda success, n, d: ms((n, d)) if success else empty)
    top.arc(B, receive_packet, (n, d))
    top.arc(receive_packet, data_received, lambda n, k, d, data: data + d if n == k else data)
    top.arc(next_send, send_packet, n, both=True)
    top.arc(send_packet, A, (n, d))
    top.arc(A, transmit_packet, (n, d))
    top.arc(receive_packet, C, lambda n, k: k + 1 if n == k else k)
    top.arc(C, transmit_ack, n)
    top.arc(transmit_ack, D, lambda success, n: ms(n) if success else empty)
    top.arc(D, receive_ack, n)
    top.arc(receive_ack, next_send, n)
    top.arc(data_received, receive_packet, data)
    top.arc(next_rec, receive_packet, k)
    top.arc(receive_packet, next_rec, lambda n, k: k + 1 if n == k else k)
    top.arc(next_send, receive_ack, k)
    top.arc(lim, send_packet, unit)
    top.arc(receive_ack, lim, unit)
    top.arc(transmit_packet, lim, lambda success: empty if success else ms(()))
    top.arc(transmit_ack, lim, lambda success: empty if success else ms(()))
    return cpn.Net(top, name="LimitProtocol")
