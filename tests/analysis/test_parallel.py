"""Partitioned exploration (analysis.explore.partitioned) against the single-process explorer."""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
import textwrap

import pytest

import cpn
from analysis import state_space
from analysis.explore.partitioned import (
    InlineBackend,
    ModelSpec,
    ModelSpecError,
    PartitionedResult,
    ProcessBackend,
    canonical_bytes,
    partition_of,
    partitioned_state_space,
    state_digest,
)

MODELS = {
    "philosophers6": ModelSpec("models.classic.philosophers:coloured", {"n": 6}),
    "simple_protocol": ModelSpec("models.classic.simple_protocol:net"),
    "limit_protocol": ModelSpec("models.classic.limit_protocol:net", {"limit": 2, "packets": 1}),
    "distributed_database": ModelSpec("models.classic.distributed_database:net", {"n": 3}),
}
TIMED = ModelSpec("models.classic.timed_protocol:net", {"packets": ("a",), "net_delay": (25, 26)})
PUBLISHED = {"simple_protocol": (428, 1130), "distributed_database": (28, 42)}

_REF: dict = {}


def reference(spec: ModelSpec, condense: bool = False):
    """(nodes, arcs, set of states, set of dead states) from analysis.state_space."""
    key = (spec, condense)
    if key not in _REF:
        ss = state_space(spec.build(), condense=condense, progress=False)
        assert ss.status == "Full"
        _REF[key] = (ss.num_nodes, ss.num_arcs, {ss.state(n) for n in ss.nodes()},
                     {ss.state(n) for n in ss.dead_markings()}, ss)
    return _REF[key]


def check_same(r: PartitionedResult, spec: ModelSpec, condense: bool = False) -> None:
    nodes, arcs, states, dead, _ = reference(spec, condense)
    assert r.status == "Full" and r.stop_reason is None
    assert (r.nodes, r.arcs) == (nodes, arcs)
    assert r.expanded == nodes and r.dead == len(dead)
    assert len(r.states) == nodes and set(r.states) == states
    assert set(r.dead_states) == dead
    assert sum(r.partition_nodes) == nodes and sum(r.partition_arcs) == arcs
    assert len(r.partition_nodes) == r.partitions


@pytest.fixture(scope="module")
def processes():
    with ProcessBackend() as be:  # one pool of spawned workers for the whole module
        yield be


# -- the inline backend (same algorithm, in this process) ---------------------------------

@pytest.mark.parametrize("name", sorted(MODELS))
@pytest.mark.parametrize("partitions", [1, 2, 3])
def test_inline_matches_state_space(name, partitions):
    spec = MODELS[name]
    r = partitioned_state_space(spec, partitions=partitions, backend="inline")
    check_same(r, spec)
    if name in PUBLISHED:
        assert (r.nodes, r.arcs) == PUBLISHED[name]


def test_inline_timed_condensed():
    r = partitioned_state_space(TIMED, partitions=3, backend="inline", condense=True)
    check_same(r, TIMED, condense=True)


# -- the processes backend (spawned workers rebuild the net from the ModelSpec) ------------

@pytest.mark.parametrize("name", sorted(MODELS))
@pytest.mark.parametrize("partitions", [1, 2, 3])
def test_processes_match_state_space(processes, name, partitions):
    spec = MODELS[name]
    r = partitioned_state_space(spec, partitions=partitions, backend=processes)
    check_same(r, spec)
    assert r.backend == "processes"
    if name in PUBLISHED:
        assert (r.nodes, r.arcs) == PUBLISHED[name]
    # the partition of a state is the same in every process: same split as in this process
    inline = partitioned_state_space(spec, partitions=partitions, backend="inline", keep="counts")
    assert inline.partition_nodes == r.partition_nodes
    assert len({pid for pid in r.peak_rss_kb}) >= 1 and all(k > 0 for k in r.peak_rss_kb)


def test_processes_timed_condensed(processes):
    r = partitioned_state_space(TIMED, partitions=2, backend=processes, condense=True)
    check_same(r, TIMED, condense=True)


def test_processes_gathered_graph(processes):
    spec = MODELS["simple_protocol"]
    r = partitioned_state_space(spec, partitions=3, backend=processes, keep="graph")
    ss = r.state_space()
    _, _, states, dead, ref = reference(spec)
    assert (ss.status, ss.num_nodes, ss.num_arcs) == ("Full", 428, 1130)
    assert {ss.state(n) for n in ss.nodes()} == states
    assert {ss.state(n) for n in ss.dead_markings()} == dead
    # the same graph: every node has the same out-degree and successors as in the reference
    for n in ss.nodes():
        m = ref.node_of(ss.state(n))
        assert ss.out_degree(n) == ref.out_degree(m)
        assert {ss.state(k) for k in ss.successors(n)} == {ref.state(k) for k in ref.successors(m)}
    # breadth-first numbering: shortest paths have the reference's lengths
    for n in list(ss.nodes())[::37]:
        assert len(ss.path_to(n)) == len(ref.path_to(ref.node_of(ss.state(n))))
    from analysis import standard_report  # the gathered graph is a regular StateSpace
    from analysis.report.render_json import report_dict

    got, want = report_dict(standard_report(ss)), report_dict(standard_report(ref))
    for key in ("nodes", "arcs", "status", "scc_nodes", "scc_arcs"):
        assert got["statistics"][key] == want["statistics"][key], key
    assert got["boundedness"] == want["boundedness"]
    assert len(got["liveness"]["dead_markings"]) == len(want["liveness"]["dead_markings"])
    for key in ("dead_transitions", "live_transitions"):
        assert got["liveness"][key] == want["liveness"][key], key
    assert got["fairness"] == want["fairness"]


def test_default_backend_is_processes_and_closes():
    r = partitioned_state_space("models.classic.distributed_database:net", {"n": 3}, partitions=2,
                                keep="counts")
    assert (r.backend, r.nodes, r.arcs, r.states) == ("processes", 28, 42, None)


# -- stop options ---------------------------------------------------------------------------

@pytest.mark.parametrize("backend", ["inline", "processes"])
def test_partial_on_max_nodes(processes, backend):
    spec = MODELS["simple_protocol"]
    be = processes if backend == "processes" else backend
    r = partitioned_state_space(spec, partitions=2, backend=be, max_nodes=100, keep="graph")
    _, _, states, _, ref = reference(spec)
    assert (r.status, r.stop_reason) == ("Partial", "max_nodes")
    assert 0 < r.nodes <= 100 and r.expanded < r.nodes
    assert set(r.states) <= states
    # the arcs are exactly those out of the expanded states
    expanded = r.state_space().num_expanded
    assert expanded == r.expanded
    ss = r.state_space()
    assert r.arcs == sum(ref.out_degree(ref.node_of(ss.state(n))) for n in range(1, expanded + 1))
    assert ss.status == "Partial" and ss.num_nodes == r.nodes and ss.num_arcs == r.arcs
    assert "Partial" in repr(r) and "max_nodes" in repr(r)


def test_partial_limits_inline():
    spec = MODELS["philosophers6"]
    r = partitioned_state_space(spec, partitions=2, backend="inline", max_arcs=50)
    assert (r.status, r.stop_reason) == ("Partial", "max_arcs") and r.arcs <= 50
    r = partitioned_state_space(spec, partitions=2, backend="inline", max_seconds=0)
    assert (r.status, r.stop_reason, r.nodes, r.arcs) == ("Partial", "max_seconds", 1, 0)
    r = partitioned_state_space(spec, partitions=2, backend="inline", max_nodes=0)
    assert (r.status, r.nodes) == ("Partial", 0)
    r = partitioned_state_space(spec, partitions=2, backend="inline", max_nodes=198)
    assert (r.status, r.nodes) == ("Full", 198)


def test_on_level_reports_progress():
    seen = []
    partitioned_state_space(MODELS["distributed_database"], backend="inline", on_level=seen.append)
    assert seen[-1]["nodes"] == 28 and seen[-1]["new"] == 0
    assert [d["level"] for d in seen] == list(range(1, len(seen) + 1))


# -- the model description ------------------------------------------------------------------

def test_modelspec_round_trip():
    spec = ModelSpec("models.classic.limit_protocol:net", {"limit": 2, "packets": 1})
    assert ModelSpec.parse(str(spec)) == spec
    assert pickle.loads(pickle.dumps(spec)) == spec
    assert hash(ModelSpec.parse(str(spec))) == hash(spec)
    assert ModelSpec.parse("models.classic.simple_protocol:net") == ModelSpec("models.classic.simple_protocol:net")


@pytest.mark.parametrize("make, words", [
    (lambda: ModelSpec(lambda n: None), ["target must be a str", "function"]),
    (lambda: ModelSpec("models.classic.philosophers:coloured", {"n": lambda: 3}), ["params['n']", "literal"]),
    (lambda: ModelSpec("models.classic.philosophers:coloured", {"n": object()}), ["params['n']", "object"]),
    (lambda: ModelSpec("models.classic.philosophers:coloured", [("n", 3)]), ["mapping"]),
    (lambda: ModelSpec("models.classic.philosophers:coloured", {"not a name": 3}), ["not a parameter name"]),
    (lambda: ModelSpec(""), ["empty"]),
    (lambda: ModelSpec.parse("models.classic.philosophers:coloured(n=print)"), ["cannot read"]),
])
def test_modelspec_rejects_what_cannot_travel(make, words):
    with pytest.raises(ModelSpecError) as e:
        make()
    for w in words:
        assert w in str(e.value)


@pytest.mark.parametrize("spec, words", [
    (ModelSpec("models.classic.no_such_model:net"), ["cannot import module", "no_such_model"]),
    (ModelSpec("models.classic.philosophers:no_such_function"), ["no attribute", "no_such_function"]),
    (ModelSpec("models.classic.philosophers:coloured", {"m": 3}), ["cannot call it", "'m'"]),
    (ModelSpec("models.classic.philosophers:coloured", {"n": 1}), ["at least 2 philosophers"]),
])
def test_bad_modelspec_fails_before_workers_start(spec, words):
    with pytest.raises(ModelSpecError) as e:
        partitioned_state_space(spec, backend="processes")
    assert isinstance(e.value, cpn.CPNError) and isinstance(e.value, ValueError)
    for w in words:
        assert w in str(e.value)
    assert str(spec) in str(e.value)


def test_a_net_is_not_a_modelspec():
    net = MODELS["philosophers6"].build()
    with pytest.raises(ModelSpecError, match="needs a ModelSpec, not the Net"):
        partitioned_state_space(net, backend="inline")
    with pytest.raises(cpn.CPNError, match="backend must be"):
        partitioned_state_space(MODELS["philosophers6"], backend="threads")
    with pytest.raises(cpn.CPNError, match="keep must be"):
        partitioned_state_space(MODELS["philosophers6"], backend="inline", keep="all")
    with pytest.raises(cpn.CPNError, match="partitions must be"):
        partitioned_state_space(MODELS["philosophers6"], backend="inline", partitions=0)
    with pytest.raises(cpn.CPNError, match="state_space.. needs the arcs"):
        partitioned_state_space(MODELS["philosophers6"], backend="inline").state_space()


# -- the partitioning is stable ---------------------------------------------------------------

_DIGESTS = textwrap.dedent("""
    import json
    from analysis import state_space
    from analysis.explore.partitioned import ModelSpec, state_digest, partition_of
    out = {}
    for t, p in %r:
        ss = state_space(ModelSpec(t, p).build(), progress=False)
        states = [ss.state(n) for n in ss.nodes()]
        out[t] = [[state_digest(s).hex(), partition_of(s, 3)] for s in states]
    print(json.dumps(out))
""")


def test_partition_independent_of_pythonhashseed():
    specs = [("models.classic.simple_protocol:net", {}), ("models.classic.limit_protocol:net",
             {"limit": 2, "packets": 1}), ("models.classic.distributed_database:net", {"n": 3})]
    code = _DIGESTS % (specs,)
    runs = []
    for seed in ("1", "2"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                             timeout=120, check=True)
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    assert runs[0] == runs[1]
    # and the same as here (exploration order is deterministic; hash() of the strings is not)
    for t, p in specs:
        ss = reference(ModelSpec(t, p))[4]
        here = [[state_digest(ss.state(n)).hex(), partition_of(ss.state(n), 3)] for n in ss.nodes()]
        assert runs[0][t] == here
    # the states have strings in them, so this would fail with hash(): spread over all partitions
    assert {p for _, p in runs[0]["models.classic.simple_protocol:net"]} == {0, 1, 2}


def test_digest_survives_pickling_and_colour_types():
    for spec in [*MODELS.values(), TIMED]:
        ss = reference(spec, condense=spec is TIMED)[4]
        for n in list(ss.nodes())[:50]:
            s = ss.state(n)
            t = pickle.loads(pickle.dumps(s))  # index values and records travel as int / tuple
            assert t == s and canonical_bytes(t) == canonical_bytes(s)
            assert state_digest(t) == state_digest(s)


def test_canonical_bytes_of_equal_values():
    from cpn.multiset import MultiSet

    PH = cpn.colours.index("PH", 1, 3)
    a = cpn.State((MultiSet([PH(1), PH(2)]), MultiSet(["x"])), 0)
    b = cpn.State((MultiSet([2, 1]), MultiSet(["x"])), 0)
    assert a == b and canonical_bytes(a) == canonical_bytes(b)
    c = cpn.State((MultiSet([1, 2]), MultiSet(["y"])), 0)
    assert canonical_bytes(c) != canonical_bytes(a) and state_digest(c) != state_digest(a)


def test_inline_backend_object_is_reusable():
    be = InlineBackend()
    a = partitioned_state_space(MODELS["distributed_database"], partitions=2, backend=be)
    b = partitioned_state_space(MODELS["limit_protocol"], partitions=3, backend=be)
    assert (a.nodes, b.nodes) == (28, 26)


def test_worker_keys_route_and_encode_like_states():
    # the worker routes and encodes store keys; both must agree with the
    # state-level functions every other partition (and partition_of) uses
    from analysis.explore.partitioned import ModelSpec, PartitionWorker, partition_of
    from analysis.explore.store import StateStore

    for target, params, rounds in (("models.classic.philosophers:coloured", {"n": 4}, 12),
                                   ("models.classic.timed_protocol:net", {}, 6)):
        spec = ModelSpec(target, params)
        net = spec.build()
        home = partition_of(net.condense(net.initial_state), 3)  # the partition that owns the initial state
        w = PartitionWorker(spec, home, 3, condense=True)
        assert w.seed() == 1
        routed = 0
        for _ in range(rounds):
            w.expand()
            for j, batch in enumerate(w.take_outboxes(encode=False)):
                if batch is not None:
                    for s in batch:
                        assert partition_of(s, 3) == j
                        routed += 1
            w.receive(None)
            w.commit()
        store = w.store
        keys = list(store.keys())
        assert len(keys) >= 2 and routed >= 5
        for key, s in zip(keys, w.states):
            assert w.owner_of_key(key) == partition_of(s, 3) == home
            assert store.encode(key) == canonical_bytes(s)
        other = StateStore.for_net(spec.build())  # another process's store of the same model
        assert [other.state(k) for k in other.decode_batch(store.encode_batch(keys))] == w.states


@pytest.mark.parametrize("attr, params", [("index_text", {"kind": "alias"}), ("index_text", {"kind": "list"}),
                                          ("records", {})])
def test_processes_give_tokens_back_their_types(processes, attr, params):
    # index values pickle as ints and records as tuples; an inscription that
    # prints a value or reads a field must see the same thing in every partition
    from pathlib import Path

    spec = ModelSpec(f"{Path(__file__).parent / 'data' / 'typed_tokens.py'}:{attr}", params)
    ref = state_space(spec.build())
    def text(s):  # values printed by their classes: an int where ph(1) belongs would show
        return tuple(repr(m) for m in s.marking)

    want = {text(ref.state(n)) for n in ref.nodes()}
    def bind(be):  # the values' own reprs: a plain int where ph(1) belongs would show
        return be.transition.name, repr(be.values)

    arcs = sorted(bind(be) for be in map(ref.binding_element, ref.arcs()))
    for partitions in (2, 3):
        r = partitioned_state_space(spec, partitions=partitions, backend=processes, keep="graph")
        assert (r.nodes, r.arcs) == (ref.num_nodes, ref.num_arcs)
        assert {text(s) for s in r.states} == want
        g = r.state_space()
        assert sorted(bind(be) for be in map(g.binding_element, g.arcs())) == arcs
