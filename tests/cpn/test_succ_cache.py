"""The transition cache (cpn.succ_cache): it only replays what the generated code
yields, whatever the trial's length, wherever its end falls (a hit, a miss, a
raw entry not yet hit), for nets of few places (the replay's key as one tuple
display) and of many (a key list)."""

from __future__ import annotations

from pathlib import Path

import pytest

from analysis import state_space
from cpn import emit, pnml, succ_cache
from cpn.succ_cache import _replay_source
from models.classic import philosophers

MCC = Path(__file__).resolve().parents[1] / "data" / "mcc"  # copies of MCC files (tests/data/README.md)

NETS = {
    "philosophers 6": lambda: philosophers.coloured(6),
    "Philosophers-COL-000010": lambda: pnml.load(MCC / "Philosophers-COL-000010" / "model.pnml"),
    "PermAdmissibility-COL-01": lambda: pnml.load(MCC / "PermAdmissibility-COL-01" / "model.pnml"),  # 40 places
    "TokenRing-COL-005": lambda: pnml.load(MCC / "TokenRing-COL-005" / "model.pnml"),
}


def _space(make, monkeypatch, trial: int, min_rate: float):
    with monkeypatch.context() as m:
        m.setattr(succ_cache, "_TRIAL", trial)
        m.setattr(succ_cache, "_MIN_HIT_RATE", min_rate)
        net = make()
        ss = state_space(net, backend="python", max_nodes=4000)
    return ss, net._succ_cache


def _graph(ss) -> tuple:
    return ([ss.state(n) for n in ss.nodes()],
            [(s, d, str(be)) for s, d, be in (ss.arc(a) for a in range(1, ss.num_arcs + 1))])


@pytest.mark.parametrize("name", sorted(NETS))
def test_the_cache_replays_the_generated_code(name, monkeypatch):
    # no cache at all (every transition judged at its first look-up and sent to its code)
    plain, cache = _space(NETS[name], monkeypatch, 1, 2.0)
    assert all(f.func is not cache._cached for f in cache.fns if hasattr(f, "func"))
    want = _graph(plain)
    replayed = 0
    # every transition cached, judged after 1, 2, 3, 5 or 1000 look-ups: the ends of the trial
    # fall on hits, on misses and on entries recorded raw and never hit
    for trial in (1, 2, 3, 5, 1000):
        ss, cache = _space(NETS[name], monkeypatch, trial, 0.0)
        assert (ss.num_nodes, ss.num_arcs) == (plain.num_nodes, plain.num_arcs), trial
        assert _graph(ss) == want, trial
        replays = [f for f in cache.fns if getattr(f, "__name__", "") == "replay"]
        replayed += len(replays)
        # no raw entry is left in a judged transition's cache
        for i, f in enumerate(cache.fns):
            if getattr(f, "__name__", "") == "replay":
                assert all(e.__class__ is list for e in cache._tables[i].values())
    assert replayed > 0


def test_the_default_policy_gives_the_same_space(monkeypatch):
    plain, _ = _space(NETS["philosophers 6"], monkeypatch, 1, 2.0)
    ss = state_space(philosophers.coloured(6), backend="python")
    assert _graph(ss) == _graph(plain)


def test_a_full_sums_table_is_emptied_and_the_space_is_unchanged(monkeypatch):
    plain, _ = _space(NETS["philosophers 6"], monkeypatch, 1, 2.0)
    monkeypatch.setattr(succ_cache, "_MAX_ENTRIES", 2)  # the sums are emptied after 8 entries
    ss, cache = _space(NETS["philosophers 6"], monkeypatch, 3, 0.0)
    assert _graph(ss) == _graph(plain)
    assert 0 < cache._sum_entries <= 8
    assert sum(len(d) for per_place in cache._sums for d in per_place) <= 8


def test_the_replay_of_many_places_goes_through_a_key_list():
    many = _replay_source((0, 1), (0,), (40,), emit.KEY_TUPLE_PLACES + 9)
    assert "K = list(key)" in many and "K[0] = _j0" in many and "K[40] = _n40" in many
    few = _replay_source((), (), (1,), 3)
    assert "_get(())" in few and "app((_l, (key[0], _n1, key[2], key[3])))" in few
    assert "for _l, in entry:" in _replay_source((0,), (), (), 2)


def test_a_net_of_no_places_keeps_its_key_after_the_trial():
    import cpn
    from analysis.explore.store import StateStore

    top = cpn.Module("Top")
    top.transition("T")  # no arcs: always enabled, the state never changes
    net = cpn.Net(top)
    store = StateStore.for_net(net)
    key = store.key(net.initial_state, add=True)
    marking = store.marking(key)
    for _ in range(succ_cache._TRIAL + 2):  # the trial, then the generated replay
        assert [k for _, k in net.successor_keys(marking, key, store)] == [key] == [(0,)]
    assert net._succ_cache.fns[0].__name__ == "replay"
