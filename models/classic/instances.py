"""The protocol with a reused transmission module (CPN book, chapter 5).

Source: ``cpnbook/chapter5/5-8Instances.cpn``, from Jensen & Kristensen,
*Coloured Petri Nets* (2009), section 5.3: the page ``Transmit`` is
instantiated twice, by the substitution transitions ``Transmit Data`` and
``Transmit Ack`` of page ``Network``.  Pages: ``Protocol`` (top; substitution
transitions ``Sender``, ``Receiver``, ``Network``), ``Sender``, ``Receiver``,
``Network``, ``Transmit``.  CPN ML declarations::

    colset E = with e;  colset INT = int;  colset BOOL = bool;
    colset STRING = string;
    colset DATA = STRING;
    colset NO = INT;
    colset NOxDATA = product NO * DATA;
    colset PACKET = union Data : NOxDATA + Ack : NO;
    var p : PACKET;
    var n, k : NO;
    var d, data : DATA;
    var success : BOOL;
    val AllPackets = 1`Data(1,"COL") ++ 1`Data(2,"OUR") ++ 1`Data(3,"ED ") ++
                     1`Data(4,"PET") ++ 1`Data(5,"RI ") ++ 1`Data(6,"NET");

Port/socket assignment (port -> socket):

* ``Protocol'Sender``: ``Packets To Send`` (I/O), ``A`` (Out), ``D`` (In);
* ``Protocol'Receiver``: ``Data Received`` (I/O), ``B`` (In), ``C`` (Out);
* ``Protocol'Network``: ``A`` (In), ``B`` (Out), ``C`` (In), ``D`` (Out)
  -- all to the places of the same name;
* ``Network'Transmit Data``: ``IN`` -> ``A``, ``OUT`` -> ``B``;
  ``Network'Transmit Ack``: ``IN`` -> ``C``, ``OUT`` -> ``D``.

Page ``Sender``: ``Send Packet`` reads ``NextSend n`` and ``Packets To Send
Data(n,d)`` (double arcs) and puts ``Data(n,d)`` on ``A``; ``Receive Ack``
takes ``D Ack(n)`` and ``NextSend k``, puts ``n`` on ``NextSend``.  Page
``Receiver``: ``Receive Packet`` takes ``B Data(n,d)``, ``Data Received
data``, ``NextRec k``; puts ``if n=k then data^d else data``,
``if n=k then k+1 else k`` and ``if n=k then Ack(k+1) else Ack(k)``.  Page
``Transmit``: ``Transmit`` takes ``IN p`` and puts ``if success then 1`p else
empty`` on ``OUT``.

Deviations: a union value ``Data(n,d)`` is ``PACKET.Data((n, d))`` (a
:class:`~cpn.colours.Variant`, a ``(tag, value)`` tuple).  The engine has no
variant pattern, so the input-arc pattern ``Data(n,d)`` is written as the tuple
pattern ``Tuple("Data", Tuple(n, d))`` and ``Ack(n)`` as
``Tuple("Ack", n)``; output arcs build the variant with a callable.  The
port places' initial markings (``AllPackets`` and ``""`` on the Sender's and
Receiver's I/O ports) are those of their sockets, as in CPN Tools.  The state
space is infinite (no limit on packets in transit), as in CPN Tools.

>>> net = net()
>>> [t.name for t in net.transitions]  # doctest: +NORMALIZE_WHITESPACE
["Sender'Send Packet 1", "Sender'Receive Ack 1", "Receiver'Receive Packet 1",
 "Transmit'Transmit 1", "Transmit'Transmit 2"]
>>> s1 = net.fire(net.initial_state, net.enabled(net.initial_state)[0])
>>> print(net.tokens(s1, "Protocol'A 1"))
1`Data((1,"COL"))
"""

from __future__ import annotations

import cpn
from cpn import colours, empty, ms, var
from cpn.inscriptions import Tuple

__all__ = ["ALL_PACKETS", "net"]

_DATA = ((1, "COL"), (2, "OUR"), (3, "ED "), (4, "PET"), (5, "RI "), (6, "NET"))
#: The ``(n, d)`` of ``AllPackets``.
ALL_PACKETS = _DATA


def net() -> cpn.Net:
    """The protocol of CPN book section 5.3, as shipped."""
    # Long by design: a net's description: one place, transition or arc per line.
    E = colours.enum("E", "e")  # declared in the CPN model, not used
    INT = colours.INT
    BOOL = colours.BOOL
    STRING = colours.STRING
    DATA = colours.alias("DATA", STRING)
    NO = colours.alias("NO", INT)
    NOxDATA = colours.product("NOxDATA", NO, DATA)
    PACKET = colours.union("PACKET", Data=NOxDATA, Ack=NO)
    p = var("p", PACKET)
    n, k = var("n", NO), var("k", NO)
    d, data = var("d", DATA), var("data", DATA)
    success = var("success", BOOL)
    del E

    def Data(n, d):
        return PACKET.Data((n, d))

    def Ack(n):
        return PACKET.Ack(n)

    all_packets = ms(*(Data(i, s) for i, s in _DATA))
    data_pattern = Tuple("Data", Tuple(n, d))

    # -- page Sender ----------------------------------------------------------
    sender = cpn.Module("Sender")
    s_packets = sender.place("Packets To Send", PACKET, init=all_packets, port="io")
    next_send = sender.place("NextSend", NO, init=[1])
    sD = sender.place("D", PACKET, port="in")
    sA = sender.place("A", PACKET, port="out")
    send_packet = sender.transition("Send Packet")
    receive_ack = sender.transition("Receive Ack")
    sender.arc(next_send, send_packet, n, both=True)
    sender.arc(s_packets, send_packet, data_pattern, both=True)
    sender.arc(sD, receive_ack, Tuple("Ack", n))
    sender.arc(send_packet, sA, Data)
    sender.arc(next_send, receive_ack, k)
    sender.arc(receive_ack, next_send, n)

    # -- page Receiver --------------------------------------------------------
    receiver = cpn.Module("Receiver")
    next_rec = receiver.place("NextRec", NO, init=[1])
    r_received = receiver.place("Data Received", DATA, init=[""], port="io")
    rB = receiver.place("B", PACKET, port="in")
    rC = receiver.place("C", PACKET, port="out")
    receive_packet = receiver.transition("Receive Packet")
    receiver.arc(receive_packet, next_rec, lambda n, k: k + 1 if n == k else k)
    receiver.arc(r_received, receive_packet, data)
    receiver.arc(next_rec, receive_packet, k)
    receiver.arc(receive_packet, r_received, lambda n, k, d, data: data + d if n == k else data)
    receiver.arc(rB, receive_packet, data_pattern)
    receiver.arc(receive_packet, rC, lambda n, k: Ack(k + 1) if n == k else Ack(k))

    # -- page Transmit ----------------------------------------------------------
    transmit = cpn.Module("Transmit", declarations=[success])
    t_in = transmit.place("IN", PACKET, port="in")
    t_out = transmit.place("OUT", PACKET, port="out")
    tr = transmit.transition("Transmit")
    transmit.arc(t_in, tr, p)
    transmit.arc(tr, t_out, lambda success, p: ms(p) if success else empty)

    # -- page Network ---------------------------------------------------------
    network = cpn.Module("Network")
    nA = network.place("A", PACKET, port="in")
    nB = network.place("B", PACKET, port="out")
    nD = network.place("D", PACKET, port="out")
    nC = network.place("C", PACKET, port="in")
    network.substitute("Transmit Data", transmit, {"IN": nA, "OUT": nB})
    network.substitute("Transmit Ack", transmit, {"IN": nC, "OUT": nD})

    # -- page Protocol (top) ------------------------------------------------------
    top = cpn.Module("Protocol")
    B = top.place("B", PACKET)
    data_received = top.place("Data Received", DATA, init=[""])
    A = top.place("A", PACKET)
    D = top.place("D", PACKET)
    C = top.place("C", PACKET)
    packets = top.place("Packets To Send", PACKET, init=all_packets)
    top.substitute("Sender", sender, {"D": D, "A": A, "Packets To Send": packets})
    top.substitute("Receiver", receiver, {"Data Received": data_received, "B": B, "C": C})
    top.substitute("Network", network, {"A": A, "B": B, "C": C, "D": D})
    return cpn.Net(top, name="Instances")
