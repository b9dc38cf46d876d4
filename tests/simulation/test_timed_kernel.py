"""The timed kernel (:mod:`cpn.timed_kernel`, issue 11 part 4): on the lazily unfolded
net it makes exactly the Python path's steps for the same seed -- the same log, state,
model time and random stream -- through growth of the unfolding, steps left to Python,
monitors, breakpoints, ``until`` and the fall-back when the values keep growing."""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cpn
from cpn import timed_kernel
from cpn.monitors import Breakpoint, Monitor
from cpn.simulator import AUTO_STEPS_TIMED, SimulationError, Simulator
from models.classic import performance_protocol, timed_protocol
from models.classic.philosophers import coloured

pytest.importorskip("numba")


class Recorder(Monitor):
    """Every step it is told of: (binding element, state)."""

    def __init__(self, name: str = "rec", transitions: object = None) -> None:
        super().__init__(name, transitions=transitions)  # type: ignore[arg-type]
        self.seen: list = []

    def step(self, net, be, state):  # type: ignore[no-untyped-def]
        self.seen.append((be, state))
        return False


def _run(net, backend, steps, seed=7, policy="binding", monitors=(), until=None):
    """*steps* steps (a dead marking or *until* restarts from the initial state);
    returns the simulator, its log and the next random number."""
    sim = Simulator(net, seed=seed, log=True, policy=policy, backend=backend, monitors=monitors)
    done = 0
    while done < steps:
        r = sim.run(steps=steps - done, until=until, finish=False)
        done += r.steps
        if r.reason in ("dead", "until"):
            if not r.steps:  # dead from the start, or nothing before *until*
                break
            sim.state = net.initial_state
        elif r.reason != "steps":
            break
    sim._rng_to_python()
    return sim, [tuple(e) for e in sim.log], sim._rng.random()


def _same(net, steps=2000, **kw):
    """The kernel's run equals the Python path's; returns the kernel's simulator."""
    got = _run(net, "compiled", steps, **kw)
    ref = _run(net, "python", steps, **kw)
    assert got[1] == ref[1]
    assert got[0].state == ref[0].state and got[0].state.time == ref[0].state.time
    assert got[0].steps == ref[0].steps
    assert got[2] == ref[2]  # the random stream goes on where the Python path's does
    for (_, ta, _), (_, tb, _) in zip(got[1], ref[1]):
        assert type(ta) is type(tb)
    return got[0]


def _priority_net() -> cpn.Net:
    """Three priorities, a free variable as the delay, an input-arc time inscription and
    instances whose bindings become ready at different times."""
    INT = cpn.colours.integer("INT", timed=True)
    D = cpn.colours.integer("D", 1, 5)
    x, y, d = cpn.var("x", INT), cpn.var("y", INT), cpn.var("d", D)
    top = cpn.Module("Top")
    a = top.place("A", INT, init=[1, 2, 3, 4, 5])
    b = top.place("B", INT)
    c = top.place("C", INT)
    go = top.transition("Go", delay=lambda d: d, variables=[d])
    top.arc(a, go, x)
    top.arc(go, b, x)
    back = top.transition("Back", delay=2)
    top.arc(b, back, x)
    top.arc(back, a, x, delay=lambda x: x)
    top.arc(back, c, x)
    even = top.transition("Even", guard=lambda x: x % 2 == 0, priority=cpn.P_LOW)
    top.arc(c, even, x, delay=1)  # tokens of C may be taken 1 time unit early
    swap = top.transition("Swap", guard=lambda x, y: x + y == 5, priority=cpn.P_HIGH, delay=1)
    top.arc(a, swap, x)
    top.arc(b, swap, y)
    top.arc(swap, a, y)
    top.arc(swap, b, x)
    return cpn.Net(top, name="TimedPriorities")


@pytest.mark.parametrize("make", [timed_protocol.net, lambda: timed_protocol.net(net_delay=(50, 50)),
                                  lambda: timed_protocol.net(success=3, wait=60)])
@pytest.mark.parametrize("policy", ["binding", "transition"])
def test_timed_protocol_same_steps(make, policy):
    sim = _same(make(), 3000, policy=policy, seed=11)
    assert sim.engine == "compiled" and sim._kernel is not None
    assert sim._kernel.growths > 1  # the unfolding grew as the run met new values


@pytest.mark.parametrize("policy", ["binding", "transition"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_priorities_free_delays_and_early_tokens(policy, seed):
    sim = _same(_priority_net(), 600, policy=policy, seed=seed)
    assert {be.transition.name.split("'")[1].split()[0] for _, _, be in sim.log} == {"Go", "Even", "Back", "Swap"}


def test_until_moves_the_clock_as_the_python_path_does():
    net = timed_protocol.net()
    for until in (0, 1, 333, 1200):
        a = Simulator(net, seed=5, log=True, backend="compiled")
        b = Simulator(net, seed=5, log=True, backend="python")
        for sim in (a, b):
            for k in range(1, 4):
                sim.run(until=until * k, finish=False)
        assert a.state == b.state and a.state.time == b.state.time and a.steps == b.steps
        assert [tuple(e) for e in a.log] == [tuple(e) for e in b.log]


def test_monitors_and_breakpoints_see_the_same_steps():
    net = timed_protocol.net()
    runs = []
    for backend in ("compiled", "python"):
        rec = Recorder(transitions=["Receive Packet"])
        stop = Breakpoint("third ack", lambda be, s: be.transition.name.startswith("Top'Receive Ack")
                          and be["n"] == 3, transitions=["Receive Ack"])
        sim = Simulator(net, seed=2, log=True, backend=backend, monitors=[rec, stop])
        r = sim.run(steps=5000)
        runs.append((r.reason, r.breakpoint, r.steps, sim.state, rec.seen, [tuple(e) for e in sim.log]))
    assert runs[0] == runs[1]
    assert runs[0][0] == "breakpoint" and runs[0][4]


def test_monitors_of_the_performance_protocol():
    net = performance_protocol.net()
    got = _run(net, "compiled", 1500, seed=3, monitors=performance_protocol.monitors(net))
    ref = _run(net, "python", 1500, seed=3, monitors=performance_protocol.monitors(net))
    assert got[1] == ref[1] and got[0].state == ref[0].state and got[2] == ref[2]
    for m in ref[0].monitors:
        a, b = m, got[0].monitor(m.name)
        sa, sb = getattr(a, "statistics", None), getattr(b, "statistics", None)
        if sa is not None:
            assert (sa.count, sa.sum, sa.minimum, sa.maximum) == (sb.count, sb.sum, sb.minimum, sb.maximum)


def test_values_that_keep_growing_go_back_to_the_python_path():
    """The performance protocol's tokens carry their creation time: every step meets new
    values, so the kernel gives the unfolding up and the run goes on in Python (the
    same steps), and later simulators of the net do not try again."""
    net = performance_protocol.net()
    got = _run(net, "auto", AUTO_STEPS_TIMED + 1000, seed=4)  # (auto tries the kernel after that many steps)
    ref = _run(net, "python", AUTO_STEPS_TIMED + 1000, seed=4)
    assert got[1] == ref[1] and got[0].state == ref[0].state and got[2] == ref[2]
    assert got[0].engine == "python" and "keep growing" in got[0]._kernel_failed
    with pytest.raises(SimulationError, match="keep growing"):
        Simulator(net, seed=1, backend="compiled").run(steps=5)
    # a compiled run that gives up on the way says so
    fresh = performance_protocol.net()
    sim = Simulator(fresh, seed=4, backend="compiled")
    sim.run(steps=3000)
    assert sim.engine == "python" and sim.state == Simulator(fresh, seed=4, backend="python").run(steps=3000).state


def _escape_net() -> cpn.Net:
    """Steps the kernel leaves to Python: a float delay for one binding, an output
    token outside its colour set for another."""
    INT = cpn.colours.integer("INT", timed=True)
    SMALL = cpn.colours.integer("SMALL", 0, 9, timed=True)
    x = cpn.var("x", INT)
    top = cpn.Module("Top")
    a = top.place("A", INT, init=[0, 1, 2, 3])
    b = top.place("B", SMALL)
    go = top.transition("Go", delay=lambda x: 1.5 if x == 7 else x % 3)
    top.arc(a, go, x)
    top.arc(go, a, lambda x: (x + 1) % 9)
    top.arc(go, b, lambda x: 10 if x == 8 else x)
    eat = top.transition("Eat", delay=1)
    top.arc(b, eat, x)
    return cpn.Net(top, name="Escapes")


def test_steps_left_to_python_raise_and_continue_as_there():
    net = _escape_net()
    errors = []
    for backend in ("compiled", "python"):
        sim = Simulator(net, seed=9, log=True, backend=backend)
        try:
            sim.run(steps=400)
        except cpn.CPNError as e:
            errors.append((type(e), str(e), sim.state, sim.steps, [tuple(x) for x in sim.log]))
    assert len(errors) == 2 and errors[0] == errors[1]
    assert "not in colour set" in errors[0][1]


def test_float_times_run_on_the_python_path():
    INT = cpn.colours.integer("INT", timed=True)
    x = cpn.var("x", INT)
    top = cpn.Module("Top")
    a = top.place("A", INT, init=[0, 1])
    go = top.transition("Go", delay=lambda x: 0.5 if x == 3 else 1)
    top.arc(a, go, x)
    top.arc(go, a, lambda x: (x + 1) % 5)
    net = cpn.Net(top, name="Halves")
    sim = _same(net, 300, seed=1)
    assert isinstance(sim.state.time, float)  # after the first half step, times are floats
    assert sim._kernel is not None and sim._kernel.failed is None  # the kernel stays for int states


def test_refusals():
    INT = cpn.colours.integer("INT", timed=True)
    x = cpn.var("x", INT)
    top = cpn.Module("Top")
    a = top.place("A", INT, init=[0])
    g = top.place("G", INT)
    go = top.transition("Go")
    top.arc(a, go, x)
    top.arc(go, a, lambda x, now: now + x)
    top.arc(go, g, x)
    with pytest.raises(SimulationError, match="reads the model time"):
        Simulator(cpn.Net(top), seed=1, backend="compiled").run(steps=5)
    top2 = cpn.Module("Top")
    a = top2.place("A", INT, init=[0])
    g = top2.place("G", INT)
    go = top2.transition("Go")
    top2.arc(a, go, x)
    top2.arc(go, a, x)
    top2.inhibitor(g, go)
    with pytest.raises(SimulationError, match="inhibitor"):
        Simulator(cpn.Net(top2), seed=1, backend="compiled").run(steps=5)
    with pytest.raises(timed_kernel.NotSimulable, match="untimed"):
        timed_kernel.TimedKernelNet(coloured(3))


def _random_timed_net(seed: int) -> cpn.Net:
    """A small random timed net: places over small int sets (timed or not), transitions
    with one to three input arcs (variables or constants, two tokens sometimes), a guard
    sometimes, output arcs of expressions with delays, a free delay variable sometimes,
    priorities."""
    rnd = random.Random(seed)
    top = cpn.Module("R")
    sets = [cpn.colours.integer(f"C{i}", 0, rnd.randint(1, 3), timed=i == 0 or rnd.random() < 0.6)
            for i in range(4)]
    places = []
    for i in range(rnd.randint(2, 4)):
        cs = sets[0] if i == 0 else rnd.choice(sets)  # (a net with a timed colour set)
        hi = max(cs.all())
        tokens = [rnd.randint(0, hi) for _ in range(rnd.randint(1 if i == 0 else 0, 3))]
        places.append((top.place(f"P{i}", cs, init=tokens), cs))
    D = cpn.colours.integer("D", 0, rnd.randint(0, 3))
    for t in range(rnd.randint(1, 4)):
        names = [f"v{t}{k}" for k in range(3)]
        ins = rnd.sample(places, k=rnd.randint(1, min(3, len(places))))
        free = rnd.random() < 0.4
        delay: object = rnd.randint(0, 3)
        variables = []
        if free:
            dv = cpn.var(f"d{t}", D)
            variables.append(dv)
            delay = eval(f"lambda d{t}: d{t}")
        prio = rnd.choice([cpn.P_HIGH, cpn.P_NORMAL, cpn.P_NORMAL, cpn.P_LOW])
        vs = []
        for k, (p, cs) in enumerate(ins):
            vs.append(cpn.var(names[k], cs))
        guard = None
        if len(vs) >= 2 and rnd.random() < 0.4:
            a_, b_ = vs[0].name, vs[1].name
            guard = eval(f"lambda {a_}, {b_}: {a_} <= {b_}")
        tr = top.transition(f"T{t}", delay=delay, priority=prio, guard=guard, variables=variables)
        for k, ((p, cs), v) in enumerate(zip(ins, vs)):
            if rnd.random() < 0.2:
                top.arc(p, tr, cpn.Copies(2, v))
            else:
                top.arc(p, tr, v)
        for p, cs in rnd.sample(places, k=rnd.randint(1, len(places))):
            hi = max(cs.all())
            src = rnd.choice(vs).name
            shift = rnd.randint(0, 2)
            fn = eval(f"lambda {src}: ({src} + {shift}) % {hi + 1}")
            adelay = rnd.choice([None, None, 1, 2])
            top.arc(tr, p, fn, delay=adelay)
    return cpn.Net(top, name=f"Random{seed}")


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10**9), st.sampled_from(["binding", "transition"]))
def test_random_timed_nets(seed, policy):
    net = _random_timed_net(seed)
    try:
        timed_kernel.timed_kernel_net(net)
    except timed_kernel.NotSimulable as e:  # pragma: no cover - the generator makes none of these
        pytest.fail(str(e))
    _same(net, 300, seed=seed % 1000, policy=policy)


def _review_nets() -> dict[str, cpn.Net]:
    """Nets that once made the kernel differ from the Python path (a review's findings)."""
    INT = cpn.colours.integer("INT", timed=True)
    x = cpn.var("x", INT)
    nets = {}
    # two output arcs put the same value: the timestamps' room must hold both
    top = cpn.Module("Top")
    a = top.place("A", INT, init=[0])
    p = top.place("P", INT, init=cpn.MultiSet({1: 7, 2: 1}))
    t = top.transition("T", delay=10)
    top.arc(a, t, x); top.arc(t, p, 1); top.arc(t, p, 1)
    nets["two puts"] = cpn.Net(top, name="TwoPuts")
    # an expression takes an old and a new value of one place
    top = cpn.Module("Top")
    p, q, s, r = (top.place(n, INT, init=i) for n, i in (("P", [1]), ("Q", [1]), ("S", [0]), ("R", [])))
    gen = top.transition("Gen", delay=3)
    top.arc(s, gen, x); top.arc(gen, p, 2)
    t = top.transition("T", delay=1)
    top.arc(q, t, x); top.arc(p, t, lambda x: cpn.ms(x, x + 1)); top.arc(t, r, x)
    nets["old and new"] = cpn.Net(top, name="OldAndNew")
    # a demand of more tokens than a small saturated marking holds
    top = cpn.Module("Top")
    p = top.place("P", INT, init=cpn.MultiSet({1: 1500}))
    r = top.place("R", INT)
    t = top.transition("T", delay=1)
    top.arc(p, t, cpn.Copies(1200, x)); top.arc(t, r, x)
    nets["big demand"] = cpn.Net(top, name="BigDemand")
    # an input arc whose expression returns a timed multiset
    top = cpn.Module("Top")
    q = top.place("Q", INT, init=[1, 1])
    p = top.place("P", INT, init=[1])
    r = top.place("R", INT)
    t = top.transition("T", delay=1)
    top.arc(q, t, x); top.arc(p, t, lambda x: cpn.multiset.TimedMultiSet._make({x: (0,)})); top.arc(t, r, x)
    nets["timed input"] = cpn.Net(top, name="TimedInput")
    # times beyond int64
    for delay in (2**61, 2**64):
        top = cpn.Module("Top")
        a = top.place("A", INT, init=[0])
        t = top.transition("T", delay=delay)
        top.arc(a, t, x); top.arc(t, a, x)
        nets[f"delay {delay}"] = cpn.Net(top, name="Late")
    return nets


@pytest.mark.parametrize("name", sorted(_review_nets()))
def test_review_findings(name):
    _same(_review_nets()[name], 30, seed=3)
