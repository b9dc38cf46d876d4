"""The generated ``explore()``: its per-place memos stay within their bound, and the
successor key is the same whether it is written as one tuple (few places) or
through a list (many), checked against the compiled backend."""

from __future__ import annotations

from pathlib import Path

import pytest

from cpn import pnml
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


MCC = Path(__file__).resolve().parents[1] / "data" / "mcc"  # copies of MCC files (tests/data/README.md)


@pytest.mark.parametrize("name", ["Philosophers-COL-000010",      # 5 places: one tuple display
                                  "PermAdmissibility-COL-01"])   # 40 places: a key list
def test_the_key_is_the_same_either_way(name):
    net = pnml.load(MCC / name / "model.pnml")
    few = len(net.places) <= emit.KEY_TUPLE_PLACES
    py = state_space(net, backend="python", max_nodes=3000)
    co = state_space(pnml.load(MCC / name / "model.pnml"), backend="compiled", max_nodes=3000)
    assert (py.num_nodes, py.num_arcs) == (co.num_nodes, co.num_arcs)
    assert [py.state(k) for k in py.nodes()] == [co.state(k) for k in co.nodes()]
    generated = [c for c in net._compiled if c.constant is None]
    assert generated and all(("K = list(PK)" in "\n".join(c.namespace["_src"])) != few for c in generated)
