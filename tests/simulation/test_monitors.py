"""Monitor kinds and statistics, checked by hand on the deterministic ticker:
Tick occurs at model times 0, 1, 3, 6 (n = 0, 1, 2, 3) and the token n+1 is
stamped now + n + 1."""

from __future__ import annotations

import math

import pytest

from cpn.monitors import (
    Breakpoint,
    CountTransitionOccurrences,
    DataCollection,
    ListLength,
    MarkingSize,
    MonitorError,
    PlaceContentBreakpoint,
    Statistics,
    TransitionEnabledBreakpoint,
    UserDefined,
    WriteInFile,
)
from cpn.simulator import Simulator
import cpn


def test_untimed_statistics_by_hand(ticker_net):
    dc = DataCollection("n", lambda be, s: be["n"], transitions="Tick")
    Simulator(ticker_net, seed=0, monitors=[dc]).run()
    s = dc.statistics
    assert s.values == (0, 1, 2, 3) and s.times == (0, 1, 3, 6)
    assert (s.count, s.sum, s.average, s.minimum, s.maximum, s.first, s.last) == (4, 6, 1.5, 0, 3, 0, 3)
    assert s.variance == pytest.approx(5 / 3)  # ((1.5^2 + 0.5^2) * 2) / 3
    assert s.std == pytest.approx(math.sqrt(5 / 3))


def test_timed_statistics_by_hand(nets):
    net = nets.ticker(limit=10)
    dc = DataCollection("n", lambda be, s: be["n"], transitions="Tick", timed=True)
    r = Simulator(net, seed=0, monitors=[dc]).run(until=8)  # next occurrence would be at 10
    assert r.reason == "until" and r.time == 8
    s = dc.statistics
    # 0 held 1, 1 held 2, 2 held 3, 3 held 2 (from 6 to the end at 8)
    assert s.weighted_sum == pytest.approx(0 * 1 + 1 * 2 + 2 * 3 + 3 * 2)
    assert s.interval == 8
    assert s.average == pytest.approx(14 / 8)
    assert s.mean == pytest.approx(1.5)
    m = 14 / 8
    assert s.variance == pytest.approx((1 * (0 - m) ** 2 + 2 * (1 - m) ** 2 + 3 * (2 - m) ** 2 + 2 * (3 - m) ** 2) / 8)
    assert s.as_dict()["start_time"] == 0


def test_statistics_edge_cases():
    s = Statistics()
    assert s.average is None and s.variance is None and s.as_dict()["count"] == 0
    s.add(5)
    assert s.variance is None and s.average == 5
    t = Statistics(timed=True)
    t.add(3, 2); t.add(7, 2)  # zero interval: falls back to the mean
    assert t.average == 5
    with pytest.raises(MonitorError, match="earlier"):
        t.add(1, 1)
    with pytest.raises(MonitorError, match="numbers"):
        Statistics().add("x")


def test_marking_size_is_timed_in_timed_net(ticker_net):
    ms_ = MarkingSize("C")
    Simulator(ticker_net, seed=0, monitors=[ms_]).run()
    assert ms_.statistics.timed and ms_.statistics.values == (1, 1, 1, 1, 1) and ms_.statistics.average == 1


def test_count_and_init_stop(ticker_net):
    cnt = CountTransitionOccurrences("Tick")
    final = DataCollection("final time", lambda be, s: None, stop=lambda s: s.time, init=lambda s: -1)
    Simulator(ticker_net, seed=0, monitors=[cnt, final]).run()
    assert cnt.count == 4 and cnt.statistics.sum == 4
    assert final.statistics.values == (-1, 6)


def test_monitor_only_sees_its_transitions(nets):
    net = nets.ring()
    seen = []
    um = UserDefined("watch Back", predicate=lambda be, s: True, action=seen.append, transitions="Back")
    sim = Simulator(net, seed=2, monitors=[um], log=True)
    sim.run(steps=40)
    assert len(seen) == sum(e.binding_element.transition.label == "Ring'Back" for e in sim.log)
    assert all(be.transition.label == "Ring'Back" for be in seen)


def test_place_content_breakpoints(nets):
    net = nets.ring(2)
    sim = Simulator(net, seed=1, monitors=[PlaceContentBreakpoint("B", empty=False)])
    r = sim.run(steps=100)
    assert r.reason == "breakpoint" and r.steps == 1
    sim = Simulator(net, seed=1, monitors=[PlaceContentBreakpoint("A", empty=True)])
    r = sim.run(steps=100)
    assert r.reason == "breakpoint" and not net.tokens(r.state, "A")


def test_transition_enabled_breakpoint(nets):
    net = nets.ring(3)
    sim = Simulator(net, seed=1, monitors=[TransitionEnabledBreakpoint("Back")])
    r = sim.run(steps=100)
    assert r.steps == 1 and r.breakpoint == "Back enabled"
    # timed: enabled only once the token is ready
    t = nets.ticker(limit=10)
    sim = Simulator(t, seed=0, monitors=[TransitionEnabledBreakpoint("Tick", enabled=False)])
    assert sim.run(steps=5).reason == "breakpoint" and sim.steps == 1


def test_generic_breakpoint_on_state(ticker_net):
    bp = Breakpoint("late", lambda be, s: s.time >= 3)
    r = Simulator(ticker_net, seed=0, monitors=[bp]).run()
    assert r.reason == "breakpoint" and r.time == 3


def test_list_length():
    L = cpn.colours.list_of("L", cpn.colours.integer("I", 0, 9), 0, 5)
    x = cpn.var("x", L)
    top = cpn.Module("Q")
    q = top.place("Queue", L, init=[()])
    push = top.transition("Push", guard=lambda x: len(x) < 3)
    top.arc(q, push, x); top.arc(push, q, lambda x: x + (1,))
    ll = ListLength("Queue")
    Simulator(cpn.Net(top), seed=0, monitors=[ll]).run()
    assert ll.statistics.values == (0, 1, 2, 3)


def test_list_length_needs_one_token(nets):
    ll = ListLength("A")
    with pytest.raises(MonitorError, match="exactly one"):
        Simulator(nets.ring(), seed=0, monitors=[ll]).run(steps=1)


def test_write_in_file(tmp_path, ticker_net):
    path = tmp_path / "obs.txt"
    wf = WriteInFile("w", str(path), lambda be, s: f"{s.time} {be['n']}", init=lambda s: "start",
                     stop=lambda s: f"end {s.time}")
    Simulator(ticker_net, seed=0, monitors=[wf]).run()
    assert path.read_text().splitlines() == ["start", "0 0", "1 1", "3 2", "6 3", "end 6"]


def test_user_defined_lifecycle(ticker_net):
    events = []
    um = UserDefined("u", init=lambda s: events.append("init"), predicate=lambda be, s: be["n"] % 2 == 0,
                     observation=lambda be, s: be["n"], action=events.append, stop=lambda s: events.append("stop"))
    Simulator(ticker_net, seed=0, monitors=[um]).run()
    assert events == ["init", 0, 2, "stop"]


def test_monitors_do_not_change_the_run(nets):
    net = nets.philosophers(4)
    plain = Simulator(net, seed=8, log=True)
    plain.run(steps=50)
    watched = Simulator(net, seed=8, log=True, monitors=[MarkingSize("Eat"), CountTransitionOccurrences("Release"),
                                                          DataCollection("x", lambda be, s: len(s.marking))])
    watched.run(steps=50)
    assert [e.binding_element for e in plain.log] == [e.binding_element for e in watched.log]


def test_bad_names_and_duplicates(nets):
    net = nets.ring()
    with pytest.raises(MonitorError, match="nope"):
        Simulator(net, monitors=[MarkingSize("nope")])
    with pytest.raises(Exception, match="unique"):
        Simulator(net, monitors=[MarkingSize("A"), MarkingSize("A")])
