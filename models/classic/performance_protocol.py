"""The protocol for performance analysis, CPN book (Jensen & Kristensen) section 12.7.

Source: ``cpnbook/chapter12/12-7PerformanceProtocol.cpn``.  Pages
``System`` (substitution transitions ``DataPacket Arrival`` and
``Protocol``), ``DataPacketArrival`` and ``Protocol``.  CPN ML
declarations::

    colset NO = int timed;  colset DATA = string timed;  colset TOA = int;
    colset DATAPACKET = product NO * DATA * TOA timed;
    var n, k : NO;  var d, data : DATA;  var t : TOA;
    globref successrate = 90;  globref packetarrival = (200,200);
    globref packetdelay = (25,75);  globref retransmitwait = 175;
    fun Success() = discrete(0,100) < (!successrate);
    fun Delay() = discrete(!packetdelay);
    fun NextArrival() = discrete(!packetarrival);
    fun Wait() = !retransmitwait;
    fun NewDataPacket(n) = (n, "p"^NO.mkstr(n)^" ", ModelTime())

=====================  ======================================================
DataPacket Arrives     ``Next Arrival n`` -> ``Next Arrival n+1@+NextArrival()``,
                       ``Packets To Send NewDataPacket(n)``
Send Packet @+9        ``Packets To Send (n,d,t)`` -> ``(n,d,t)@+Wait()``,
                       ``A (n,d,t)``; ``NextSend n`` (double arc)
Transmit Packet        ``A (n,d,t)`` -> ``B (if Success() then 1`(n,d,t) else empty)``
@+Delay()
Receive Packet @+17    ``B (n,d,t)``, ``NextRec k``, ``Data Received data`` ->
                       ``NextRec``, ``C``: ``if n=k then k+1 else k``;
                       ``Data Received (if n=k then data^d else data)``
Transmit Ack           ``C n`` -> ``D (if Success() then 1`n else empty)``
@+Delay()
Receive Ack @+7        ``D n``, ``NextSend k`` -> ``NextSend (if n>k then n else k)``,
                       ``Ack Received (if n>k then 1`k else empty)``
Remove Packet          ``Packets To Send (n,d,t)@+Wait()``, ``Ack Received n``
=====================  ======================================================

Monitors (:func:`monitors`), as in the file: ``DataPacketReceptions``
(count of Receive Packet), ``DuplicateReceptions``, ``DataPacketDelay``
(``ModelTime()-t+17`` for in-order receptions), ``PacketsToSendQueue``
(timed), ``NetworkBufferQueue`` (timed, ``|B|+|D|``), ``Throughput`` and
``ReceiverUtilization`` (computed by their stop functions) and the
breakpoint ``PacketsReceived`` (``k > 1500``).

**Randomness** (see :mod:`cpn.simulator`): each random function is a free
variable over a small finite colour set, enumerated by the engine and drawn
uniformly by the simulator: ``Delay()`` -> ``delay`` over
``packet_delay[0]..packet_delay[1]`` (the transition delay);
``NextArrival()`` -> ``gap`` over the ``packet_arrival`` range;
``Success()`` -> ``ok`` over ``0..success_levels-1``, succeeding when
``ok < success_rate * success_levels / 100``.

Deviations:

* ``Success()``: CPN Tools draws ``discrete(0,100) < 90`` (90 of 101
  values, 89.1 %); here, with ``success_levels = 10``, 9 of 10 values (90 %).
  ``success_levels=101`` with ``success_rate=9000/101`` is not integral;
  choose ``success_levels`` so that ``success_rate * success_levels / 100``
  is an integer (100 gives 90 of 100).
* ``ModelTime()`` in ``NewDataPacket``: inscriptions cannot read the clock,
  so the ``Next Arrival`` token carries its arrival time as well,
  ``(n, at)`` with timestamp ``at``; since DataPacket Arrives is always
  enabled once its token is ready, it occurs exactly at ``at``, and the new
  packet is ``(n, "p{n} ", at)`` as in CPN Tools.
* ``Remove Packet``'s input arc ``(n,d,t)@+Wait()`` (a *preemptive*
  input-arc delay: the token may be taken up to ``Wait()`` before its
  timestamp) is not supported by the engine.  Remove Packet takes the packet
  when its timestamp is reached instead, with high priority so that it
  occurs before Send Packet would.  Send Packet only sends the packet
  numbered by ``NextSend``, which Receive Ack has already moved past an
  acknowledged packet, so no extra retransmission happens; only the
  occupancy of ``Packets To Send`` differs, and ``PacketsToSendQueue``
  therefore counts the packets not yet acknowledged (``n >= NextSend``)
  rather than the raw marking size (it drops a packet when Receive Ack
  occurs, 7 time units before CPN Tools' Remove Packet would).
* ``DATA`` is timed in the file (so ``Data Received`` holds a timed string);
  kept.  The ``configs``/``runconfig`` batch functions are replaced by
  :func:`analysis.performance.replicate` and the parameters of :func:`net`.

>>> pp = net()
>>> sorted(t.name for t in pp.transitions)[:3]
["DataPacketArrival'DataPacket Arrives 1", "Protocol'Receive Ack 1", "Protocol'Receive Packet 1"]
>>> from cpn.simulator import Simulator
>>> sim = Simulator(pp, seed=5, monitors=monitors(pp, packets=20))
>>> sim.run().reason
'breakpoint'
>>> sim.monitor("DataPacketDelay").statistics.minimum >= 9 + 25 + 17
True
"""

from __future__ import annotations

from typing import Any

import cpn
from cpn import P_HIGH, colours, empty, ms, var
from cpn.monitors import Breakpoint, CountTransitionOccurrences, DataCollection, Monitor

__all__ = ["net", "monitors"]


def net(
    success_rate: int = 90,
    packet_arrival: tuple[int, int] = (200, 200),
    packet_delay: tuple[int, int] = (25, 75),
    retransmit_wait: int = 175,
    success_levels: int = 10,
) -> cpn.Net:
    """The performance protocol with the book's globref values as defaults."""
    # Long by design: a net's description: one place, transition or arc per line.
    threshold = success_rate * success_levels / 100
    if threshold != int(threshold) or not 0 <= threshold <= success_levels:
        raise cpn.ModelError(
            f"performance protocol: success_rate * success_levels / 100 must be an integer in 0..success_levels, "
            f"got {success_rate} * {success_levels} / 100 = {threshold}"
        )
    threshold = int(threshold)
    NO = colours.integer("NO", timed=True)
    INT = colours.integer("INT")
    DATA = colours.string("DATA", timed=True)
    TOA = colours.integer("TOA")
    DATAPACKET = colours.product("DATAPACKET", INT, colours.string("STRING"), TOA, timed=True)
    ARRIVAL = colours.product("ARRIVAL", INT, TOA, timed=True)
    DELAY = colours.integer("DELAY", *packet_delay)
    GAP = colours.integer("GAP", *packet_arrival)
    OK = colours.integer("OK", 0, success_levels - 1)
    n, k, at = var("n", NO), var("k", NO), var("at", TOA)
    d, data, t = var("d", DATA), var("data", DATA), var("t", TOA)
    delay, gap, ok = var("delay", DELAY), var("gap", GAP), var("ok", OK)

    # DataPacketArrival
    arrival = cpn.Module("DataPacketArrival")
    out = arrival.place("Packets To Send", DATAPACKET, port="out")
    nxt = arrival.place("Next Arrival", ARRIVAL, init=[(1, 0)])
    arr = arrival.transition("DataPacket Arrives", variables=[gap])
    arrival.arc(nxt, arr, (n, at))
    arrival.arc(arr, nxt, lambda n, at, gap: (n + 1, at + gap), delay=lambda gap: gap)
    arrival.arc(arr, out, lambda n, at: (n, f"p{n} ", at))

    # Protocol
    pr = cpn.Module("Protocol")
    to_send = pr.place("Packets To Send", DATAPACKET, port="in")
    b = pr.place("B", DATAPACKET)
    received = pr.place("Data Received", DATA, init=[""], port="out")
    next_send = pr.place("NextSend", NO, init=[1])
    a = pr.place("A", DATAPACKET)
    dd = pr.place("D", NO)
    c = pr.place("C", NO)
    next_rec = pr.place("NextRec", NO, init=[1])
    acked = pr.place("Ack Received", NO)

    send = pr.transition("Send Packet", delay=9)
    pr.arc(to_send, send, (n, d, t))
    pr.arc(send, to_send, (n, d, t), delay=retransmit_wait)
    pr.arc(next_send, send, n, both=True)
    pr.arc(send, a, (n, d, t))

    tp = pr.transition("Transmit Packet", delay=lambda delay: delay, variables=[delay, ok])
    pr.arc(a, tp, (n, d, t))
    pr.arc(tp, b, lambda n, d, t, ok: ms((n, d, t)) if ok < threshold else empty)

    rp = pr.transition("Receive Packet", delay=17)
    pr.arc(b, rp, (n, d, t))
    pr.arc(next_rec, rp, k)
    pr.arc(rp, next_rec, lambda n, k: k + 1 if n == k else k)
    pr.arc(received, rp, data)
    pr.arc(rp, received, lambda n, k, d, data: data + d if n == k else data)
    pr.arc(rp, c, lambda n, k: k + 1 if n == k else k)

    ta = pr.transition("Transmit Ack", delay=lambda delay: delay, variables=[delay, ok])
    pr.arc(c, ta, n)
    pr.arc(ta, dd, lambda n, ok: ms(n) if ok < threshold else empty)

    ra = pr.transition("Receive Ack", delay=7)
    pr.arc(dd, ra, n)
    pr.arc(next_send, ra, k)
    pr.arc(ra, next_send, lambda n, k: n if n > k else k)
    pr.arc(ra, acked, lambda n, k: ms(k) if n > k else empty)

    rm = pr.transition("Remove Packet", priority=P_HIGH)
    pr.arc(to_send, rm, (n, d, t))
    pr.arc(acked, rm, n)

    # System
    system = cpn.Module("System")
    packets = system.place("Packets To Send", DATAPACKET)
    data_received = system.place("Data Received", DATA, init=[""])
    system.substitute("DataPacket Arrival", arrival, {"Packets To Send": packets})
    system.substitute("Protocol", pr, {"Packets To Send": packets, "Data Received": data_received})
    return cpn.Net(system, name="PerformanceProtocol")


def monitors(net: cpn.Net, packets: int | None = 1500) -> list[Monitor]:
    """The monitors of the CPN model (see the module docstring).

    *packets*: the ``PacketsReceived`` breakpoint stops the run once
    ``k > packets`` (the book: 1500); ``None`` leaves it out.
    """
    i_send = net.place_index("Protocol'NextSend 1")
    i_queue = net.place_index("System'Packets To Send 1")
    i_b = net.place_index("Protocol'B 1")
    i_d = net.place_index("Protocol'D 1")
    i_rec = net.place_index("Protocol'NextRec 1")
    receive = "Protocol'Receive Packet 1"

    def unacknowledged(state: Any) -> int:
        (ns,) = list(state.marking[i_send])
        return sum(1 for (n, _, _) in state.marking[i_queue] if n >= ns)

    def buffers(state: Any) -> int:
        return state.marking[i_b].size + state.marking[i_d].size

    receptions = CountTransitionOccurrences(receive, name="DataPacketReceptions")
    delays = DataCollection("DataPacketDelay", lambda be, s: s.time - be["t"] + 17,
                            predicate=lambda be, s: be["n"] == be["k"], transitions=receive)

    def throughput(state: Any) -> float | None:
        return delays.count / state.time if state.time else None

    def utilization(state: Any) -> float | None:
        if not state.time:
            return None
        busy = receptions.count * 17
        (ts,) = [ts for _, ts in state.marking[i_rec].timed_items()]
        return (busy - max(ts - state.time, 0)) / state.time

    out: list[Monitor] = [
        receptions,
        DataCollection("DuplicateReceptions", lambda be, s: int(be["n"] != be["k"]), transitions=receive),
        delays,
        DataCollection("PacketsToSendQueue", lambda be, s: unacknowledged(s), init=unacknowledged, timed=True,
                       places=["System'Packets To Send 1", "Protocol'NextSend 1"]),
        DataCollection("NetworkBufferQueue", lambda be, s: buffers(s), init=buffers, timed=True,
                       transitions=[receive, "Protocol'Receive Ack 1", "Protocol'Transmit Ack 1",
                                    "Protocol'Transmit Packet 1"]),
        DataCollection("Throughput", lambda be, s: None, predicate=lambda be, s: False, stop=throughput,
                       transitions=receive),
        DataCollection("ReceiverUtilization", lambda be, s: None, predicate=lambda be, s: False,
                       stop=utilization, transitions=receive),
    ]
    if packets is not None:
        out.append(Breakpoint("PacketsReceived", lambda be, s: be["k"] > packets, transitions=receive))
    return out
