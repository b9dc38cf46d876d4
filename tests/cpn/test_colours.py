"""Colour sets: membership, all(), size, order, succ/pred, printing, timed flag."""

import pytest

from cpn import colours
from cpn.errors import ColourError


def test_unit_and_bool():
    assert colours.UNIT.all() == ((),)
    assert () in colours.UNIT and 1 not in colours.UNIT
    assert colours.BOOL.all() == (False, True)
    assert colours.BOOL.show(True) == "true"
    assert 1 not in colours.BOOL


def test_int_ranges():
    small = colours.integer("SMALL", 1, 4)
    assert small.all() == (1, 2, 3, 4) and small.size == 4
    assert 0 not in small and 5 not in small and True not in small and 2.0 not in small
    assert small.succ(4) == 1 and small.pred(1) == 4
    assert not colours.INT.is_finite
    with pytest.raises(ColourError, match="infinite"):
        colours.INT.all()
    with pytest.raises(ColourError, match="empty range"):
        colours.integer("BAD", 3, 1)


def test_real_and_string():
    assert 1.5 in colours.REAL and 2 in colours.REAL and float("nan") not in colours.REAL
    assert "x" in colours.STRING and 1 not in colours.STRING
    assert colours.STRING.show("a") == '"a"'


def test_enum():
    c = colours.enum("Colour", "red", "green", "blue")
    assert c.all() == ("red", "green", "blue")
    assert c.succ("blue") == "red" and c.pred("red") == "blue"
    assert c.show("red") == "red"
    assert sorted(["blue", "red"], key=c.key) == ["red", "blue"]
    with pytest.raises(ColourError, match="duplicate"):
        colours.enum("E", "a", "a")
    with pytest.raises(ColourError, match="identifier"):
        colours.enum("E", "not ok")


def test_index():
    ph = colours.index("PH", 1, 5, label="ph")
    assert repr(ph(3)) == "ph(3)" and ph.size == 5
    assert ph.succ(ph(5)) == ph(1) and repr(ph.succ(ph(5))) == "ph(1)"
    assert ph.pred(ph(1)) == ph(5)
    assert ph.all()[0] == 1 and 6 not in ph
    with pytest.raises(ColourError, match="out of range"):
        ph(9)


def test_product_record_union_list():
    ph = colours.index("PH", 1, 2)
    b = colours.BOOL
    pr = colours.product("PR", ph, b)
    assert pr.size == 4 and (ph(1), True) in pr and (ph(1), 1) not in pr and (1,) not in pr
    assert pr.show((ph(2), False)) == "(ph(2),false)"
    r = colours.record("R", x=colours.integer("X", 0, 1), ok=b)
    v = r(x=1, ok=True)
    assert v.x == 1 and v.ok is True and v in r and repr(v) == "{x=1,ok=true}"
    assert v.replace(x=0) == r(0, True)
    with pytest.raises(ColourError, match="missing fields"):
        r(x=1)
    assert r.size == 4
    u = colours.union("U", num=colours.integer("N", 0, 2), none=None)
    assert u.size == 4 and u.none in u and u.num(2) in u and ("num", 5) not in u
    assert repr(u.num(2)) == "num(2)" and repr(u.none) == "none"
    lst = colours.list_of("L", b, 0, 2)
    assert lst.size == 1 + 2 + 4 and (True, False) in lst and (True, True, True) not in lst
    assert lst.show((True,)) == "[true]"
    assert not colours.list_of("LL", b).is_finite


def test_subset_and_alias():
    n = colours.integer("N", 0, 9)
    even = colours.subset("EVEN", n, lambda x: x % 2 == 0)
    assert even.all() == (0, 2, 4, 6, 8) and 3 not in even
    listed = colours.subset("SOME", n, values=[7, 3])
    assert listed.all() == (3, 7)
    with pytest.raises(ColourError):
        colours.subset("BAD", n, values=[42])
    a = colours.alias("M", n)
    assert a.all() == n.all() and a.name == "M" and 3 in a


def test_timed_flag_and_order():
    t = colours.integer("T", 0, 3, timed=True)
    assert t.timed
    u = colours.index("PH", 1, 3).with_time()
    assert u.timed and u.size == 3
    assert not colours.index("PH", 1, 3).timed


def test_check_message_names_value_and_set():
    ph = colours.index("PH", 1, 3)
    with pytest.raises(ColourError, match=r"place 'P': 7 is not in colour set PH \(index ph\(1\)\.\.ph\(3\)\)"):
        ph.check(7, "place 'P'")


def test_membership_code_of_indexes_and_their_products_agrees_with_in():
    from cpn.colours import membership_code

    ph = colours.index("PHM", 1, 3)
    other = colours.index("QM", 2, 9)
    pp = colours.product("PPM", ph, other)
    tricky = [0, 1, 2, 3, 4, 9, 10, -1, True, False, 1.0, 2.5, ph(2), other(5), "1", None, (1, 2), [1]]
    pairs = [(a, b) for a in tricky for b in tricky[:12]] + [(1, 2, 3), (1,), (), [1, 2]]
    for cs, values in ((ph, tricky), (other, tricky), (pp, pairs)):
        code = membership_code(cs, "v", "v in cs")
        assert code is not None
        test = eval(f"lambda v, cs: {code}")  # noqa: S307 -- source made from the colour set
        for v in values:
            assert test(v, cs) == (v in cs), (cs.name, v)
