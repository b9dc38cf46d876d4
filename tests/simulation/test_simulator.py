"""The simulator kernel: stop conditions, step-by-step use, reproducibility, and
that every simulated step is an arc of the state space (Hypothesis)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, rule

import cpn
from cpn.monitors import Breakpoint, UserDefined
from cpn.simulator import SimulationError, Simulator
from models.classic.philosophers import coloured


def test_same_seed_same_run(nets):
    net = nets.philosophers(5)
    a = Simulator(net, seed=11, log=True); a.run(steps=40)
    b = Simulator(net, seed=11, log=True); b.run(steps=40)
    assert [e.binding_element for e in a.log] == [e.binding_element for e in b.log]
    assert a.state == b.state


def test_different_seeds_differ(nets):
    net = nets.ring(6)
    runs = set()
    for k in range(5):
        sim = Simulator(net, seed=k, log=True)
        sim.run(steps=30)
        runs.add(tuple(e.binding_element for e in sim.log))
    assert len(runs) > 1


def test_seed_sequence_and_recorded_entropy(nets):
    net = nets.ring()
    sim = Simulator(net)  # fresh entropy, recorded
    sim.run(steps=20)
    again = Simulator(net, seed=sim.seed)
    again.run(steps=20)
    assert again.state == sim.state
    child = np.random.SeedSequence(5).spawn(2)[1]
    s1 = Simulator(net, seed=child, log=True); s1.run(steps=10)
    s2 = Simulator(net, seed=np.random.SeedSequence(5).spawn(2)[1], log=True); s2.run(steps=10)
    assert s1.state == s2.state
    with pytest.raises(SimulationError, match="seed"):
        Simulator(net, seed="x")  # type: ignore[arg-type]


def test_stop_on_steps_and_dead(nets):
    r = Simulator(nets.ring(), seed=1).run(steps=7)
    assert (r.steps, r.reason) == (7, "steps")
    r = Simulator(nets.philosophers(3), seed=1).run(steps=10_000)
    assert r.reason == "dead" and r.steps < 10_000
    assert nets.philosophers(3).enabled(r.state) == []


def test_stop_until_moves_clock(ticker_net):
    sim = Simulator(ticker_net, seed=0)
    r = sim.run(until=5)
    assert (r.reason, r.steps, r.time) == ("until", 3, 5)  # occurrences at 0, 1, 3; the next at 6
    sim2 = Simulator(ticker_net, seed=0)
    assert sim2.run().reason == "dead" and sim2.time == 6


def test_breakpoint_stops(nets):
    net = nets.ring()
    bp = Breakpoint("back twice", lambda be, s: be.transition.label == "Ring'Back", transitions="Back")
    sim = Simulator(net, seed=3, monitors=[bp])
    r = sim.run(steps=100)
    assert r.reason == "breakpoint" and r.breakpoint == "back twice"
    assert sim.log is None and bp.hits == 1


def test_step_by_step(ticker_net):
    sim = Simulator(ticker_net, seed=0, log=True)
    (be,) = sim.enabled()
    assert be.binding == {"n": 0}
    sim.fire(be)
    assert sim.time == 0 and sim.enabling_time() == 1
    assert sim.advance_time() == 1
    be = sim.step()
    assert be is not None and be["n"] == 1 and sim.time == 1
    with pytest.raises(SimulationError, match="enabled at 3"):
        sim.advance_time(10)
    with pytest.raises(cpn.NotEnabledError):
        sim.fire(ticker_net.binding_element("Tick", n=7))
    assert [e.step for e in sim.log] == [1, 2]


def test_finish_is_final(ring_net):
    sim = Simulator(ring_net, seed=0)
    sim.run(steps=3)
    assert sim.finished
    with pytest.raises(SimulationError, match="finished"):
        sim.run(steps=1)


def test_chunks_equal_one_run(nets):
    net = nets.ring(5)
    a = Simulator(net, seed=9); a.run(steps=30)
    b = Simulator(net, seed=9)
    for _ in range(3):
        b.run(steps=10, finish=False)
    assert a.state == b.state and b.steps == 30


def test_interrupt_gives_partial_result(nets):
    def boom(value):
        raise KeyboardInterrupt

    mon = UserDefined("ctrl-c", predicate=lambda be, s: True, action=boom)
    sim = Simulator(nets.ring(), seed=0, monitors=[mon])
    r = sim.run(steps=50)
    assert r.interrupted and r.reason == "interrupted" and "partial" in str(r)
    assert sim.steps == 1


def test_transition_policy_is_uniform_over_transitions():
    # T1 has 20 bindings, T2 one: per-binding choice favours T1, CPN Tools' choice does not
    X = cpn.colours.integer("X", 1, 20)
    x = cpn.var("x", X)
    top = cpn.Module("M")
    p = top.place("P", cpn.UNIT, init=[()])
    t1 = top.transition("T1", guard=lambda x: True, variables=[x])
    top.arc(p, t1, None); top.arc(t1, p, None)
    t2 = top.transition("T2")
    top.arc(p, t2, None); top.arc(t2, p, None)
    net = cpn.Net(top)
    assert len(net.enabled(net.initial_state)) == 21
    counts = {}
    for policy in ("binding", "transition"):
        sim = Simulator(net, seed=4, log=True, policy=policy)
        sim.run(steps=2000)
        counts[policy] = sum(e.binding_element.transition.label == "M'T2" for e in sim.log) / 2000
    assert counts["transition"] == pytest.approx(0.5, abs=0.05)
    assert counts["binding"] == pytest.approx(1 / 21, abs=0.03)


def test_priorities_respected():
    top = cpn.Module("M")
    p = top.place("P", cpn.UNIT, init=[()] * 3)
    lo = top.transition("Low", priority=cpn.P_LOW)
    hi = top.transition("High", priority=cpn.P_HIGH)
    q = top.place("Q", cpn.UNIT)
    for t in (lo, hi):
        top.arc(p, t, None); top.arc(t, q, None)
    sim = Simulator(cpn.Net(top), seed=0, log=True)
    sim.run()
    assert [e.binding_element.transition.label for e in sim.log] == ["M'High"] * 3


class SimulatorIsStateSpace(RuleBasedStateMachine):
    """Every step the simulator makes is an arc of the state space."""

    def __init__(self) -> None:
        super().__init__()
        self.net = None
        self.sim = None

    @initialize(seed=st.integers(0, 2**32), n=st.integers(2, 4), policy=st.sampled_from(["binding", "transition"]))
    def setup(self, seed: int, n: int, policy: str) -> None:
        from models.classic.simple_protocol import net as simple  # an untimed net with free variables

        self.net = simple() if n == 4 else coloured(n)
        self.sim = Simulator(self.net, seed=seed, policy=policy, log=True)

    @rule()
    def random_step(self) -> None:
        before = self.sim.state
        arcs = self.net.successors(before)
        be = self.sim.step()
        if be is None:
            assert arcs == []
        else:
            assert (be, self.sim.state) in arcs

    @rule(data=st.data())
    def chosen_step(self, data) -> None:
        enabled = self.sim.enabled()
        if enabled:
            before = self.sim.state
            be = data.draw(st.sampled_from(enabled))
            after = self.sim.fire(be)
            assert (be, after) in self.net.successors(before)

    @invariant()
    def log_counts_steps(self) -> None:
        if self.sim is not None:
            assert len(self.sim.log) == self.sim.steps




TestSimulatorIsStateSpace = SimulatorIsStateSpace.TestCase
TestSimulatorIsStateSpace.settings = settings(max_examples=30, stateful_step_count=30, deadline=None)
