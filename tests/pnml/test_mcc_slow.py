"""Larger MCC instances (``pytest -m slow``): import, explore fully, compare figures.

Figures are ours (the MCC file publishes none for these); each COL/PT pair
agrees, and Philosophers-*-000010 has 3**10 states as it must.  Even larger
instances (FMS-PT-00005, Kanban-PT-00005, SharedMemory-*-000010) are run by
``benchmarks/bench_mcc.py``.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from analysis import boundedness, state_space
from cpn import pnml

MCC = Path(__file__).resolve().parents[1] / "data" / "mcc"  # copies, sources in tests/data/README.md

pytestmark = pytest.mark.slow

#: instance: (states, edges, max tokens of one colour in a place, max tokens per marking)
OURS = {
    "AirplaneLD-COL-0010": (43463, 183664, 1, 38),
    "ERK-PT-000010": (47047, 372372, 10, 50),
    "PermAdmissibility-COL-01": (52537, 54600, 1, 9),
    "Peterson-COL-2": (20754, 62262, 1, 8),
    "Peterson-PT-2": (20754, 62262, 1, 8),
    "Philosophers-COL-000010": (59049, 459270, 1, 20),
    "Referendum-COL-0010": (59050, 393661, 1, 10),
    "Referendum-PT-0010": (59050, 393661, 1, 10),
    "Philosophers-PT-000010": (59049, 459270, 1, 20),
    "SwimmingPool-PT-01": (89621, 450003, 20, 45),
    "TokenRing-COL-010": (58905, 294050, 1, 11),
    "BART-COL-002": (17424, 53328, 1, 274),
    "Dekker-PT-010": (6144, 171530, 1, 20),
    "GlobalResAllocation-COL-03": (6320, 116178, 4, 18),
    "Sudoku-PT-AN03": (11776, 56619, 1, 27),
}


def figures(ss) -> tuple[int, int, int, int]:
    """(states, edges, max tokens of one colour in one place, max tokens in one marking), the last
    two from the standard report's boundedness section (the default MCC test computes them by hand)."""
    b = boundedness(ss)
    return ss.num_nodes, ss.num_arcs, b.max_tokens_in_place, b.max_tokens_per_marking


@pytest.mark.parametrize("instance", sorted(OURS))
def test_mcc_large_instances(instance):
    t = time.perf_counter()
    ss = state_space(pnml.load(MCC / instance / "model.pnml"))
    assert ss.status == "Full"
    assert figures(ss) == OURS[instance]
    print(f"{instance}: {time.perf_counter() - t:.1f}s")


#: the five largest instances of ``../shared/reference/mcc`` (not copied into tests/data: 1.8-2.9 M
#: states).  Cross-checks: each COL/PT pair agrees, and the state counts are the literature's for these
#: models (Kanban N=5 2,546,432 and FMS N=5 2,895,018 states, Ciardo and Miner's figures; TokenRing-PT-010
#: is TokenRing-COL-010 unfolded); the compiled backend explores them (the default test suite checks it
#: node for node against the Python backend on the smaller instances).
LARGEST = {
    "FMS-PT-00005": (2895018, 23527185, 5, 21),
    "Kanban-PT-00005": (2546432, 24460016, 5, 20),
    "SharedMemory-COL-000010": (1830519, 19486170, 1, 21),
    "SharedMemory-PT-000010": (1830519, 19486170, 1, 21),
    "TokenRing-PT-010": (58905, 294050, 1, 11),
}
SHARED_MCC = Path(__file__).resolve().parents[2].parent / "shared" / "reference" / "mcc"


@pytest.mark.parametrize("instance", sorted(LARGEST))
def test_mcc_largest_instances(instance):
    path = SHARED_MCC / instance / "model.pnml"
    if not path.exists():
        pytest.skip(f"{path} is not here (the shared reference folder beside the checkout)")
    t = time.perf_counter()
    ss = state_space(pnml.load(path))
    assert ss.status == "Full" and ss.backend == "compiled"
    assert figures(ss) == LARGEST[instance]
    print(f"{instance}: {time.perf_counter() - t:.1f}s")


def test_every_published_figure_of_the_shared_reference():
    """Every instance ``expected.json`` (the shared reference's copy) gives figures for, all four figures."""
    import json

    if not (SHARED_MCC / "expected.json").exists():
        pytest.skip(f"{SHARED_MCC} is not here")
    expected = {k: v for k, v in json.loads((SHARED_MCC / "expected.json").read_text()).items()
                if not k.startswith("_")}
    assert len(expected) >= 17
    for name, e in sorted(expected.items()):
        ss = state_space(pnml.load(SHARED_MCC / name / "model.pnml"))
        want = (e["states"], e["edges"], e["max_token_in_place"], e["max_token_per_marking"])
        assert ss.status == "Full" and figures(ss) == want, name
