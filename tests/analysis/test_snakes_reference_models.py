"""The SNAKES nets of the speed benchmark have the state spaces of our models.

The benchmark's ratios mean something only if SNAKES explores the same
system; this also cross-checks our engine on two reference models against a
tool we did not write (reachable states and arcs, counted by SNAKES' own
``StateGraph``).
"""

from __future__ import annotations

import importlib.util
import warnings
from pathlib import Path

import pytest

from analysis import state_space
from models.classic import limit_protocol, philosophers

pytest.importorskip("snakes")

_BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_statespace.py"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_statespace", _BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    return mod


def _snakes_graph(net) -> tuple[int, int]:
    from snakes.nets import StateGraph

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g = StateGraph(net)
        g.build()
        return len(g), sum(len(list(g.successors(s))) for s in g)


@pytest.mark.parametrize("limit, packets", [(2, 1), (1, 10), (2, 3)])
def test_limit_protocol_in_snakes(limit, packets):
    ours = state_space(limit_protocol.net(limit, packets))
    assert _snakes_graph(_bench().snakes_limit_protocol(limit, packets)) == (ours.num_nodes, ours.num_arcs)


@pytest.mark.parametrize("n", [3, 4, 6])
def test_coloured_philosophers_in_snakes(n):
    ours = state_space(philosophers.coloured(n))
    assert _snakes_graph(_bench().snakes_philosophers(n)) == (ours.num_nodes, ours.num_arcs)
