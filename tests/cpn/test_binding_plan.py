"""The binding plan (cpn/binding_plan.py) on its own: the order of the matchers, where each guard
conjunct and demand check lands, which variables are enumerated.

The expectations are read off the models' arcs (see each test's comment), not off the output.
"""

from __future__ import annotations

import dataclasses

import pytest

import cpn
from cpn import colours, var
from cpn.binding_plan import BindingPlan, Enumeration, Matcher, binding_plan
from models.classic import distributed_database, resource_allocation, simple_protocol, telephones


def plan_of(net: cpn.Net, name: str) -> BindingPlan:
    return net.binding_plan(name)


def names(net: cpn.Net, indices) -> list[str]:
    return [net.places[i].name for i in indices]


def demands(net: cpn.Net, step) -> list[str]:
    return names(net, [d.place for d in step.demands])


# -- resource allocation ----------------------------------------------------------------------


def test_guard_lands_after_the_matcher_that_binds_its_variable():
    # T1: guard x = q; arcs A -x-> T1, R -e-> T1, S -e-> T1.  x is bound by matching A (its only
    # input term, so A's demand is the loop itself); R and S take constants: checked before any loop,
    # in place order (R was declared before S).
    net = resource_allocation.net()
    plan = plan_of(net, "T1")
    assert plan.variables == ("x",)
    assert len(plan.steps) == 2
    first, second = plan.steps
    assert first.binder is None and first.guards == ()
    assert demands(net, first) == ["Top'R 1", "Top'S 1"]
    m = second.binder
    assert isinstance(m, Matcher) and net.places[m.place].name == "Top'A 1"
    assert m.alone and [b.name for b in m.binds] == ["x"]
    assert [g.index for g in second.guards] == [0] and second.demands == ()
    assert plan.enumerations == ()


def test_input_expression_is_checked_once_its_variable_is_bound():
    # T3: C -x-> T3 binds x; T -(if x = p then 1`e else empty)-> T3 is an expression of x, so T's
    # demand is checked right after the matcher on C.
    net = resource_allocation.net()
    plan = plan_of(net, "T3")
    assert [net.places[m.place].name for m in plan.matchers] == ["Top'C 1"]
    assert plan.steps[0].demands == ()
    assert demands(net, plan.steps[1]) == ["Top'T 1"]


# -- the simple protocol ----------------------------------------------------------------------


def test_double_arcs_and_constants():
    # Send Packet: Send <-(n,p)-> (a double arc), NextSend -n-> and -> n (the same variable both
    # ways), Limit -e->, -> A (n,p).  The only matcher is the tuple on Send, binding n then p; NextSend's
    # n is then bound, so NextSend is a demand after it; Limit's constant is checked before any loop.
    # Send and NextSend get back what they gave: pure reads; only Limit and A are written.
    net = simple_protocol.net()
    plan = plan_of(net, "Send Packet")
    assert plan.variables == ("n", "p")
    assert [net.places[m.place].name for m in plan.matchers] == ["Top'Send 1"]
    assert plan.matchers[0].alone
    assert demands(net, plan.steps[0]) == ["Top'Limit 1"]
    assert demands(net, plan.steps[1]) == ["Top'NextSend 1"]
    pure = {net.places[e.place].name for e in plan.effects if e.pure_read}
    assert pure == {"Top'Send 1", "Top'NextSend 1"}
    assert set(names(net, plan.written)) == {"Top'Limit 1", "Top'A 1"}


def test_variable_of_output_arcs_only_is_enumerated_over_its_colour_set():
    # Transmit Packet: A -(n,p)-> binds n, p; Ok appears only in the output arcs' expressions, is
    # declared on BOOL, and so is enumerated (2 values) inside the matcher's loop.
    net = simple_protocol.net()
    plan = plan_of(net, "Transmit Packet")
    assert plan.variables == ("n", "p", "Ok")
    kinds = [type(s.binder).__name__ for s in plan.steps]
    assert kinds == ["NoneType", "Matcher", "Enumeration"]
    (en,) = plan.enumerations
    assert en.variable == "Ok" and en.colour_set.size == 2
    assert all(not s.guards and not s.demands for s in plan.steps)


def test_matchers_follow_the_order_of_the_input_places_first_arcs():
    # Receive Packet: B -(n,p)->, NextRec -k->, Received -str->: three matchers in that order,
    # each alone on its place (no demand checks at all).
    net = simple_protocol.net()
    plan = plan_of(net, "Receive Packet")
    assert [net.places[m.place].name for m in plan.matchers] == ["Top'B 1", "Top'NextRec 1", "Top'Received 1"]
    assert plan.variables == ("n", "p", "k", "str")
    assert all(m.alone for m in plan.matchers)
    assert all(not s.demands for s in plan.steps)


# -- the distributed database -----------------------------------------------------------------


def test_tuple_components_take_the_colour_set_of_the_products_component():
    # Rec Mes: Sent -(s,r)-> (Sent is MES, a subset of DBM x DBM) binds s and r, both known to be in
    # DBM, the variables' own colour set: no membership test.  Inactive -r-> is then a demand.
    net = distributed_database.net()
    plan = plan_of(net, "Rec Mes")
    (m,) = plan.matchers
    assert [(b.name, b.colour_set.name, b.check) for b in m.binds] == [("s", "DBM", None), ("r", "DBM", None)]
    assert demands(net, plan.steps[1]) == ["Top'Inactive 1"]


def test_constant_before_any_loop_expression_after_its_matcher():
    # Send Mes: Inactive -s-> binds s; Passive -e-> is a constant (before any loop); Unused -Mes(s)->
    # an expression of s (after the matcher).
    net = distributed_database.net()
    plan = plan_of(net, "Send Mes")
    assert demands(net, plan.steps[0]) == ["Top'Passive 1"]
    assert demands(net, plan.steps[1]) == ["Top'Unused 1"]


# -- the telephones: two matchers on one place ------------------------------------------------


def test_two_matchers_on_one_place_and_the_demand_of_their_sum():
    # BreakSen'RepConSen: Connected -x-> and Connected -y-> (two terms on one place, so neither is
    # alone), Connection -(x,y)->, Engaged -x->.  Matchers: x then y, both on Connected.  Engaged needs
    # only x: after the first; Connected (x ++ y) and Connection ((x, y)) need y: after the second.
    net = telephones.net(3)
    t = next(t for t in net.transitions if "RepConSen" in t.name)
    plan = net.binding_plan(t)
    connected = {net.places[m.place].name for m in plan.matchers}
    assert len(plan.matchers) == 2 and len(connected) == 1
    assert [b.name for m in plan.matchers for b in m.binds] == ["x", "y"]
    assert not any(m.alone for m in plan.matchers)
    after_x, after_y = plan.steps[1], plan.steps[2]
    assert [len(d.terms) for d in after_x.demands] == [1]            # Engaged: x
    assert sorted(len(d.terms) for d in after_y.demands) == [1, 2]   # Connection: (x,y); Connected: x ++ y
    (both,) = [d for d in after_y.demands if len(d.terms) == 2]
    assert net.places[both.place].name in connected
    assert [d.place for d in after_y.demands] == sorted(d.place for d in after_y.demands)


# -- a small net that uses every part of the plan ---------------------------------------------


def small_net() -> cpn.Net:
    N = colours.integer("N", 0, 9)
    SMALL = colours.integer("SMALL", 0, 3)
    B = colours.BOOL
    x, y, z = var("x", SMALL), var("y", N), var("z", B)
    top = cpn.Module("M")
    a = top.place("A", N, init=[1, 2, 5])
    b = top.place("B", colours.product("NxN", N, N), init=[(1, 2), (2, 3)])
    c = top.place("C", N)
    t = top.transition("T", guard=[lambda x: x > 0, lambda x, y: y > x, lambda x, z: z or x == 1],
                       variables=[z])
    top.arc(a, t, x)
    top.arc(b, t, (x, y))
    top.arc(t, c, y)
    return cpn.Net(top)


def test_each_guard_conjunct_lands_where_its_last_variable_is_bound():
    # x (declared on SMALL, narrower than A's N: tested) is bound by matching A; the tuple on B then
    # compares x and binds y; z is used only by the third conjunct and is enumerated over BOOL last.
    # Conjunct 1 (x) lands after A, conjunct 2 (x, y) after B, conjunct 3 (x, z) after z.
    net = small_net()
    plan = plan_of(net, "T")
    assert plan.variables == ("x", "y", "z")
    assert [type(s.binder) for s in plan.steps] == [type(None), Matcher, Matcher, Enumeration]
    assert [[g.index for g in s.guards] for s in plan.steps] == [[], [0], [1], [2]]
    (bx,) = plan.matchers[0].binds
    assert bx.name == "x" and bx.check is not None and bx.check.name == "SMALL"
    (by,) = plan.matchers[1].binds
    assert by.name == "y" and by.check is None


def test_the_enumeration_order_is_the_order_of_the_loops():
    # Outer loop over A's tokens (1, 2, 5 -> x = 1, 2; 5 is not in SMALL), then B's tokens ((1,2), (2,3)),
    # then z over BOOL (False, True).  x=1,y=2: z False passes (x == 1), z True passes;
    # x=2,y=3: only z True.
    net = small_net()
    got = [be.values for be in net.enabled(net.initial_state)]
    assert got == [(1, 2, False), (1, 2, True), (2, 3, True)]


def test_the_printed_plan():
    text = str(plan_of(small_net(), "T"))
    lines = text.splitlines()
    assert lines[0] == "binding plan of transition M'T 1, variables (x, y, z)"
    assert lines[1].startswith("  1. for each distinct token of M'A 1 matching x: bind x (alone")
    assert lines[2] == "     guard 1: expression(x)"
    assert lines[3].startswith("  2. for each distinct token of M'B 1 matching (x, y): bind y (alone")
    assert lines[4] == "     guard 2: expression(x, y)"
    assert lines[5] == "  3. for each z in colour set BOOL (2 values)"
    assert lines[6] == "     guard 3: expression(x, z)"
    assert lines[7:] == ["  effects:", "    M'A 1: takes x", "    M'B 1: takes (x, y)", "    M'C 1: gives y"]


def test_the_plan_is_immutable_data():
    plan = plan_of(small_net(), "T")
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.variables = ()  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.steps[1].binder.place = 0  # type: ignore[union-attr]
    assert isinstance(plan.steps, tuple) and all(isinstance(s.guards, tuple) for s in plan.steps)


def test_binding_plan_alone_rejects_an_unbound_variable_by_name():
    N = colours.integer("N", 0, 9)
    top = cpn.Module("M")
    a = top.place("A", N, init=[1])
    t = top.transition("T", guard=lambda w: w > 0)
    top.arc(a, t, var("x", N))
    flat = cpn.flatten.flatten(top)
    with pytest.raises(cpn.errors.InscriptionError, match=r"transition M'T 1: variable 'w' \(used in the guard\)"):
        binding_plan(flat, flat.transitions[0], {})
