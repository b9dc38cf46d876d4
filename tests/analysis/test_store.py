"""The state store's fingerprints are stable: across pickling and processes."""

import os
import pickle
import subprocess
import sys

from analysis.explore.store import fingerprint
from cpn.encoding import encode_state
from models.classic import philosophers, simple_protocol


def test_fingerprint_survives_pickling():
    for net in (philosophers.coloured(3), simple_protocol.net()):
        for _, s in net.successors(net.initial_state):
            copy = pickle.loads(pickle.dumps(s))
            assert copy == s
            assert encode_state(copy) == encode_state(s)
            assert fingerprint(copy) == fingerprint(s)


def test_fingerprint_is_independent_of_the_hash_seed():
    code = (
        "from analysis.explore.store import fingerprint; from models.classic import simple_protocol; "
        "n = simple_protocol.net(); print(fingerprint(n.successors(n.initial_state)[0][1]).hex())"
    )
    outs = set()
    for seed in ("1", "2"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        outs.add(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                check=True).stdout.strip())
    assert len(outs) == 1


def test_different_states_differ():
    net = philosophers.coloured(3)
    states = {s for _, s in net.successors(net.initial_state)}
    assert len({fingerprint(s) for s in states}) == len(states)


# -- the id-keyed store and the explorer's fast path ---------------------------

import pytest  # noqa: E402

import cpn  # noqa: E402
import cpn.multiset as _msmod  # noqa: E402
from analysis import state_space  # noqa: E402
from analysis.explore.store import StateStore  # noqa: E402
from models.classic import limit_protocol, resource_allocation  # noqa: E402


def _features_net() -> cpn.Net:
    """Priorities, inhibitor and reset arcs, a pure read (double arc), a code
    segment, a free variable and multiplicities: every shape the generated
    successor code takes."""
    N = cpn.colours.integer("N", 0, 3)
    x, y, z = cpn.var("x", N), cpn.var("y", N), cpn.var("z", N)
    top = cpn.Module("F")
    a = top.place("A", N, init=[0, 1, 1, 2])
    b = top.place("B", N)
    c = top.place("C", N, init=[3])
    r = top.place("R", N)
    t1 = top.transition("Move", guard=lambda x: x < 3)
    top.arc(a, t1, x)
    top.arc(t1, b, lambda x: cpn.ms(x, (x + 1) % 4))
    top.arc(c, t1, z, both=True)                       # pure read
    top.inhibitor(r, t1, weight=2)
    t2 = top.transition("Pack", code=lambda x: (x * 2) % 4, outputs=("y",))
    top.arc(b, t2, x)
    top.arc(t2, r, y)
    t3 = top.transition("Flush", priority=cpn.P_HIGH, guard=lambda x, y: x + y == 3)
    top.arc(r, t3, x)
    top.reset(b, t3)
    top.arc(t3, a, y)                                   # y is free: enumerated over N
    return cpn.Net(top)


def _graph(ss):
    # states as canonical texts: multisets built under different hash
    # functions (the collision test) do not compare equal to each other
    # functions (the collision test) do not compare equal to each other, and
    # transition instances of two builds of a model differ, hence names
    arcs = [(src, dst, be.transition.name, be.values) for src, dst, be in map(ss.arc, ss.arcs())]
    return [encode_state(ss.state(n)) for n in ss.nodes()], arcs


MODELS = [lambda: philosophers.coloured(4), simple_protocol.net, resource_allocation.net,
          lambda: limit_protocol.net(1, 10), _features_net]


@pytest.mark.parametrize("make", MODELS)
def test_fast_path_equals_the_successors_path(make):
    # branching that keeps everything sends the explorer through net.successors
    net = make()
    fast = state_space(net, backend="python")
    slow = state_space(net, branching=10**9)
    assert slow.status == fast.status == "Full"
    assert _graph(fast) == _graph(slow)
    for n in fast.nodes():
        assert fast.node_of(fast.state(n)) == n


@pytest.mark.parametrize("make", MODELS)
def test_colliding_hashes_do_not_merge_states(make, monkeypatch):
    # every token hash 0: every multiset of a place has hash 0, so every
    # intern look-up meets a collision and must compare contents
    normal = _graph(state_space(make(), backend="python"))
    _msmod._token_memo.clear()
    _msmod._item_memo.clear()
    monkeypatch.setattr(_msmod, "_mix", lambda h: 0)
    try:
        net = make()
        assert hash(net.initial_state.marking[0]) == 0
        assert _graph(state_space(net, backend="python")) == normal
        assert _graph(state_space(net, branching=10**9)) == normal
    finally:
        _msmod._token_memo.clear()
        _msmod._item_memo.clear()


def test_place_ids_separate_equal_hashes():
    store = StateStore(1)
    table = store.tables[0]
    a = cpn.MultiSet._make({1: 1}, 42)
    b = cpn.MultiSet._make({2: 1}, 42)
    c = cpn.MultiSet._make({1: 1}, 42)
    assert table.intern(a) == 0 and table.intern(b) == 1 and table.intern(c) == 0
    assert table.find(cpn.MultiSet._make({3: 1}, 42)) is None
    assert table.intern_counts({2: 1}, 42) == 1
    assert table.intern_counts({4: 1}, 42) == 2
    assert table[2].counts() == {4: 1} and table[2]._h == 42
    assert store.interners[0] == table.intern_counts


def test_batches_carry_states_between_stores():
    # a batch made by one store decodes in another (another process, another
    # net object of the same model) into the same states, typed values included
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("typed_tokens", Path(__file__).parent / "data" / "typed_tokens.py")
    typed = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(typed)
    for make in [lambda: philosophers.coloured(4), simple_protocol.net, typed.records, typed.timed_float,
                 typed.index_text, lambda: typed.index_text("list")]:
        a, b = make(), make()
        ss = state_space(a, max_nodes=300, backend="python")
        keys = list(ss._store.keys())
        data = ss._store.encode_batch(keys)
        other = StateStore.for_net(b)
        back = other.decode_batch(data)
        for k, k2 in zip(keys, back):
            s, s2 = ss._store.state(k), other.state(k2)
            assert s == s2 and encode_state(s) == encode_state(s2) == ss._store.encode(k)
            assert [repr(m) for m in s.marking] == [repr(m) for m in s2.marking]
        assert other.encode_batch(back) == data


def test_bad_batches_are_refused():
    from cpn.encoding import EncodingError

    store = StateStore.for_net(philosophers.coloured(3))
    with pytest.raises(EncodingError, match="CPNB1"):
        store.decode_batch(b"nonsense")
    good = store.encode_batch([store.key(philosophers.coloured(3).initial_state, add=True)])
    with pytest.raises(EncodingError):
        store.decode_batch(good[:-3])
    with pytest.raises(EncodingError, match="left over"):
        store.decode_batch(good + b"\x00")


def _condensed_reference(net, expand: int):
    """BFS over net.successors and net.condense, expanding the first *expand* nodes."""
    s0 = net.condense(net.initial_state)
    index, order, arcs = {s0: 1}, [s0], []
    for k in range(1, expand + 1):
        if k > len(order):
            break
        for be, s in net.successors(order[k - 1]):
            s = net.condense(s)
            if s not in index:
                index[s] = len(order) + 1
                order.append(s)
            arcs.append((k, index[s], be))
    return order, arcs


@pytest.mark.parametrize("make, limit", [
    (lambda: __import__("models.controller", fromlist=["net"]).net(timed=True), None),
    (lambda: __import__("models.classic.timed_protocol", fromlist=["net"]).net(), 1500),
])
def test_condensation_in_store_terms_equals_net_condense(make, limit):
    # the explorer condenses successors itself, memoising the shifts of
    # untouched places; it must agree with net.condense exactly
    net = make()
    ss = state_space(net, condense=True, max_nodes=limit)
    order, arcs = _condensed_reference(net, ss.num_expanded)
    assert [ss.state(n) for n in ss.nodes()] == order[:ss.num_nodes]
    assert [ss.arc(a) for a in ss.arcs()] == [a for a in arcs if a[0] <= ss.num_expanded]
    if limit is None:
        assert ss.status == "Full" and ss.num_nodes == len(order)

    class OwnCondense(type(net)):  # an overridden condense is called, not inlined
        def condense(self, state):
            return cpn.Net.condense(self, state)

    net.__class__ = OwnCondense
    again = state_space(net, condense=True, max_nodes=limit)
    assert _graph(again) == _graph(ss)


def test_a_key_of_fewer_places_than_the_store_has_gives_its_own_marking():
    """The store grows to the longest state it is given; a shorter state's key keeps its width."""
    m = cpn.ms(1)
    store = StateStore(3)
    short = store.key(cpn.State((m, m), 2.5), add=True)
    assert store.marking(short) == (m, m)
    store.key(cpn.State((m, m, m), 0), add=True)
    assert store.marking(short) == (m, m) and store.state(short) == cpn.State((m, m), 2.5)
