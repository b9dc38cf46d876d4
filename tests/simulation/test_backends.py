"""The simulator's backends (issue 11, part 4): the Python path on the dependency index
and the compiled kernel make exactly the choices of the reference loop (the simulator
before them) for the same seed, their steps are arcs of the state space, the choice is
uniform over enabled binding elements, and monitors see the same steps."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

import cpn
from cpn.monitors import Breakpoint, CountTransitionOccurrences, MarkingSize, Monitor
from cpn.simulator import SimulationError, Simulator, current_random
from models.classic import performance_protocol, simple_protocol, timed_protocol
from models.classic.philosophers import coloured

BACKENDS = ("reference", "python", "compiled")


class Recorder(Monitor):
    """Every step it is told of: (step number, binding element, state)."""

    def __init__(self, name: str = "rec", transitions: object = None) -> None:
        super().__init__(name, transitions=transitions)  # type: ignore[arg-type]
        self.seen: list = []

    def step(self, net, be, state):  # type: ignore[no-untyped-def]
        self.seen.append((be, state))
        return False


def _run(net, backend, steps, seed=7, policy="binding", monitors=(), restart=True):
    sim = Simulator(net, seed=seed, log=True, policy=policy, backend=backend, monitors=monitors)
    done = 0
    while done < steps:
        r = sim.run(steps=steps - done, finish=False)
        done += r.steps
        if r.reason == "dead" and restart:
            sim.state = net.initial_state  # the kernel reloads the marking it did not make
        elif r.reason != "steps":
            break
    sim._rng_to_python()
    return sim, [(e.step, e.time, e.binding_element) for e in sim.log], sim._rng.random()


def _free_net() -> cpn.Net:
    """Priorities, a free variable, two arcs from one place, a two-token demand, inhibitor
    and reset arcs, a guard and a double arc: untimed, finite colour sets."""
    X = cpn.colours.integer("X", 1, 4)
    PH = cpn.colours.index("PH", 1, 3)
    x, p, q = cpn.var("x", X), cpn.var("p", PH), cpn.var("q", PH)
    top = cpn.Module("M")
    a = top.place("A", PH, init=list(PH.all()) * 2)
    b = top.place("B", PH)
    c = top.place("C", X)
    full = top.place("Full", cpn.UNIT)
    move = top.transition("Move", variables=[x])
    top.arc(a, move, p); top.arc(move, b, p); top.arc(move, c, x)
    top.inhibitor(full, move)
    pair = top.transition("Pair", guard=lambda p, q: p != q, priority=cpn.P_HIGH)
    top.arc(b, pair, p); top.arc(b, pair, q); top.arc(pair, a, lambda p, q: cpn.ms(q, p))
    top.arc(c, pair, x, both=True)
    drain = top.transition("Drain")
    top.arc(c, drain, cpn.Copies(2, x)); top.arc(drain, full, None)
    clear = top.transition("Clear", priority=cpn.P_LOW)
    top.arc(full, clear, None); top.reset(c, clear)
    back = top.transition("Back", priority=cpn.P_LOW)
    top.arc(b, back, p); top.arc(back, a, lambda p: PH.succ(p))
    return cpn.Net(top)


NETS = {  # name: (net, whether it unfolds for the kernel)
    "philosophers5": (lambda: coloured(5), True),
    "simple_protocol": (simple_protocol.net, False),  # infinite colour sets: the Python path
    "free_priorities": (_free_net, True),
}


@pytest.mark.parametrize("name", sorted(NETS))
@pytest.mark.parametrize("policy", ["binding", "transition"])
def test_untimed_backends_take_the_same_steps(name, policy):
    make, unfolds = NETS[name]
    net = make()
    ref = _run(net, "reference", 3000, policy=policy)
    for backend in ("python", "compiled" if unfolds else "auto"):
        got = _run(net, backend, 3000, policy=policy)
        assert got[1] == ref[1], backend
        assert got[0].state == ref[0].state and got[0].steps == ref[0].steps
        assert got[2] == ref[2]  # the random stream goes on where the reference's does
    assert got[0].engine == ("compiled" if unfolds else "python")


@pytest.mark.parametrize("make", [timed_protocol.net, lambda: timed_protocol.net(net_delay=(50, 50)),
                                  performance_protocol.net])
def test_timed_python_path_is_the_reference(make):
    net = make()
    mons = timed_protocol.monitors if "Timed" in net.name else performance_protocol.monitors
    ref = _run(net, "reference", 1500, seed=3, monitors=mons(net), restart=False)
    got = _run(net, "python", 1500, seed=3, monitors=mons(net), restart=False)
    assert got[1] == ref[1] and got[0].state == ref[0].state and got[2] == ref[2]
    ra, rb = ref[0], got[0]
    ra.finish(); rb.finish()
    for m in ra.monitors:
        a, b = m, rb.monitor(m.name)
        sa, sb = getattr(a, "statistics", None), getattr(b, "statistics", None)
        if sa is not None:
            assert (sa.count, sa.sum, sa.minimum, sa.maximum) == (sb.count, sb.sum, sb.minimum, sb.maximum), m.name
    assert ra.time == rb.time


def _timed_priority_net() -> cpn.Net:
    """Timed, with three priorities, a free variable as a delay and instances whose
    enabled prefixes become ready at different times (the Python path's ready-time
    bookkeeping: earliest, latest, the k-th ready prefix)."""
    INT = cpn.colours.integer("INT", timed=True)
    D = cpn.colours.integer("D", 1, 5)
    x, y, d = cpn.var("x", INT), cpn.var("y", INT), cpn.var("d", D)
    top = cpn.Module("Top")
    a = top.place("A", INT, init=[1, 2, 3, 4, 5])
    b = top.place("B", INT)
    go = top.transition("Go", delay=lambda d: d, variables=[d])
    top.arc(a, go, x)
    top.arc(go, b, x)
    c = top.place("C", INT)
    back = top.transition("Back", delay=2)
    top.arc(b, back, x)
    top.arc(back, a, x, delay=lambda x: x)
    top.arc(back, c, x)
    even = top.transition("Even", guard=lambda x: x % 2 == 0, priority=cpn.P_LOW)
    top.arc(c, even, x)
    swap = top.transition("Swap", guard=lambda x, y: x + y == 5, priority=cpn.P_HIGH, delay=1)
    top.arc(a, swap, x)
    top.arc(b, swap, y)
    top.arc(swap, a, y)
    top.arc(swap, b, x)
    return cpn.Net(top, name="TimedPriorities")


@pytest.mark.parametrize("policy", ["binding", "transition"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_timed_priorities_python_path_is_the_reference(policy, seed):
    net = _timed_priority_net()
    ref = _run(net, "reference", 400, seed=seed, policy=policy)
    got = _run(net, "python", 400, seed=seed, policy=policy)
    assert len(ref[1]) == 400
    assert {e[2].transition.name.split("'")[1].split()[0] for e in ref[1]} == {"Go", "Even", "Back", "Swap"}
    assert got[1] == ref[1] and got[0].state == ref[0].state and got[2] == ref[2]


def test_timed_until_and_transition_policy():
    net = timed_protocol.net()
    for policy in ("binding", "transition"):
        logs = []
        for backend in ("reference", "python", "auto"):
            sim = Simulator(net, seed=5, log=True, policy=policy, backend=backend)
            r = sim.run(until=1200)
            logs.append(([(e.time, e.binding_element) for e in sim.log], r.reason, r.time, sim.state))
        assert logs[0] == logs[1] == logs[2]


@pytest.mark.parametrize("backend", ["python", "compiled"])
def test_monitors_see_the_same_steps(backend):
    net = coloured(5)

    def mons():
        return [Recorder("all"), Recorder("eat", transitions=["TakeRight"]), MarkingSize("Eat"),
                CountTransitionOccurrences("Release"),
                Breakpoint("tenth release", lambda be, s: False, transitions="Release")]

    ref_mons, got_mons = mons(), mons()
    ref = _run(net, "reference", 400, monitors=ref_mons)
    got = _run(net, backend, 400, monitors=got_mons)
    assert got[1] == ref[1]
    for a, b in zip(ref_mons[:2], got_mons[:2]):
        assert a.seen == b.seen and len(a.seen) > 0
    assert ref_mons[2].statistics.values == got_mons[2].statistics.values
    assert ref_mons[3].count == got_mons[3].count


def test_breakpoint_stops_the_kernel_at_the_same_step():
    net = _free_net()
    out = []
    for backend in BACKENDS:
        count = {"n": 0}

        def third(be, s, count=count):
            count["n"] += 1
            return count["n"] == 3

        sim = Simulator(net, seed=2, log=True, backend=backend, monitors=[Breakpoint("bp", third)])
        r = sim.run(steps=10_000)
        out.append((r.reason, r.steps, sim.state, [e.binding_element for e in sim.log]))
    assert out[0][0] == "breakpoint" and out[0] == out[1] == out[2]


def test_compiled_steps_are_arcs_of_the_state_space():
    for net in (coloured(3), _free_net()):
        rec = Recorder()
        sim = Simulator(net, seed=11, backend="compiled", monitors=[rec])
        state = net.initial_state
        for _ in range(60):
            r = sim.run(steps=5, finish=False)
            for be, after in rec.seen:
                assert (be, after) in net.successors(state)
                state = after
            rec.seen.clear()
            if r.reason == "dead":
                assert net.successors(state) == []
                sim.state = state = net.initial_state
        assert state == sim.state


def _chi2_upper(df: int, p: float = 1e-6) -> float:
    """The upper *p* quantile of chi-square with *df* degrees of freedom (Wilson-Hilferty;
    z = 4.7534 for p = 1e-6)."""
    z = {1e-6: 4.753424}[p]
    h = 2.0 / (9.0 * df)
    return df * (1.0 - h + z * math.sqrt(h)) ** 3


def test_choice_is_uniform_over_binding_elements():
    # T1 has 20 bindings, T2 one, the marking never changes: each of the 21 is 1/21
    X = cpn.colours.integer("X", 1, 20)
    x = cpn.var("x", X)
    top = cpn.Module("M")
    p = top.place("P", cpn.UNIT, init=[()])
    t1 = top.transition("T1", guard=lambda x: True, variables=[x])
    top.arc(p, t1, None); top.arc(t1, p, None)
    t2 = top.transition("T2")
    top.arc(p, t2, None); top.arc(t2, p, None)
    net = cpn.Net(top)
    n = 21_000
    counts = {}
    for backend in ("reference", "compiled"):
        sim = Simulator(net, seed=2024, log=True, backend=backend)
        sim.run(steps=n)
        c: dict = {}
        for e in sim.log:
            c[e.binding_element] = c.get(e.binding_element, 0) + 1
        counts[backend] = c
        assert len(c) == 21
        expected = n / 21
        chi2 = sum((k - expected) ** 2 / expected for k in c.values())
        assert chi2 < _chi2_upper(20), (backend, chi2)
    # the two samples have the same distribution (here: they are the same sample)
    a, b = counts["reference"], counts["compiled"]
    chi2 = sum((a[k] - b[k]) ** 2 / (a[k] + b[k]) for k in a if a[k] + b[k])
    assert chi2 < _chi2_upper(20)


def test_kernel_random_numbers_are_cpythons():
    from cpn import _sim_jit

    r = random.Random(99)
    for _ in range(700):  # past one twist of the state
        r.random()
    version, internal, gauss = r.getstate()
    mt = np.array(internal[:624], dtype=np.int64)
    pos = np.array([internal[624]], dtype=np.int64)
    assert _sim_jit.mt_randoms(mt, pos, 2000).tolist() == [r.random() for _ in range(2000)]


def test_auto_switches_to_the_kernel_mid_run():
    net = coloured(4)
    ref = Simulator(net, seed=8, log=True, backend="reference")
    auto = Simulator(net, seed=8, log=True)
    for sim in (ref, auto):
        done = 0
        while done < 7000:
            r = sim.run(steps=7000 - done, finish=False)
            done += r.steps
            if r.reason == "dead":
                sim.state = net.initial_state
    assert auto.engine == "compiled"
    assert [e.binding_element for e in ref.log] == [e.binding_element for e in auto.log]
    assert [e.step for e in auto.log] == list(range(1, 7001))


def test_kernel_refuses_drawing_nets():
    # an inscription that draws from the simulator's random source is not unfolded
    # (timed nets: tests/simulation/test_timed_kernel.py)
    B = cpn.colours.integer("B", 0, 1)
    top = cpn.Module("Coin")
    side = top.place("Side", B, init=[0])
    flip = top.transition("Flip")
    b = cpn.var("b", B)
    top.arc(side, flip, b)
    top.arc(flip, side, lambda b: int(current_random().random() < 0.5) if current_random() else b)
    net = cpn.Net(top)
    with pytest.raises(SimulationError, match="draws random numbers"):
        Simulator(net, seed=1, backend="compiled").run(steps=5)
    a = Simulator(net, seed=4, log=True, backend="reference")
    a.run(steps=6000)
    c = Simulator(net, seed=4, log=True)
    c.run(steps=6000)
    assert c.engine == "python" and a.state == c.state
    assert [e.binding_element for e in a.log] == [e.binding_element for e in c.log]


def test_backend_is_checked():
    with pytest.raises(SimulationError, match="backend"):
        Simulator(coloured(3), backend="numba")
