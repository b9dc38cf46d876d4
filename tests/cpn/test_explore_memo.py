"""The generated ``explore()``: its per-place memos stay within their bound, and the
successor key is the same whether it is written as one tuple (few places) or
through a list (many), checked against the compiled backend."""

from __future__ import annotations

import pytest

import cpn
from cpn import colours, var
from analysis import state_space
from cpn import emit
from cpn.emit import PlaceMemo
from models.classic import philosophers


def _memos(net) -> list[PlaceMemo]:
    return [m for per_t in net._succ_cache.memos if per_t for m in per_t.values()]


def test_a_full_memo_is_emptied_and_the_space_is_unchanged(monkeypatch):
    want = state_space(philosophers.coloured(6), backend="python")
    monkeypatch.setattr(emit, "MEMO_LIMIT", 16)  # read when a transition's code is generated
    net = philosophers.coloured(6)
    got = state_space(net, backend="python")
    assert (got.num_nodes, got.num_arcs) == (want.num_nodes, want.num_arcs)
    assert [got.state(n) for n in got.nodes()] == [want.state(n) for n in want.nodes()]
    memos = _memos(net)
    assert memos and all(isinstance(m, PlaceMemo) for m in memos)
    # the count is the number of inner entries, and never passes the bound
    assert all(m.entries == sum(len(inner) for inner in m.values()) <= 16 for m in memos)
    assert any(m.entries > 0 for m in memos)


def _padded_philosophers(n: int, extra: int) -> cpn.Net:
    """:func:`models.classic.philosophers.coloured` with *extra* places no arc touches."""
    PH = colours.index("PH", 1, n, label="ph")
    p = var("p", PH)
    top = cpn.Module("Padded")
    for i in range(extra):
        top.place(f"Idle{i}", colours.UNIT, init=[()])
    think = top.place("Think", PH, init=PH.all())
    has_left = top.place("HasLeft", PH)
    eat = top.place("Eat", PH)
    fork = top.place("Fork", PH, init=PH.all())
    tl = top.transition("TakeLeft")
    top.arc(think, tl, p)
    top.arc(fork, tl, p)
    top.arc(tl, has_left, p)
    tr = top.transition("TakeRight")
    top.arc(has_left, tr, p)
    top.arc(fork, tr, lambda p: PH.succ(p))
    top.arc(tr, eat, p)
    rl = top.transition("Release")
    top.arc(eat, rl, p)
    top.arc(rl, think, p)
    top.arc(rl, fork, lambda p: cpn.ms(p, PH.succ(p)))
    return cpn.Net(top)


@pytest.mark.parametrize("extra", [0, 40])  # 4 places: one tuple display; 44: a key list
def test_the_key_is_the_same_either_way(extra):
    net = _padded_philosophers(5, extra)
    assert (len(net.places) <= emit.KEY_TUPLE_PLACES) == (extra == 0)
    py = state_space(net, backend="python")
    co = state_space(_padded_philosophers(5, extra), backend="compiled")
    assert (py.num_nodes, py.num_arcs) == (co.num_nodes, co.num_arcs) == (82, 265)
    assert [py.state(k) for k in py.nodes()] == [co.state(k) for k in co.nodes()]
    src = "\n".join(net._compiled[0].namespace["_src"])
    assert ("K = list(PK)" in src) == (extra > 0)
