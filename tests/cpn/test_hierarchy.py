"""Hierarchy: modules, ports and sockets, many instances, fusion sets, and their errors."""

import pytest

import cpn
from cpn import colours, ms, var
from cpn.errors import HierarchyError, ModelError, UnknownElementError

N = colours.integer("N", 0, 9)
x = var("x", N)


def relay():
    """A module moving tokens from its In port to its Out port."""
    m = cpn.Module("Relay")
    i = m.place("In", N, port="in")
    o = m.place("Out", N, port="out")
    t = m.transition("Pass")
    m.arc(i, t, x)
    m.arc(t, o, x)
    return m


def test_substitution_instances_and_names():
    r = relay()
    top = cpn.Module("Top")
    a = top.place("A", N, init=[1])
    b = top.place("B", N)
    c = top.place("C", N)
    top.substitute("First", r, {"In": a, "Out": b})
    top.substitute("Second", r, {"In": b, "Out": c})
    net = cpn.Net(top)
    assert [p.name for p in net.places] == ["Top'A 1", "Top'B 1", "Top'C 1"]
    assert [t.name for t in net.transitions] == ["Relay'Pass 1", "Relay'Pass 2"]
    # port place instances are their sockets
    assert net.place_index("Relay'In 1") == net.place_index("Top'A 1")
    assert net.place_index("Relay'Out 1") == net.place_index("Relay'In 2") == net.place_index("Top'B 1")
    s = net.initial_state
    for _ in range(2):
        (be,) = net.enabled(s)
        s = net.fire(s, be)
    assert net.tokens(s, "Top'C 1") == ms(1)


def test_nested_hierarchy_and_instance_numbers():
    r = relay()
    mid = cpn.Module("Mid")
    i = mid.place("I", N, port="in")
    o = mid.place("O", N, port="out")
    inner = mid.place("Inner", N)
    mid.substitute("R1", r, {"In": i, "Out": inner})
    mid.substitute("R2", r, {"In": inner, "Out": o})
    top = cpn.Module("Top")
    a = top.place("A", N, init=[5])
    b = top.place("B", N)
    c = top.place("C", N)
    top.substitute("M1", mid, {"I": a, "O": b})
    top.substitute("M2", mid, {"I": b, "O": c})
    net = cpn.Net(top)
    assert [p.name for p in net.places] == ["Top'A 1", "Top'B 1", "Top'C 1", "Mid'Inner 1", "Mid'Inner 2"]
    assert sorted(t.name for t in net.transitions) == [f"Relay'Pass {k}" for k in (1, 2, 3, 4)]
    s = net.initial_state
    for _ in range(4):
        (be,) = net.enabled(s)
        s = net.fire(s, be)
    assert net.tokens(s, "C") == ms(5)


def test_fusion_set_merges_places_across_modules_and_instances():
    shared = cpn.Module("User")
    pool = shared.place("Pool", N, fusion="Pool")
    done = shared.place("Done", N, port="out")
    t = shared.transition("Take")
    shared.arc(pool, t, x)
    shared.arc(t, done, x)
    top = cpn.Module("Top")
    top.place("Pool", N, init=[1, 2], fusion="Pool")
    d1 = top.place("D1", N)
    d2 = top.place("D2", N)
    top.substitute("U1", shared, {"Done": d1})
    top.substitute("U2", shared, {"Done": d2})
    net = cpn.Net(top)
    assert len(net.places) == 3
    pool_idx = net.place_index("Top'Pool 1")
    assert net.place_index("User'Pool 1") == net.place_index("User'Pool 2") == pool_idx
    assert len(net.enabled(net.initial_state)) == 4  # 2 instances x 2 tokens, one shared place


def test_port_without_socket():
    top = cpn.Module("Top")
    a = top.place("A", N)
    top.substitute("S", relay(), {"In": a})
    with pytest.raises(HierarchyError, match=r"port Relay'Out \(out\) has no socket"):
        cpn.Net(top)


def test_socket_of_another_colour_set():
    top = cpn.Module("Top")
    a = top.place("A", N)
    b = top.place("B", colours.BOOL)
    top.substitute("S", relay(), {"In": a, "Out": b})
    with pytest.raises(HierarchyError, match=r"socket Top'B has colour set BOOL, but port Relay'Out has N"):
        cpn.Net(top)


def test_module_that_contains_itself():
    m = cpn.Module("Loop")
    p = m.place("P", N, port="io")
    m.substitute("Again", m, {"P": p})
    top = cpn.Module("Top")
    q = top.place("Q", N)
    top.substitute("S", m, {"P": q})
    with pytest.raises(HierarchyError, match=r"module Loop contains itself: Top -> Loop -> Loop"):
        cpn.Net(top)


def test_duplicate_names():
    m = cpn.Module("M")
    m.place("P", N)
    with pytest.raises(ModelError, match="already has a place named 'P'"):
        m.place("P", N)
    m.transition("T")
    with pytest.raises(ModelError, match="already has a transition named 'T'"):
        m.transition("T")
    with pytest.raises(ModelError, match="already has a transition named 'T'"):
        m.substitute("T", relay(), {})
    top = cpn.Module("Top")
    a = top.place("A", N)
    b = top.place("B", N)
    other = cpn.Module("Relay")  # a different module with a name already used
    oi = other.place("In", N, port="in")
    top.substitute("S1", relay(), {"In": a, "Out": b})
    top.substitute("S2", other, {"In": a})
    with pytest.raises(HierarchyError, match="two different modules are both named 'Relay'"):
        cpn.Net(top)
    assert oi.port == "in"


def test_assignment_errors():
    top = cpn.Module("Top")
    a = top.place("A", N)
    with pytest.raises(HierarchyError, match="has no place 'Nope'"):
        top.substitute("S", relay(), {"Nope": a})
    r = relay()
    r.place("Local", N)
    with pytest.raises(HierarchyError, match="is not a port"):
        top.substitute("S2", r, {"Local": a})


def test_arc_errors():
    m = cpn.Module("M")
    p = m.place("P", N)
    t = m.transition("T")
    with pytest.raises(ModelError, match="has no place 'Q'"):
        m.arc("Q", t, x)
    with pytest.raises(ModelError, match="time inscription of an input arc must be a non-negative number"):
        m.arc(p, t, x, delay=-3)
    other = cpn.Module("O")
    q = other.place("Q", N)
    with pytest.raises(ModelError, match="belongs to another module"):
        m.arc(q, t, x)
    with pytest.raises(ModelError, match="expected a colour set"):
        m.place("Bad", int)


def test_unknown_names():
    top = cpn.Module("Top")
    top.place("A", N)
    net = cpn.Net(top)
    with pytest.raises(UnknownElementError, match="has no place 'Z'"):
        net.place("Z")
    with pytest.raises(UnknownElementError, match="has no transition 'Z'"):
        net.transition("Z")
