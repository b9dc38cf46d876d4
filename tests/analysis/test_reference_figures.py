"""Published state-space figures (CPN Tools and the CPN book) that must come out exactly.

The table is /work/shared/reference/README.md ("Published state-space
figures"); the figures are written here so the test means the same without
that folder.  The models are the Python translations in ``models.classic``.
Arcs count binding elements; SCC arcs count state-space arcs between
different components (CPN Tools' count).
"""

from __future__ import annotations

import importlib

import pytest

import cpn
from analysis import scc_graph, standard_report, state_space

ALL = "all"

# (module, parameters, nodes, arcs, scc nodes, scc arcs, extra checks)
ROWS = [
    ("dining_philosophers", {}, 11, 30, 1, 0,
     dict(dead=[], home=ALL, live=ALL, dead_t=[], fairness={"*": "Impartial"})),
    ("resource_allocation", {}, 13, 20, 1, 0,
     dict(dead=[], home=ALL, live=ALL, dead_t=[],
          fairness={"T1": "No Fairness", "T2": "Impartial", "T3": "Impartial", "T4": "Impartial",
                    "T5": "Impartial"})),
    ("distributed_database", {"n": 3}, 28, 42, 1, 0,
     dict(dead=[], home=ALL, live=ALL, dead_t=[], fairness={"*": "Impartial"})),
    ("distributed_database", {"n": 4}, 109, 224, None, None, {}),
    ("simple_protocol", {"limit": 2}, 428, 1130, 182, 673,
     dict(dead=1, home="dead", live=[], dead_t=[],
          fairness={"Send Packet": "Impartial", "Transmit Packet": "Impartial",
                    "Receive Packet": "No Fairness", "Transmit Acknow.": "No Fairness",
                    "Receive Acknow.": "No Fairness"})),
    ("limit_protocol", {"limit": 3, "packets": 6}, 13_215, 52_784, 5_013, 37_312,
     dict(dead=1, home="dead", live=[], dead_t=[],
          fairness={"Send Packet": "Impartial", "Transmit Packet": "Impartial"})),
    ("limit_protocol", {"limit": 1, "packets": 10}, 81, 110, None, None, {}),
    ("limit_protocol", {"limit": 2, "packets": 1}, 26, 53, None, None, {}),
]


def _short(name: str) -> str:
    """``"Top'Send Packet 1"`` -> ``"Send Packet"``; underscores read as spaces."""
    return name.split("'", 1)[1].rsplit(" ", 1)[0].replace("_", " ")


@pytest.mark.parametrize("module, params, nodes, arcs, scc_nodes, scc_arcs, extra", ROWS,
                         ids=[f"{r[0]}{r[1] or ''}" for r in ROWS])
def test_published_figures(module, params, nodes, arcs, scc_nodes, scc_arcs, extra):
    mod = pytest.importorskip(f"models.classic.{module}")
    ss = state_space(mod.net(**params))
    assert (ss.status, ss.num_nodes, ss.num_arcs) == ("Full", nodes, arcs)
    if scc_nodes is None:
        return
    g = scc_graph(ss)
    assert (g.num_nodes, g.num_arcs) == (scc_nodes, scc_arcs)
    r = standard_report(ss)
    dead = list(r.liveness.dead_markings)
    if isinstance(extra["dead"], int):
        assert len(dead) == extra["dead"]
    else:
        assert dead == extra["dead"]
    if extra["home"] == ALL:
        assert r.home.all_nodes and len(r.home.home_markings) == nodes
    else:
        assert list(r.home.home_markings) == dead  # the dead marking is the only home marking
    names = [t.name for t in ss.net.transitions]
    assert list(r.liveness.dead_transitions) == extra["dead_t"]
    if extra["live"] == ALL:
        assert sorted(r.liveness.live_transitions) == sorted(names)
    else:
        assert list(r.liveness.live_transitions) == extra["live"]
    verdicts = {_short(n): v for n, v in r.fairness.per_transition.items()}
    for t, v in extra["fairness"].items():
        if t == "*":
            assert set(verdicts.values()) == {v}
        else:
            assert verdicts[t] == v, (t, verdicts)


def pt_philosophers(n: int) -> cpn.Net:
    """P/T dining philosophers, one set of places and transitions per philosopher."""
    top = cpn.Module("PT")
    u = cpn.UNIT
    think = [top.place(f"think_{i}", u, init=[()]) for i in range(n)]
    has_left = [top.place(f"hasLeft_{i}", u) for i in range(n)]
    eat = [top.place(f"eat_{i}", u) for i in range(n)]
    fork = [top.place(f"fork_{i}", u, init=[()]) for i in range(n)]
    for i in range(n):
        j = (i + 1) % n
        tl = top.transition(f"takeLeft_{i}")
        top.arc(think[i], tl, None)
        top.arc(fork[i], tl, None)
        top.arc(tl, has_left[i], None)
        tr = top.transition(f"takeRight_{i}")
        top.arc(has_left[i], tr, None)
        top.arc(fork[j], tr, None)
        top.arc(tr, eat[i], None)
        rl = top.transition(f"release_{i}")
        top.arc(eat[i], rl, None)
        top.arc(rl, think[i], None)
        top.arc(rl, fork[i], None)
        top.arc(rl, fork[j], None)
    return cpn.Net(top)


@pytest.mark.parametrize("n, nodes, arcs", [(5, 82, 265), (10, 6_726, 43_480)])
def test_pt_philosophers(n, nodes, arcs):
    ss = state_space(pt_philosophers(n))
    assert (ss.status, ss.num_nodes, ss.num_arcs) == ("Full", nodes, arcs)
    dead = ss.dead_markings()
    assert len(dead) == 1
    # the deadlock: every philosopher holds the left fork
    net = ss.net
    assert all(net.tokens(ss.state(dead[0]), f"hasLeft_{i}").size == 1 for i in range(n))
    r = standard_report(ss)
    assert list(r.home.home_markings) == dead and r.liveness.live_transitions == ()
    assert r.boundedness.max_tokens_per_marking == 2 * n
