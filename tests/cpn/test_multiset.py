"""Multisets: algebra, laws (Hypothesis), printing, timed multisets."""

import pickle

import pytest
from hypothesis import given
from hypothesis import strategies as st

from cpn import MultiSet, TimedMultiSet, empty, ms
from cpn.errors import MultiSetError

values = st.integers(0, 5)
multisets = st.lists(values, max_size=12).map(lambda xs: MultiSet(xs))


@given(multisets, multisets)
def test_add_commutes(a, b):
    assert a + b == b + a


@given(multisets, multisets, multisets)
def test_add_associates(a, b, c):
    assert (a + b) + c == a + (b + c)


@given(multisets)
def test_empty_is_neutral(a):
    assert a + empty == a and a - empty == a and empty <= a


@given(multisets, multisets)
def test_sub_undoes_add(a, b):
    assert (a + b) - b == a
    assert b <= a + b


@given(multisets, multisets)
def test_inclusion_iff_subtraction_defined(a, b):
    if b <= a:
        assert (a - b) + b == a
    else:
        with pytest.raises(MultiSetError):
            a - b


@given(multisets, st.integers(0, 4))
def test_scalar(a, k):
    assert (k * a).size == k * a.size
    assert k * a == a * k


@given(multisets, multisets)
def test_hash_consistent_with_equality(a, b):
    if a == b:
        assert hash(a) == hash(b)
    rebuilt = MultiSet(list(a))
    assert rebuilt == a and hash(rebuilt) == hash(a)


@given(multisets)
def test_size_iteration_and_pickle(a):
    assert len(list(a)) == a.size == len(a)
    assert sum(n for _, n in a.items()) == a.size
    assert pickle.loads(pickle.dumps(a)) == a


def test_text_and_order():
    assert repr(ms(3, 1, 3)) == "1`1++2`3"
    assert repr(empty) == "empty"
    assert ms("a").text(show=str) == "1`a"


def test_sub_error_names_value():
    with pytest.raises(MultiSetError, match=r"cannot subtract 2`1 from 1`1: it has only 1"):
        ms(1) - ms(1, 1)


def test_bad_multiplicity():
    with pytest.raises(MultiSetError, match="non-negative int"):
        MultiSet({1: -1})


def test_timed_multiset():
    t = TimedMultiSet([("a", 5), ("a", 1), ("b", 0)])
    assert t.count("a") == 2 and t.size == 3 and t.timestamps("a") == (1, 5)
    assert t.ready("a", 3) == 1
    assert t.take(ms("a")).timestamps("a") == (5,)  # earliest first
    assert repr(t) == '1`"a"@1+++1`"a"@5+++1`"b"@0'
    assert t.shifted(-3).timestamps("a") == (0, 2)
    assert t.untimed() == ms("a", "a", "b")
    assert t != ms("a", "a", "b")
    assert pickle.loads(pickle.dumps(t)) == t
    with pytest.raises(MultiSetError):
        t.take(ms("c"))


def test_engine_built_multisets_hash_like_fresh_ones():
    """The incremental hashes of generated firing code equal hashes computed from scratch."""
    from cpn.multiset import _items_hash
    from models.classic import limit_protocol, philosophers

    for net in (philosophers.coloured(4), limit_protocol.net(limit=2, packets=1)):
        seen = {net.initial_state}
        queue = [net.initial_state]
        for s in queue[:300]:
            for _, s2 in net.successors(s):
                for m in s2.marking:
                    if not hasattr(m, "timed_items"):
                        assert m._h == _items_hash(m.counts()) and hash(m) == hash(MultiSet(m.counts()))
                if s2 not in seen:
                    seen.add(s2)
                    queue.append(s2)


def test_multiset_hashes_are_well_mixed():
    """Regression: summing Python's hashes of small ints (or of tuples of them)
    gave the 4,096 subsets of 1..12 only 1,358 distinct multiset hashes, so
    state-store look-ups walked long collision chains.  With token_hash every
    subset, and every multiset of pairs with multiplicities up to 2, differs."""
    from itertools import combinations, product

    subsets = [MultiSet(c) for r in range(13) for c in combinations(range(1, 13), r)]
    assert len({hash(m) for m in subsets}) == len(subsets) == 4096
    pairs = [(i, j) for i in range(3) for j in range(3)]
    counted = [MultiSet(dict(zip(pairs, ns))) for ns in product(range(3), repeat=len(pairs))]
    assert len({hash(m) for m in counted}) == len(counted) == 3 ** 9
    timed = [TimedMultiSet([(v, t) for v in c for t in (0, 1)]) for r in range(8) for c in combinations(range(7), r)]
    assert len({hash(m) for m in timed}) == len(timed) == 128
