"""The Ray backend (analysis.explore.partitioned.ray_backend): same algorithm, same results as one process.

Ray starts once for the module (local, 2 CPUs, no dashboard); skipped when Ray is not installed.
"""

from __future__ import annotations

import os

import pytest

ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'ray>=2.9', the 'distributed' extra)")

from analysis import state_space
from analysis.explore.partitioned import RayBackend, distributed_state_space
from analysis.explore.partitioned import (
    ModelSpec,
    ModelSpecError,
    PartitionError,
    partitioned_state_space,
)

MODELS = {
    "philosophers6": ModelSpec("models.classic.philosophers:coloured", {"n": 6}),
    "simple_protocol": ModelSpec("models.classic.simple_protocol:net"),
    "limit_protocol": ModelSpec("models.classic.limit_protocol:net", {"limit": 2, "packets": 1}),
    "distributed_database": ModelSpec("models.classic.distributed_database:net", {"n": 3}),
}
PUBLISHED = {"simple_protocol": (428, 1130), "distributed_database": (28, 42)}
_REF: dict = {}


def reference(spec):
    if spec not in _REF:
        ss = state_space(spec.build(), progress=False)
        _REF[spec] = (ss.num_nodes, ss.num_arcs, {ss.state(n) for n in ss.nodes()},
                      {ss.state(n) for n in ss.dead_markings()})
    return _REF[spec]


@pytest.fixture(scope="module")
def ray_backend():
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    started = not ray.is_initialized()
    if started:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    be = RayBackend()
    yield be
    be.close()
    if started:
        ray.shutdown()


def _cases():
    """Every model with 1, 2 and 3 partitions; the distributed database (about 30 s a run on Ray
    here, its actors' start-up) with 2 in the default suite and the rest with ``-m slow``."""
    for partitions in (1, 2, 3):
        for name in sorted(MODELS):
            slow = name == "distributed_database" and partitions != 2
            yield pytest.param(name, partitions, marks=[pytest.mark.slow] if slow else [],
                               id=f"{partitions}-{name}")


@pytest.mark.parametrize(("name", "partitions"), list(_cases()))
def test_ray_matches_state_space(ray_backend, name, partitions):
    spec = MODELS[name]
    r = partitioned_state_space(spec, partitions=partitions, backend=ray_backend)
    nodes, arcs, states, dead = reference(spec)
    assert (r.backend, r.status, r.nodes, r.arcs) == ("ray", "Full", nodes, arcs)
    assert set(r.states) == states and len(r.states) == nodes
    assert set(r.dead_states) == dead
    if name in PUBLISHED:
        assert (r.nodes, r.arcs) == PUBLISHED[name]
    # actors compute the same partition of each state as this process does
    inline = partitioned_state_space(spec, partitions=partitions, backend="inline", keep="counts")
    assert r.partition_nodes == inline.partition_nodes
    assert r.partition_arcs == inline.partition_arcs


def test_ray_gathered_graph_and_partial(ray_backend):
    spec = MODELS["simple_protocol"]
    ss = partitioned_state_space(spec, partitions=3, backend=ray_backend, keep="graph").state_space()
    assert (ss.status, ss.num_nodes, ss.num_arcs, len(ss.dead_markings())) == ("Full", 428, 1130, 1)
    r = partitioned_state_space(spec, partitions=2, backend=ray_backend, max_nodes=100)
    assert (r.status, r.stop_reason) == ("Partial", "max_nodes") and 0 < r.nodes <= 100
    assert set(r.states) <= reference(spec)[2]
    same = partitioned_state_space(spec, partitions=2, backend="inline", max_nodes=100)
    assert (same.nodes, same.arcs) == (r.nodes, r.arcs)


def test_distributed_state_space_uses_the_cluster_cpus(ray_backend):
    r = distributed_state_space("models.classic.distributed_database:net", {"n": 3}, backend=ray_backend,
                                keep="counts")
    assert (r.partitions, r.nodes, r.arcs, r.states) == (2, 28, 42, None)
    with pytest.raises(ModelSpecError, match="cannot import module"):
        distributed_state_space("models.classic.no_such_model:net", backend=ray_backend)


def test_actor_failure_is_a_partition_error(ray_backend):
    with pytest.raises(PartitionError, match="no_such_method"):
        ray_backend.start(MODELS["philosophers6"], 2, "states", False)
        ray_backend.call("no_such_method")
