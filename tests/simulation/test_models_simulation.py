"""The timed protocol and the performance protocol run with their monitors."""

from __future__ import annotations

import pytest

from cpn.simulator import Simulator
from models.classic import performance_protocol, timed_protocol


def test_timed_protocol_delivers_everything():
    net = timed_protocol.net()
    sim = Simulator(net, seed=12, monitors=timed_protocol.monitors(net))
    r = sim.run(until=100_000)
    assert r.reason == "dead"  # all packets acknowledged: nothing left to send
    text = "".join(timed_protocol.PACKETS[:-1])
    assert list(net.tokens(r.state, "Received")) == [text]
    ok = sim.monitor("SuccessfulReceptionTime").statistics
    assert ok.count == len(timed_protocol.PACKETS)
    assert ok.minimum >= 9 + 25 + 17  # send, fastest transmission, receive
    assert sim.monitor("PacketReceptions").count == ok.count + sim.monitor("DuplicateReceptions").statistics.sum


def test_timed_protocol_perfect_network_is_deterministic():
    net = timed_protocol.net(success=10, net_delay=(30, 30), wait=1000)
    sim = Simulator(net, seed=0, monitors=timed_protocol.monitors(net))
    sim.run()
    times = sim.monitor("SuccessfulReceptionTime").statistics.values
    # a packet every 9 + 30 + 17 + 30 + 7 = 93 time units; first reception ends at 9 + 30 + 17 = 56
    assert times == tuple(39 + 93 * i for i in range(8))
    assert sim.monitor("DuplicateReceptions").statistics.sum == 0


def test_performance_protocol_monitors():
    net = performance_protocol.net()
    sim = Simulator(net, seed=21, monitors=performance_protocol.monitors(net, packets=100))
    r = sim.run()
    assert r.reason == "breakpoint" and r.breakpoint == "PacketsReceived"
    m = {x.name: x for x in sim.monitors}
    delay = m["DataPacketDelay"].statistics
    assert delay.count in (100, 101) and delay.minimum >= 9 + 25 + 17  # stops at the reception with k = 101
    thr = m["Throughput"].statistics.last
    assert thr == pytest.approx(delay.count / r.time)
    assert thr == pytest.approx(1 / 200, rel=0.1)  # one packet per 200 time units arrives
    util = m["ReceiverUtilization"].statistics.last
    assert 0 < util < 1
    assert m["NetworkBufferQueue"].statistics.timed and m["PacketsToSendQueue"].statistics.average > 0
    assert m["DuplicateReceptions"].statistics.sum + delay.count == m["DataPacketReceptions"].count


def test_performance_protocol_parameters():
    with pytest.raises(Exception, match="integer"):
        performance_protocol.net(success_rate=95, success_levels=10)
    net = performance_protocol.net(success_rate=100, packet_delay=(50, 50))
    sim = Simulator(net, seed=0, monitors=performance_protocol.monitors(net, packets=10))
    sim.run()
    assert sim.monitor("DuplicateReceptions").statistics.sum == 0
    # no loss, fixed delays: each packet takes 9 + 50 + 17 = 76 after arrival
    assert set(sim.monitor("DataPacketDelay").statistics.values) == {76}
