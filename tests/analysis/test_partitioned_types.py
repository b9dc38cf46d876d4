"""Issue 13 regression: states gathered from a partitioned run keep their types.

The single-process space holds ``ph(2)`` (an index value); the states gathered
from ``partitioned_state_space`` once held plain ``2``: equal, but printed and
read differently.  Fixed on main (analysis.explore.partitioned's value retyping); this
pins it down for the hostile-input suite.
"""

from __future__ import annotations

import pytest

from analysis import partitioned_state_space, state_space
from models.classic import philosophers


@pytest.mark.parametrize("backend", ["inline", "processes"])
def test_gathered_states_keep_their_types(backend):
    ref = state_space(philosophers.coloured(3))
    want = {tuple(repr(m) for m in ref.state(n).marking) for n in ref.nodes()}
    r = partitioned_state_space("models.classic.philosophers:coloured", {"n": 3}, partitions=2, backend=backend)
    got = {tuple(repr(m) for m in s.marking) for s in r.states}
    assert got == want and any("ph(2)" in text for s in got for text in s)
    types = {type(v).__name__ for s in r.states for m in s.marking for v in m.distinct()}
    ref_types = {type(v).__name__ for n in ref.nodes() for m in ref.state(n).marking for v in m.distinct()}
    assert types == ref_types and "int" not in types
