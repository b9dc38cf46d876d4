"""Issue 13: the modelling API on careless input.

Every mistake is a :class:`cpn.CPNError` (and the natural builtin) naming the
element, the offending value and what was expected -- never a raw
``TypeError`` or an error about something else, and never a silent wrong
result.
"""

from __future__ import annotations

import math

import pytest

import cpn
from analysis import state_space
from cpn import colours, ms, var
from cpn.errors import ColourError, InscriptionError, ModelError

PH = colours.index("PH", 1, 3)
TT = colours.integer("TT", timed=True)


@pytest.mark.parametrize("guard", [True, False, 1, "x > 1", b"x", 3.5])
def test_guard_that_is_not_a_callable(guard):
    top = cpn.Module("M")
    with pytest.raises(ModelError) as e:
        top.transition("T", guard=guard)
    assert "transition M'T" in str(e.value) and repr(guard) in str(e.value) and "callable" in str(e.value)


@pytest.mark.parametrize("delay", [math.nan, math.inf, -math.inf, -3])
def test_non_finite_or_negative_transition_delay(delay):
    top = cpn.Module("M")
    with pytest.raises(ModelError) as e:
        top.transition("T", delay=delay)
    assert "M'T" in str(e.value) and repr(delay) in str(e.value) and "finite number >= 0" in str(e.value)


@pytest.mark.parametrize("delay", [math.nan, math.inf, -3])
@pytest.mark.parametrize("direction", ["in", "out"])
def test_non_finite_or_negative_arc_delay(delay, direction):
    top = cpn.Module("M")
    a = top.place("A", TT, init=[1])
    t = top.transition("T")
    with pytest.raises(ModelError) as e:
        if direction == "in":
            top.arc(a, t, var("n", TT), delay=delay)
        else:
            top.arc(t, a, var("n", TT), delay=delay)
    assert repr(delay) in str(e.value) and ("finite number >= 0" in str(e.value) or "non-negative number (finite)" in str(e.value))


def test_duplicate_declaration_names_the_variable_not_an_infinite_colour_set():
    top = cpn.Module("M")
    top.declare(var("x", PH))
    with pytest.raises(ModelError) as e:
        top.declare(var("x", colours.INT))
    assert "'x' declared twice" in str(e.value) and "PH and INT" in str(e.value)


def test_an_infinite_colour_set_is_true():
    assert colours.INT and colours.STRING and colours.integer("N", 0)  # `if cs:` never lists values


def test_huge_ranges_are_counted_not_listed():
    big = colours.integer("BIG", 1, 10**9)
    assert big.size == 10**9 and 10**9 in big and 0 not in big
    assert colours.product("P", big, big).size == 10**18
    with pytest.raises(ColourError, match="1000000000 values"):
        big.all()


def test_a_place_of_a_huge_range_is_explored_without_listing_it():
    BIG = colours.integer("BIG", 1, 10**9)
    n = var("n", BIG)
    top = cpn.Module("M")
    a = top.place("A", BIG, init=[1])
    t = top.transition("T", guard=lambda n: n < 4)
    top.arc(a, t, n)
    top.arc(t, a, lambda n: n + 1)
    ss = state_space(cpn.Net(top))
    assert ss.num_nodes == 4  # the compiled backend declines (too many colours) and says why
    assert ss.backend == "python" and "colours" in ss.backend_note


# -- inscriptions: checked, and their failures named (cpn/compiler.py) -------------------------


def _one_place_net(guard=None, arc=None, place_cs=PH, free: bool = False) -> cpn.Net:
    top = cpn.Module("M")
    a = top.place("A", place_cs, init=place_cs.all())
    b = top.place("B", place_cs, init=place_cs.all())
    t = top.transition("T", guard=guard)
    if not free:
        top.arc(a, t, var("p", place_cs))
    top.arc(b, t, arc if arc is not None else var("p", place_cs))
    return cpn.Net(top)


@pytest.mark.parametrize("value", ["no", "", 1, 0, None, [True]], ids=repr)
@pytest.mark.parametrize("backend", ["python", "auto"])
def test_guard_returning_a_non_boolean_is_an_error(value, backend):
    net = _one_place_net(guard=lambda p: value)
    with pytest.raises(InscriptionError) as e:
        state_space(net, backend=backend)
    text = str(e.value)
    assert "M'T 1" in text and "the guard" in text and repr(value) in text and "bool" in text


def test_guards_may_return_numpy_booleans():
    np = pytest.importorskip("numpy")
    ss = state_space(_one_place_net(guard=lambda p: np.int64(int(p)) < 3), backend="python")
    assert ss.num_nodes > 1


@pytest.mark.parametrize("backend", ["python", "auto"])
def test_input_arc_expression_outside_the_colour_set_is_an_error(backend):
    net = _one_place_net(arc=lambda p: 7)  # 7 is no value of PH: not "the transition is disabled"
    with pytest.raises(ColourError) as e:
        state_space(net, backend=backend)
    text = str(e.value)
    assert "M'T 1" in text and "7" in text and "M'B 1" in text and "PH" in text


@pytest.mark.parametrize("backend", ["python", "auto"])
def test_input_multiset_expression_outside_the_colour_set_is_an_error(backend):
    net = _one_place_net(arc=lambda p: ms(p, 9))
    with pytest.raises(ColourError, match=r"M'T 1.*9.*M'B 1"):
        state_space(net, backend=backend)


def test_a_failing_output_subtraction_names_the_transition_and_the_arc():
    top = cpn.Module("M")
    a = top.place("A", PH, init=PH.all())
    b = top.place("B", PH)
    t = top.transition("T")
    top.arc(a, t, var("p", PH))
    top.arc(t, b, lambda p: ms(p) - ms(PH(1), PH(1)))
    net = cpn.Net(top)
    with pytest.raises(cpn.errors.MultiSetError) as e:
        net.successors(net.initial_state)
    text = str(e.value)
    assert "M'T 1" in text and "arc expression to place M'B 1" in text and "cannot subtract" in text


@pytest.mark.parametrize("value", [lambda x: 1 if x == 0 else True, lambda x: ms(1) if x == 0 else ms(True)],
                         ids=["value", "multiset"])
def test_an_output_equal_to_a_valid_one_is_still_checked(value):
    """``True == 1`` in Python, but True is no value of an integer colour set: the
    explorer's memo of (old multiset, values moved) -> new multiset, which keeps the
    answer of binding x=0 (giving ``1``) for every content of B, must not answer for
    binding x=1 (giving ``True``) in the same state."""
    X, I = colours.integer("X", 0, 1), colours.integer("I", 0, 5)
    top = cpn.Module("M")
    a, b = top.place("A", X, init=X.all()), top.place("B", I)
    t = top.transition("T")
    top.arc(a, t, var("x", X), both=True)  # read: x=0 then x=1 in every state
    top.arc(t, b, value)
    with pytest.raises(ColourError, match=r"M'T 1.*True.*M'B 1|M'B 1.*True"):
        state_space(cpn.Net(top), backend="python", max_nodes=20)


def test_a_negative_arc_delay_names_the_transition_and_the_arc():
    top = cpn.Module("M")
    a = top.place("A", TT, init=[1])
    t = top.transition("T")
    n = var("n", TT)
    top.arc(a, t, n)
    top.arc(t, a, n, delay=lambda n: -3)
    net = cpn.Net(top)
    with pytest.raises(InscriptionError) as e:
        net.successors(net.initial_state)
    text = str(e.value)
    assert "M'T 1" in text and "delay of the arc to place M'A 1" in text and "-3" in text


def _closed_net(guard=None, arc=None) -> cpn.Net:
    """A transition without variables (the unfolding evaluates its inscriptions itself)."""
    top = cpn.Module("M")
    b = top.place("B", PH, init=PH.all())
    t = top.transition("T", guard=guard)
    top.arc(b, t, arc if arc is not None else PH(1))
    return cpn.Net(top)


# the compiled backend's unfolding declines these nets, so 'auto' gives the Python backend's named errors


@pytest.mark.parametrize("backend", ["python", "auto"])
def test_closed_guard_returning_a_non_boolean(backend):
    with pytest.raises(InscriptionError, match=r"M'T 1: the guard .*returned 'no'"):
        state_space(_closed_net(guard=lambda: "no"), backend=backend)


@pytest.mark.parametrize("backend", ["python", "auto"])
def test_closed_input_expression_outside_the_colour_set(backend):
    with pytest.raises(ColourError, match=r"M'T 1 takes token 7 from place M'B 1"):
        state_space(_closed_net(arc=lambda: 7), backend=backend)


def test_duplicate_net_declarations_are_refused():
    top = cpn.Module("M")
    a = top.place("A", PH, init=PH.all())
    t = top.transition("T", guard=lambda x: x == 1)
    top.arc(a, t, var("p", PH))
    with pytest.raises(ModelError, match=r"'x' declared twice with different colour sets \(PH and INT\)"):
        cpn.Net(top, declarations=[var("x", PH), var("x", colours.INT)])


def test_simulating_an_untimed_net_until_a_time_is_refused_not_a_hang():
    from cpn.simulator import SimulationError, Simulator

    top = cpn.Module("M")
    a = top.place("A", PH, init=PH.all())
    t = top.transition("T")
    top.arc(a, t, var("p", PH))
    top.arc(t, a, var("p", PH))
    sim = Simulator(cpn.Net(top), seed=1)
    with pytest.raises(SimulationError, match="untimed.*steps="):
        sim.run(until=5)
    assert sim.run(until=5, steps=10).steps == 10
    for bad in (math.nan, "5", True):
        with pytest.raises(SimulationError, match="until"):
            sim.run(until=bad, steps=1)
    with pytest.raises(SimulationError, match="seed"):
        Simulator(cpn.Net(top), seed=-1)


def _two_arcs(second, timed: bool = False):
    """Place B of PH x PH (timed or not) with two input arcs to T: the pattern (p, q) and *second*."""
    PP = colours.product("PP", PH, PH, timed=timed)
    p, q = var("p", PH), var("q", PH)
    top = cpn.Module("M")
    b = top.place("B", PP, init=ms((PH(1), PH(2)), (PH(2), PH(3))))
    t = top.transition("T")
    top.arc(b, t, (p, q))
    top.arc(b, t, second)
    top.arc(t, top.place("C", PH), p)
    return cpn.Net(top)


@pytest.mark.parametrize("timed", [False, True])
@pytest.mark.parametrize("second, bad", [
    (lambda p, q: (q, 7), "(ph(2), 7)"),                     # a plain value: the inline colour-set test
    (lambda p, q: ms((q, PH(3)), (p, 7)), "(ph(1), 7)"),     # a multiset: every value checked
    (lambda p, q: (q, True), "(ph(2), True)"),               # True == 1, but not an index value
])
def test_a_second_input_expression_outside_the_colour_set(second, bad, timed):
    # the demand of two arcs on one place is not covered: the value outside the colour set is
    # named, never taken for a binding that merely fails
    with pytest.raises(ColourError, match=r"M'T 1 takes token .* from place M'B 1") as e:
        state_space(_two_arcs(second, timed), backend="python")
    assert bad in str(e.value)


@pytest.mark.parametrize("timed", [False, True])
def test_a_second_input_expression_inside_the_colour_set_only_disables(timed):
    # (q, p) is in PP but not on B: the demand fails quietly and T never occurs
    ss = state_space(_two_arcs(lambda p, q: (q, p), timed), backend="python")
    assert (ss.num_nodes, ss.num_arcs) == (1, 0)
    # ... and (q, q+1) is there for the binding (1, 2): T occurs once
    ss = state_space(_two_arcs(lambda p, q: (q, PH.succ(q)), timed), backend="python")
    assert (ss.num_nodes, ss.num_arcs) == (2, 1)
