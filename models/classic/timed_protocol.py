"""The timed protocol, CPN Tools sample net.

Source: ``cpntools-samples/TimedProtocol/TimedProtocol.cpn`` (page
``Top``).  CPN ML declarations::

    colset INT = int timed;
    colset DATA = string;
    colset INTxDATA = product INT * DATA timed;
    var n, k, wait : INT;
    var p, str : DATA;
    val stop = "########";
    colset Ten0 = int with 0..10;
    colset Ten1 = int with 1..10;
    var s : Ten0;
    var r : Ten1;
    fun OK(s:Ten0, r:Ten1) = (r<=s);
    colset NetDelay = int with 25..75;
    fun DEL() = NetDelay.ran();

A sender sends eight packets over a lossy network with random delays and
retransmits each after ``Wait`` (100) time units until it is acknowledged.

=================  =========================================================
Send Packet @+9    ``Send (n,p)`` -> ``Send (n,p)@+wait``, ``A (n,p)``;
                   ``NextSend n`` and ``Wait wait`` (double arcs)
Transmit Packet    ``A (n,p)``, ``SP s`` (double arc) ->
@+DEL()            ``B (if OK(s,r) then 1`(n,p) else empty)``
Receive Packet     ``B (n,p)``, ``NextRec k``, ``Received str`` ->
@+17               ``NextRec``, ``C``: ``if n=k then k+1 else k``;
                   ``Received (if n=k andalso p<>stop then str^p else str)``
Transmit Ack       ``C n``, ``SA s`` (double arc) ->
@+DEL()            ``D (if OK(s,r) then 1`n else empty)``
Receive Ack @+7    ``D n``, ``NextSend k`` -> ``NextSend n``
=================  =========================================================

**Randomness.**  ``r`` (``Ten1``, bound by no arc) is a free variable, as in
CPN Tools, so ``OK(s,r)`` succeeds with probability ``s/10`` under a uniform
draw.  ``DEL()`` (``NetDelay.ran()``) becomes a second free variable ``d``
over ``NetDelay`` used as the transition delay: each delay is a binding
element of its own, the state space explores every delay, and the simulator
draws one uniformly.  (Use ``policy="transition"`` in the simulator for CPN
Tools' transition-first choice; with the default uniform choice over binding
elements, a transmission with its 10 x 51 bindings per packet is
correspondingly more likely than Send Packet when both are enabled at the
same moment.)

Deviations: the CPN ML variable ``str`` is called ``data``; ``packets``
(the texts), ``wait``, ``success`` (the tokens on ``SP``/``SA``) and
``net_delay`` (the ``NetDelay`` range; ``(50, 50)`` makes it fixed) are
parameters.  The file defines no monitors; :func:`monitors` returns the
natural ones (see there).

>>> tp = net()
>>> tp.transition("Send Packet").name, tp.is_timed
("Top'Send Packet 1", True)
>>> from cpn.simulator import Simulator
>>> sim = Simulator(tp, seed=1, monitors=monitors(tp))
>>> r = sim.run(until=5000)
>>> sim.state.marking[tp.place_index("Received")]
1`"Modelling and Analysis by Means of Coloured Petri Nets##"
>>> r.reason, sim.monitor("PacketReceptions").count >= 8
('dead', True)
"""

from __future__ import annotations

from collections.abc import Sequence

import cpn
from cpn import colours, empty, ms, var
from cpn.monitors import CountTransitionOccurrences, DataCollection, MarkingSize, Monitor

__all__ = ["net", "monitors", "PACKETS", "STOP"]

#: ``val stop = "########"``: the last packet
STOP = "########"
#: The data packets sent by default (``net(packets=...)``), :data:`STOP` last.
PACKETS = ("Modellin", "g and An", "alysis b", "y Means ", "of Colou", "red Petr", "i Nets##", STOP)


def net(
    packets: Sequence[str] = PACKETS,
    wait: int = 100,
    success: int = 8,
    net_delay: tuple[int, int] = (25, 75),
) -> cpn.Net:
    """The timed protocol; *success* of 10 transmissions succeed on average."""
    if not 0 <= success <= 10:
        raise cpn.ModelError(f"timed protocol: success must be in 0..10 (tokens on SP/SA), got {success!r}")
    lo, hi = net_delay
    INT = colours.integer("INT", timed=True)
    DATA = colours.string("DATA")
    INTxDATA = colours.product("INTxDATA", colours.integer("INT"), DATA, timed=True)
    Ten0 = colours.integer("Ten0", 0, 10)
    Ten1 = colours.integer("Ten1", 1, 10)
    NetDelay = colours.integer("NetDelay", lo, hi)
    n, k, w = var("n", INT), var("k", INT), var("wait", INT)
    p, data = var("p", DATA), var("data", DATA)
    s, r, d = var("s", Ten0), var("r", Ten1), var("d", NetDelay)

    top = cpn.Module("Top")
    next_rec = top.place("NextRec", INT, init=[1])
    next_send = top.place("NextSend", INT, init=[1])
    send = top.place("Send", INTxDATA, init=[(i, t) for i, t in enumerate(packets, 1)])
    wait_p = top.place("Wait", INT, init=[wait])
    a = top.place("A", INTxDATA)
    sp = top.place("SP", Ten0, init=[success])
    sa = top.place("SA", Ten0, init=[success])
    b = top.place("B", INTxDATA)
    c = top.place("C", INT)
    received = top.place("Received", DATA, init=[""])
    dd = top.place("D", INT)

    sendp = top.transition("Send Packet", delay=9)
    top.arc(send, sendp, (n, p))
    top.arc(sendp, send, (n, p), delay=lambda wait: wait)
    top.arc(next_send, sendp, n, both=True)
    top.arc(wait_p, sendp, w, both=True)
    top.arc(sendp, a, (n, p))

    tpk = top.transition("Transmit Packet", delay=lambda d: d, variables=[r, d])
    top.arc(a, tpk, (n, p))
    top.arc(sp, tpk, s, both=True)
    top.arc(tpk, b, lambda n, p, s, r: ms((n, p)) if r <= s else empty)

    rp = top.transition("Receive Packet", delay=17)
    top.arc(b, rp, (n, p))
    top.arc(next_rec, rp, k)
    top.arc(rp, next_rec, lambda n, k: k + 1 if n == k else k)
    top.arc(received, rp, data)
    top.arc(rp, received, lambda n, k, p, data: data + p if n == k and p != STOP else data)
    top.arc(rp, c, lambda n, k: k + 1 if n == k else k)

    ta = top.transition("Transmit Ack", delay=lambda d: d, variables=[r, d])
    top.arc(c, ta, n)
    top.arc(sa, ta, s, both=True)
    top.arc(ta, dd, lambda n, s, r: ms(n) if r <= s else empty)

    ra = top.transition("Receive Ack", delay=7)
    top.arc(dd, ra, n)
    top.arc(next_send, ra, k)
    top.arc(ra, next_send, n)
    return cpn.Net(top, name="TimedProtocol")


def monitors(net: cpn.Net) -> list[Monitor]:
    """Monitors for the timed protocol (the CPN Tools file defines none):

    * ``PacketReceptions`` -- occurrences of Receive Packet;
    * ``DuplicateReceptions`` -- per reception, 1 if it was a duplicate
      (``n <> k``), else 0 (its ``sum`` counts duplicates);
    * ``SuccessfulReceptionTime`` -- the model time of each in-order reception;
    * ``Marking_size_A``, ``Marking_size_B`` -- packets waiting at/in the
      network (timed statistics);
    * ``Retransmissions`` -- Send Packet occurrences.
    """
    del net  # the monitors resolve their names when attached
    return [
        CountTransitionOccurrences("Receive Packet", name="PacketReceptions"),
        DataCollection("DuplicateReceptions", lambda be, s: int(be["n"] != be["k"]), transitions="Receive Packet"),
        DataCollection("SuccessfulReceptionTime", lambda be, s: s.time,
                       predicate=lambda be, s: be["n"] == be["k"], transitions="Receive Packet"),
        MarkingSize("A"),
        MarkingSize("B"),
        CountTransitionOccurrences("Send Packet", name="Retransmissions"),
    ]
