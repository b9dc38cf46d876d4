"""The simulator's factorised enumeration (cpn.sim_index, Mode.PREFIX) is the full one.

The binding plan says which trailing enumerations no guard or input arc uses
(``occurrence_enumerations``); the generated ``prefix`` stops before them.
Every prefix followed by every combination of those values, in product
order, must be exactly what ``enum`` yields, marking by marking -- this used
to be checked at run time on the initial marking only; here it is checked
along random runs.
"""

from __future__ import annotations

import pytest

import cpn
from cpn.emit import Mode
from cpn.sim_index import dependency_index, expand
from cpn.simulator import Simulator
from models.classic import performance_protocol, timed_protocol



def _free_net() -> cpn.Net:
    """A free variable used by an output arc only, next to priorities and a guard."""
    X = cpn.colours.integer("X", 1, 4)
    PH = cpn.colours.index("PH", 1, 3)
    x, p, q = cpn.var("x", X), cpn.var("p", PH), cpn.var("q", PH)
    top = cpn.Module("M")
    a = top.place("A", PH, init=list(PH.all()) * 2)
    b = top.place("B", PH)
    c = top.place("C", X)
    move = top.transition("Move", variables=[x])
    top.arc(a, move, p); top.arc(move, b, p); top.arc(move, c, x)
    pair = top.transition("Pair", guard=lambda p, q: p != q, priority=cpn.P_HIGH)
    top.arc(b, pair, p); top.arc(b, pair, q); top.arc(pair, a, lambda p, q: cpn.ms(q, p))
    top.arc(c, pair, x)
    return cpn.Net(top)


def _guarded_free_net() -> cpn.Net:
    """Free variables before, between and after checks: only the trailing unchecked ones are cut."""
    X = cpn.colours.integer("X", 1, 3)
    Y = cpn.colours.integer("Y", 0, 2)
    PH = cpn.colours.index("PH", 1, 3)
    p, x, y, z = cpn.var("p", PH), cpn.var("x", X), cpn.var("y", Y), cpn.var("z", X)
    top = cpn.Module("G")
    a = top.place("A", PH, init=list(PH.all()))
    b = top.place("B", cpn.colours.product("PXYZ", PH, X, Y, X))
    t = top.transition("T", guard=lambda p, x: x != int(p), variables=[x, y, z])
    top.arc(a, t, p)
    top.arc(t, b, lambda p, x, y, z: cpn.ms((p, x, y, z)))
    back = top.transition("Back")
    top.arc(b, back, (p, x, y, z))
    top.arc(back, a, p)
    return cpn.Net(top)


NETS = {
    "timed_protocol": timed_protocol.net,
    "timed_protocol_fixed": lambda: timed_protocol.net(net_delay=(50, 50)),
    "performance_protocol": performance_protocol.net,
    "free_priorities": _free_net,
    "guarded_free": _guarded_free_net,
}


@pytest.mark.parametrize("name", sorted(NETS))
def test_prefix_times_product_is_the_full_enumeration(name):
    net = NETS[name]()
    ix = dependency_index(net)
    factorised = [j for j, pl in enumerate(ix.plans) if pl.extra]
    assert factorised, "the net has a transition with occurrence-only free variables"
    sim = Simulator(net, seed=3, backend="python")
    for _ in range(60):
        m = sim.state.marking
        for j in factorised:
            assert list(expand(ix.plans[j], m, net.is_timed)) == list(net._compiled[j].enum(m))
        if sim.run(steps=1, finish=False).reason != "steps":
            break


def test_plan_says_what_is_cut():
    net = _guarded_free_net()
    plan = net.binding_plan("T")
    # x is checked by the guard; y and z are used by the output arc only
    assert plan.variables == ("p", "x", "y", "z")
    assert plan.prefix_variables == ("p", "x")
    assert [e.variable for e in plan.occurrence_enumerations] == ["y", "z"]
    assert dependency_index(net).plans[net.transition("T").index].mult == 3 * 3
    assert Mode.PREFIX.value == "prefix" and not Mode.PREFIX.fused
    # a plan without such variables has no prefix function
    back = net.binding_plan("Back")
    assert back.enabling_steps == len(back.steps) and back.prefix_variables == back.variables
    assert net._compiled[net.transition("Back").index].prefix is None
