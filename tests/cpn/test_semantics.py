"""The semantics of DESIGN.md points 1-8, one test (or a few) per point."""

import pytest

import cpn
from cpn import colours, ms, var
from cpn.errors import ColourError, InscriptionError, NotEnabledError

N = colours.integer("N", 0, 9)
U = colours.UNIT


def simple(init_a=(), init_b=()):
    top = cpn.Module("Top")
    a = top.place("A", N, init=list(init_a))
    b = top.place("B", N, init=list(init_b))
    return top, a, b


# 1. Marking: empty == absent, the initial state is never duplicated
def test_empty_and_absent_places_are_the_same_marking():
    top, a, b = simple([1])
    x = var("x", N)
    t = top.transition("Move")
    top.arc(a, t, x)
    top.arc(t, b, x)
    back = top.transition("Back")
    top.arc(b, back, x)
    top.arc(back, a, x)
    net = cpn.Net(top)
    s0 = net.initial_state
    s1 = net.fire(s0, net.enabled(s0)[0])
    s2 = net.fire(s1, net.enabled(s1)[0])
    assert s2 == s0 and hash(s2) == hash(s0)
    assert net.state({"Top'A 1": ms(1)}) == s0
    assert net.state({"Top'A 1": ms(1), "Top'B 1": cpn.empty}) == s0
    seen = {s0, s1, s2}
    assert len(seen) == 2


# 2. Enabling aggregates demand per place across arcs
def test_two_arcs_from_one_place_need_two_tokens():
    top, a, b = simple([1])
    t = top.transition("T")
    top.arc(a, t, 1)
    top.arc(a, t, 1)
    top.arc(t, b, 1)
    net = cpn.Net(top)
    assert net.enabled(net.initial_state) == []
    net2_top, a2, b2 = simple([1, 1])
    t2 = net2_top.transition("T")
    net2_top.arc(a2, t2, 1)
    net2_top.arc(a2, t2, 1)
    net2_top.arc(t2, b2, 1)
    net2 = cpn.Net(net2_top)
    (be,) = net2.enabled(net2.initial_state)
    s = net2.fire(net2.initial_state, be)
    assert net2.tokens(s, "A") == cpn.empty and net2.tokens(s, "B") == ms(1)


def test_pattern_and_expression_on_the_same_place_aggregate():
    top, a, b = simple([1, 2])
    x = var("x", N)
    t = top.transition("T")
    top.arc(a, t, x)
    top.arc(a, t, lambda x: x)  # the same token again: needs two copies
    top.arc(t, b, x)
    net = cpn.Net(top)
    assert net.enabled(net.initial_state) == []


# 3. Bindings: patterns, expressions, free variables, errors
def test_tuple_and_copies_patterns_bind():
    P = colours.product("P", N, N)
    top = cpn.Module("Top")
    a = top.place("A", P, init=[(1, 2), (3, 3), (4, 4)])
    b = top.place("B", N)
    x, y = var("x", N), var("y", N)
    t = top.transition("Same")
    top.arc(a, t, (x, x))  # only tuples with equal components
    top.arc(t, b, 2 * x)
    net = cpn.Net(top)
    got = sorted(be.binding["x"] for be in net.enabled(net.initial_state))
    assert got == [3, 4]
    s = net.fire(net.initial_state, net.binding_element("Same", x=3))
    assert net.tokens(s, "B") == ms(3, 3)
    t2 = top.transition("Pair")
    top.arc(a, t2, (x, y))
    net = cpn.Net(top)
    pairs = sorted((be["x"], be["y"]) for be in net.enabled(net.initial_state) if be.transition.label == "Top'Pair")
    assert pairs == [(1, 2), (3, 3), (4, 4)]


def test_n_copies_pattern_needs_n_tokens():
    top, a, b = simple([5, 5, 6])
    x = var("x", N)
    t = top.transition("T")
    top.arc(a, t, 2 * x)
    top.arc(t, b, x)
    net = cpn.Net(top)
    assert [be["x"] for be in net.enabled(net.initial_state)] == [5]


def test_free_variable_of_small_set_is_enumerated_each_value_one_binding():
    top, a, b = simple([1])
    x = var("x", N)
    ok = var("ok", colours.BOOL)
    t = top.transition("Send", variables=[ok])
    top.arc(a, t, x)
    top.arc(t, b, lambda x, ok: ms(x) if ok else cpn.empty)
    net = cpn.Net(top)
    bes = net.enabled(net.initial_state)
    assert sorted(be.binding["ok"] for be in bes) == [False, True]
    lost = net.fire(net.initial_state, net.binding_element("Send", x=1, ok=False))
    assert not net.tokens(lost, "B")


def test_unbound_variable_of_large_set_is_rejected_naming_transition_and_variable():
    top, a, b = simple([1])
    y = var("y", colours.INT)
    t = top.transition("T", variables=[y])
    top.arc(a, t, 1)
    top.arc(t, b, lambda y: y)
    with pytest.raises(InscriptionError, match=r"transition Top'T 1: variable 'y'.*infinite"):
        cpn.Net(top)


def test_undeclared_parameter_is_rejected():
    top, a, b = simple([1])
    t = top.transition("T", guard=lambda zz: zz > 0)
    top.arc(a, t, 1)
    with pytest.raises(InscriptionError, match=r"transition Top'T 1: variable 'zz' \(used in the guard\)"):
        cpn.Net(top)


def test_each_distinct_binding_once():
    top, a, b = simple([3, 3, 3])
    x = var("x", N)
    t = top.transition("T")
    top.arc(a, t, x)
    top.arc(t, b, x)
    net = cpn.Net(top)
    assert len(net.enabled(net.initial_state)) == 1  # three tokens, one binding
    assert len(net.successors(net.initial_state)) == 1


def test_guard_filters_bindings():
    top, a, b = simple(range(6))
    x = var("x", N)
    t = top.transition("Even", guard=[lambda x: x % 2 == 0, lambda x: x > 0])
    top.arc(a, t, x)
    top.arc(t, b, x)
    net = cpn.Net(top)
    assert sorted(be["x"] for be in net.enabled(net.initial_state)) == [2, 4]


def test_input_expression_is_evaluated_then_checked():
    top, a, b = simple([1, 2, 4])
    x = var("x", N)
    t = top.transition("Double")
    top.arc(a, t, x)
    top.arc(a, t, lambda x: 2 * x)
    top.arc(t, b, x)
    net = cpn.Net(top)
    assert sorted(be["x"] for be in net.enabled(net.initial_state)) == [1, 2]


# 4. Code segments
def test_code_segment_binds_outputs():
    top, a, b = simple([3])
    x = var("x", N)
    t = top.transition("Inc", code=lambda x: {"y": x + 1}, outputs=("y",))
    top.arc(a, t, x)
    top.arc(t, b, lambda y: y)
    net = cpn.Net(top)
    (be,) = net.enabled(net.initial_state)
    assert be.binding == {"x": 3}
    s = net.fire(net.initial_state, be)
    assert net.tokens(s, "B") == ms(4)


def test_code_segment_output_cannot_feed_guard():
    top, a, b = simple([3])
    x = var("x", N)
    t = top.transition("Inc", guard=lambda y: y > 0, code=lambda x: x + 1, outputs="y")
    top.arc(a, t, x)
    with pytest.raises(InscriptionError, match="output of the code segment"):
        cpn.Net(top)


# 5. Colour-set checks on produced tokens
def test_token_outside_colour_set_names_place_token_and_transition():
    top, a, b = simple([9])
    x = var("x", N)
    t = top.transition("Overflow")
    top.arc(a, t, x)
    top.arc(t, b, lambda x: x + 1)
    net = cpn.Net(top)
    with pytest.raises(ColourError, match=r"transition Top'Overflow 1 produced token 10 on place Top'B 1, which is not in colour set N"):
        net.successors(net.initial_state)


def test_initial_marking_checked():
    top = cpn.Module("Top")
    with pytest.raises(ColourError, match=r"place Top'A, initial marking: 42 is not in colour set N"):
        top.place("A", N, init=[42])


# 6. Time
def _timed_chain(delay_t=0, delay_arc=0):
    T = colours.integer("T", 0, 9, timed=True)
    top = cpn.Module("Top")
    a = top.place("A", T, init=[1])
    b = top.place("B", T)
    x = var("x", T)
    t = top.transition("Go", delay=delay_t)
    top.arc(a, t, x)
    top.arc(t, b, x, delay=delay_arc)
    t2 = top.transition("Back")
    top.arc(b, t2, x)
    top.arc(t2, a, x)
    return cpn.Net(top)


def test_delays_set_timestamps_now_plus_d():
    net = _timed_chain(delay_t=3, delay_arc=2)
    s1 = net.fire(net.initial_state, net.enabled(net.initial_state)[0])
    assert s1.time == 0
    assert net.tokens(s1, "B").timestamps(1) == (5,)


def test_clock_jumps_to_earliest_enabling_time():
    net = _timed_chain(delay_t=3, delay_arc=2)
    s1 = net.fire(net.initial_state, net.enabled(net.initial_state)[0])
    assert net.enabling_time(s1) == 5
    (be,) = net.enabled(s1)
    s2 = net.fire(s1, be)
    assert s2.time == 5
    assert net.tokens(s2, "A").timestamps(1) == (5,)


def test_binding_enabled_only_when_its_tokens_are_ready():
    T = colours.integer("T", 0, 9, timed=True)
    top = cpn.Module("Top")
    a = top.place("A", T, init=cpn.TimedMultiSet([(1, 0), (2, 7)]))
    b = top.place("B", T)
    x = var("x", T)
    t = top.transition("Go")
    top.arc(a, t, x)
    top.arc(t, b, x)
    net = cpn.Net(top)
    assert [be["x"] for be in net.enabled(net.initial_state)] == [1]
    s1 = net.fire(net.initial_state, net.enabled(net.initial_state)[0])
    assert net.enabling_time(s1) == 7 and [be["x"] for be in net.enabled(s1)] == [2]


def test_untimed_tokens_always_ready_in_timed_net():
    T = colours.integer("T", 0, 9, timed=True)
    top = cpn.Module("Top")
    a = top.place("A", T, init=cpn.TimedMultiSet([(1, 4)]))
    g = top.place("G", U, init=[()])
    b = top.place("B", T)
    x = var("x", T)
    t = top.transition("Go")
    top.arc(a, t, x)
    top.arc(g, t)
    top.arc(t, b, x)
    net = cpn.Net(top)
    assert net.enabling_time(net.initial_state) == 4


def test_condense_makes_times_relative():
    net = _timed_chain(delay_t=3)
    s = net.initial_state
    for _ in range(4):
        s = net.fire(s, net.enabled(s)[0])
    # Go at 0 (B@3), Back at 3 (A@3), Go at 3 (B@6), Back at 6 (A@6)
    assert s.time == 6 and net.tokens(s, "A").timestamps(1) == (6,)
    c = net.condense(s)
    assert c.time == 0 and net.tokens(c, "A").timestamps(1) == (0,)
    assert c == net.initial_state  # time-equivalent to the initial state
    s1 = net.fire(s, net.enabled(s)[0])
    assert net.tokens(net.condense(s1), "B").timestamps(1) == (3,)


# 7. Priorities
def test_only_highest_priority_bindings_occur():
    top, a, b = simple([1])
    hi = top.transition("Hi", priority=cpn.P_HIGH)
    lo = top.transition("Lo", priority=cpn.P_LOW)
    for t in (hi, lo):
        top.arc(a, t, 1)
        top.arc(t, b, 1)
    net = cpn.Net(top)
    assert [be.transition.label for be in net.enabled(net.initial_state)] == ["Top'Hi"]


def test_lower_priority_occurs_when_higher_is_not_enabled():
    top, a, b = simple([2])
    hi = top.transition("Hi", priority=cpn.P_HIGH)
    lo = top.transition("Lo", priority=cpn.P_LOW)
    top.arc(a, hi, 1)
    top.arc(a, lo, 2)
    top.arc(lo, b, 2)
    net = cpn.Net(top)
    assert [be.transition.label for be in net.enabled(net.initial_state)] == ["Top'Lo"]


# fire is checked and pure
def test_fire_rejects_a_binding_that_is_not_enabled_and_does_not_mutate():
    top, a, b = simple([1])
    x = var("x", N)
    t = top.transition("T")
    top.arc(a, t, x)
    top.arc(t, b, x)
    net = cpn.Net(top)
    s0 = net.initial_state
    with pytest.raises(NotEnabledError, match=r"\(Top'T 1, <x=7>\) is not enabled"):
        net.fire(s0, net.binding_element("T", x=7))
    net.fire(s0, net.binding_element("T", x=1))
    assert net.tokens(s0, "A") == ms(1)


def test_inhibitor_reset_and_double_arcs():
    top, a, b = simple([1, 2])
    c = top.place("C", U, init=[()])
    e = top.place("E", U)
    t = top.transition("WhileEmpty")
    top.inhibitor(e, t)
    top.reset(a, t)
    top.both(c, t)
    top.arc(t, e)
    net = cpn.Net(top)
    (be,) = net.enabled(net.initial_state)
    s = net.fire(net.initial_state, be)
    assert not net.tokens(s, "A") and net.tokens(s, "C") == ms(()) and net.tokens(s, "E") == ms(())
    assert net.enabled(s) == []
    assert net.place_index("C") in net.transition("WhileEmpty").reads
    assert net.place_index("C") not in net.transition("WhileEmpty").writes
    assert net.place_index("A") in net.transition("WhileEmpty").writes


def test_inscription_error_names_transition():
    top, a, b = simple([0])
    x = var("x", N)
    t = top.transition("Div", guard=lambda x: 1 / x > 0)
    top.arc(a, t, x)
    net = cpn.Net(top)
    with pytest.raises(InscriptionError, match=r"transition Top'Div 1: the guard \(.*test_semantics.py:\d+\) "
                                               r"raised ZeroDivisionError: division by zero for binding <x=0>"):
        net.enabled(net.initial_state)


def test_binding_element_text_uses_colour_sets():
    PH = colours.index("PH", 1, 2)
    top = cpn.Module("Top")
    a = top.place("A", PH, init=PH.all())
    p = var("p", PH)
    t = top.transition("T")
    top.arc(a, t, p)
    net = cpn.Net(top)
    assert [repr(be) for be in net.enabled(net.initial_state)] == ["(Top'T 1, <p=ph(1)>)", "(Top'T 1, <p=ph(2)>)"]


def test_regression_fused_successors_keep_each_place_apart():
    """Firing code once reused the name of another place's token dict (found by
    the SNAKES differential test and on Philosophers-COL-000005)."""
    PH = colours.index("PH", 1, 3)
    x = var("x", PH)
    top = cpn.Module("M")
    p0 = top.place("P0", PH)
    p1 = top.place("P1", PH, init=PH.all())
    p2 = top.place("P2", PH, init=PH.all())
    t = top.transition("T")
    top.arc(p1, t, x)
    top.arc(p2, t, x)
    top.arc(t, p0, x)
    net = cpn.Net(top)
    succ = net.successors(net.initial_state)
    assert len(succ) == len(net.enabled(net.initial_state)) == 3
    for be, s in succ:
        assert s == net.fire(net.initial_state, be)


def test_input_arc_time_inscription_takes_tokens_early():
    """CPN Tools' @+d on an input arc: a token may be removed d time units before its timestamp."""
    T = colours.integer("T", 0, 9, timed=True)
    top = cpn.Module("Top")
    a = top.place("A", T, init=cpn.TimedMultiSet([(1, 10)]))
    b = top.place("B", T)
    x = var("x", T)
    t = top.transition("Early")
    top.arc(a, t, x, delay=4)
    top.arc(t, b, x)
    net = cpn.Net(top)
    assert net.enabling_time(net.initial_state) == 6
    s = net.fire(net.initial_state, net.enabled(net.initial_state)[0])
    assert s.time == 6 and net.tokens(s, "B").timestamps(1) == (6,)


def test_input_arc_time_inscription_needs_a_timed_place():
    top = cpn.Module("Top")
    a = top.place("A", N, init=[1])
    t = top.transition("T")
    top.arc(a, t, 1, delay=2)
    with pytest.raises(InscriptionError, match=r"input arc from Top'A 1 has a time inscription @\+2, but colour set N is untimed"):
        cpn.Net(top)


def test_inscription_error_names_the_arc_and_hints_at_lists():
    top, a, b = simple([1])
    x = var("x", N)
    t = top.transition("T")
    top.arc(a, t, x)
    top.arc(t, b, lambda x: [x, x])
    net = cpn.Net(top)
    with pytest.raises(InscriptionError, match=r"the arc expression to place Top'B 1 .* for binding <x=1>.*return a MultiSet"):
        net.successors(net.initial_state)


def test_variables_bound_inside_tuples_are_checked_against_the_output_place():
    P = colours.product("P", N, N)
    top = cpn.Module("Top")
    a = top.place("A", P, init=[(1, 2)])
    b = top.place("B", P)
    x, y = var("x", N), var("y", N)
    t = top.transition("Wrong")
    top.arc(a, t, (x, y))
    top.arc(t, b, x)  # an int token on a place of pairs: a modelling error
    net = cpn.Net(top)
    with pytest.raises(ColourError, match=r"produced token 1 on place Top'B 1, which is not in colour set P"):
        net.successors(net.initial_state)


def test_bool_and_float_tokens_are_not_ints():
    for bad in (lambda x: x == 1, lambda x: float(x)):
        top, a, b = simple([1])
        x = var("x", N)
        t = top.transition("T")
        top.arc(a, t, x)
        top.arc(t, b, bad)
        net = cpn.Net(top)
        with pytest.raises(ColourError, match="not in colour set N"):
            net.successors(net.initial_state)


def test_negative_delays_are_rejected():
    T = colours.integer("T", 0, 9, timed=True)
    top = cpn.Module("Top")
    a = top.place("A", T, init=[1])
    b = top.place("B", T)
    x = var("x", T)
    t = top.transition("T", delay=lambda x: -7)
    top.arc(a, t, x)
    top.arc(t, b, x)
    net = cpn.Net(top)
    with pytest.raises(InscriptionError, match=r"the transition delay returned -7; delays must be numbers >= 0"):
        net.successors(net.initial_state)
    with pytest.raises(cpn.ModelError, match="negative delay -5"):
        top.arc(t, b, x, delay=-5)
    t2 = top.transition("T2")
    top.arc(a, t2, x)
    top.arc(t2, b, x, delay=lambda x: -1)
    net = cpn.Net(top)
    with pytest.raises(InscriptionError, match="delays must be numbers >= 0"):
        [net.fire(net.initial_state, be) for be in net.enabled(net.initial_state)]


def test_priorities_combine_with_time():
    """A low-priority binding ready now occurs before a high-priority one ready later;
    when both are ready at the same time only the high one occurs."""
    T = colours.integer("T", 0, 9, timed=True)
    top = cpn.Module("Top")
    a = top.place("A", T, init=cpn.TimedMultiSet([(1, 0)]))
    h = top.place("H", T, init=cpn.TimedMultiSet([(2, 5)]))
    b = top.place("B", T)
    x = var("x", T)
    lo = top.transition("Lo", priority=cpn.P_LOW)
    hi = top.transition("Hi", priority=cpn.P_HIGH)
    top.arc(a, lo, x)
    top.arc(lo, b, x)
    top.arc(h, hi, x)
    top.arc(hi, b, x)
    net = cpn.Net(top)
    assert [be.transition.label for be in net.enabled(net.initial_state)] == ["Top'Lo"]
    late = net.state({"Top'A 1": cpn.TimedMultiSet([(1, 5)]), "Top'H 1": cpn.TimedMultiSet([(2, 5)])})
    assert [be.transition.label for be in net.enabled(late)] == ["Top'Hi"]
    assert net.enabling_time(late) == 5


def test_code_segment_outputs_are_checked_against_their_declared_colour_set():
    top, a, b = simple([3])
    x, y = var("x", N), var("y", N)
    t = top.transition("Big", code=lambda x: x + 8, outputs=("y",), variables=[y])
    top.arc(a, t, x)
    top.arc(t, b, lambda y: y % 10)
    net = cpn.Net(top)
    with pytest.raises(ColourError, match=r"code segment bound output variable 'y' to 11, which is not in its colour set N"):
        net.successors(net.initial_state)


def test_inscriptions_read_the_model_time_through_now():
    T = colours.integer("T", 0, 100, timed=True)
    top = cpn.Module("Top")
    a = top.place("A", T, init=cpn.TimedMultiSet([(0, 7)]))
    b = top.place("B", T)
    x = var("x", T)
    t = top.transition("Stamp", code=lambda x, now: now + 1, outputs=("y",),
                       variables=[var("y", colours.integer("Y", 0, 100))])
    top.arc(a, t, x)
    top.arc(t, b, lambda now: now)        # the time of the occurrence as a token
    top.arc(t, b, lambda y: y, delay=lambda now: now % 5)
    net = cpn.Net(top)
    s = net.fire(net.initial_state, net.enabled(net.initial_state)[0])
    assert s.time == 7
    assert net.tokens(s, "B").untimed() == ms(7, 8)
    assert net.tokens(s, "B").timestamps(8) == (7 + 2,)


def test_now_is_not_available_to_guards_and_reserved_as_a_variable():
    top, a, b = simple([1])
    t = top.transition("T", guard=lambda now: now > 3)
    top.arc(a, t, 1)
    with pytest.raises(InscriptionError, match="the model time 'now' cannot be used in the guard"):
        cpn.Net(top)
    with pytest.raises(InscriptionError, match="'now' is reserved"):
        var("now", N)


def test_delays_on_a_net_without_timed_colour_sets_are_rejected():
    # CPN Tools rejects time inscriptions when no colour set is timed: no token
    # would carry the time and the delay would silently do nothing
    import pytest

    N = cpn.colours.integer("N", 0, 3)
    for kind in ("transition", "arc", "callable"):
        top = cpn.Module("Top")
        a = top.place("A", N, init=[1])
        b = top.place("B", N)
        t = top.transition("T", delay=100 if kind == "transition" else (lambda: 5) if kind == "callable" else 0)
        top.arc(a, t, cpn.var("x", N))
        top.arc(t, b, cpn.var("x", N), delay=3 if kind == "arc" else None)
        with pytest.raises(cpn.InscriptionError, match="Top'T 1.*no colour set of the net is timed"):
            cpn.Net(top)
    ok = cpn.Module("Top")
    a = ok.place("A", N, init=[1])
    t = ok.transition("T", delay=0)
    ok.arc(a, t, cpn.var("x", N))
    cpn.Net(ok)  # a zero delay is no time inscription
