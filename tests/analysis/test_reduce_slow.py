"""State-space reductions on larger models (``pytest -m slow``): every MCC instance of
``tests/data/mcc`` with at most 100k states, the classic models, more random nets.

Each check is against the full state space of the same net: the stubborn-set
graph (both dependency levels) has exactly the full graph's dead markings; the
symmetry quotient's orbit sizes sum to the full node and arc counts, and its
bounds and liveness are the full graph's.
BART-COL-002 is left out: unfolding it (the compiled backend's ``cpn.unfold``,
which ``state_space`` tries first) needs more than 10 GB.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from analysis import boundedness, state_space
from analysis.reduce import Stubborn, Sweep
from cpn import pnml
from models.classic import limit_protocol, philosophers, timed_protocol

pytestmark = pytest.mark.slow

HERE = Path(__file__).resolve().parent
MCC = HERE.parent / "data" / "mcc"
INSTANCES = sorted(d.name for d in MCC.iterdir() if d.is_dir() and d.name != "BART-COL-002")


def _dead(ss) -> set:
    return {ss.state(n) for n in ss.dead_markings()}


@pytest.mark.parametrize("instance", INSTANCES)
def test_stubborn_sets_keep_the_dead_markings_of_every_mcc_instance(instance):
    net = pnml.load(MCC / instance / "model.pnml")
    full = state_space(net, max_nodes=100_000)
    if full.status != "Full":
        pytest.skip(f"{instance} has more than 100k states")
    for level in ("auto", "transitions"):
        red = state_space(net, reduce=Stubborn(level=level))
        assert red.status == "Full"
        assert _dead(red) == _dead(full), level
        assert red.num_nodes <= full.num_nodes


@pytest.mark.parametrize("make", [lambda: limit_protocol.net(), lambda: philosophers.coloured(11),
                                  lambda: philosophers.pt(10)], ids=["limit protocol", "philosophers 11",
                                                                     "philosophers pt 10"])
def test_stubborn_sets_on_larger_classic_models(make):
    net = make()
    full = state_space(net)
    red = state_space(net, reduce="stubborn")
    assert _dead(red) == _dead(full)


def test_sweep_line_on_the_timed_protocol_with_four_packets():
    net = timed_protocol.net(packets=("a", "b", "c", "d"), net_delay=(25, 27), success=10)
    full = state_space(net)
    sw = state_space(net, reduce="sweep")
    assert set(sw.dead_states()) == _dead(full) and boundedness(sw) == boundedness(full)
    assert sw.num_nodes == full.num_nodes and sw.peak_stored * 3 < full.num_nodes


def _differential():
    pytest.importorskip("snakes.nets")
    spec = importlib.util.spec_from_file_location("_snakes_differential_slow", HERE.parent / "cpn" /
                                                  "test_snakes_differential.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


DIFF = _differential()


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(DIFF.pt_nets(), DIFF.coloured_nets()))
def test_reductions_on_many_random_nets(spec):
    net = DIFF.build(spec)
    full = state_space(net, backend="python")
    for level in ("auto", "transitions"):
        assert _dead(state_space(net, reduce=Stubborn(level=level))) == _dead(full)
    sw = state_space(net, reduce=Sweep(measure=lambda s: s.marking[-1].size))
    assert set(sw.dead_states()) == _dead(full) and boundedness(sw) == boundedness(full)


# ---------------------------------------------------------------------- symmetry
def _symmetric_case(net, full):
    """The quotient of *net* against its full state space; ``None`` when no symmetry is found."""
    from analysis import liveness
    from analysis.reduce import ReductionError

    try:
        q = state_space(net, reduce="symmetry")
    except ReductionError as e:
        assert "no symmetry" in str(e)
        return None
    info = q.reduction.info
    assert (info["full nodes"], info["full arcs"], info["full dead markings"]) == \
        (full.num_nodes, full.num_arcs, len(full.dead_markings()))
    assert boundedness(q) == boundedness(full)
    lq, lf = liveness(q), liveness(full)
    assert (lq.dead_transitions, lq.live_transitions) == (lf.dead_transitions, lf.live_transitions)
    assert {q.state(n) for n in q.dead_markings()} <= _dead(full)
    return q


@pytest.mark.parametrize("instance", INSTANCES)
def test_symmetry_quotient_of_every_mcc_instance(instance):
    net = pnml.load(MCC / instance / "model.pnml")
    full = state_space(net, max_nodes=100_000)
    if full.status != "Full":
        pytest.skip(f"{instance} has more than 100k states")
    _symmetric_case(net, full)


@pytest.mark.parametrize("n", [8, 9])
def test_symmetry_on_larger_philosophers(n):
    net = philosophers.coloured(n)
    q = _symmetric_case(net, state_space(net))
    assert q is not None and q.num_nodes * (n - 1) < q.reduction.info["full nodes"]


def _load_symmetric_tests():
    spec = importlib.util.spec_from_file_location("_reduce_symmetry_slow", HERE / "test_reduce_symmetry.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


SYM = _load_symmetric_tests()


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_symmetry_on_many_random_symmetric_nets(data):
    net = SYM.build_symmetric(data.draw(SYM.symmetric_nets()))
    full = state_space(net, max_nodes=5000, backend="python")
    if full.status == "Full":
        _symmetric_case(net, full)
