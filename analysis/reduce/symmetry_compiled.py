"""Symmetry reduction on the compiled backend.

The group that :class:`~analysis.reduce.symmetry.SymmetrySystem` checked on
the unfolding is enumerated as permutations of the unfolding's slots
(:func:`slot_maps`), and the compiled kernel replaces every successor by its
least image under them (:meth:`analysis.explore.compiled.explore.CompiledExplorer.symmetric`):
the nodes are one representative per orbit, as on the Python backend, and
each orbit's size is the group's order over the number of its elements that
fix the representative.

The representative is the least *packed row*, where the Python backend takes
the least image in its own order of tokens; so the two quotients are the same
graph up to the numbering of their nodes and the choice of representatives
(the same node, arc and dead-marking counts, and orbit sizes summing to the
same full counts).  A path of the quotient is lifted to a real occurrence
sequence as on the Python backend (:meth:`SymmetrySystem.lift` compares
orbits, not representatives).

Only groups of at most :data:`MAX_ORDER` elements are enumerated (the
rotations of a cyclic colour set, the full group of a small one);
:func:`slot_maps` returns ``None`` for a larger group, which the Python
backend's canonical form handles by refinement instead.
"""

from __future__ import annotations

import itertools
import math
import time as _time
from typing import Any

import numpy as np

__all__ = ["MAX_ORDER", "slot_maps", "compiled_quotient"]

#: the largest group enumerated for the compiled kernel (each successor is permuted by every element)
MAX_ORDER = 5040


def slot_maps(sym: Any, unfolding: Any) -> np.ndarray | None:
    """The slot permutations of every element of *sym*'s group (one row per
    element, identity included), or ``None`` when the group has more than
    :data:`MAX_ORDER` elements.

    >>> from cpn.unfold import unfold
    >>> from analysis.reduce.symmetry import SymmetrySystem
    >>> from models.classic.philosophers import coloured
    >>> net = coloured(5)
    >>> maps = slot_maps(SymmetrySystem(net), unfold(net))
    >>> maps.shape[0], sorted(maps[1].tolist()) == list(range(maps.shape[1]))
    (5, True)
    """
    if sym.order > MAX_ORDER:
        return None
    per_group = []
    for g in sym.groups:
        n = g.n
        if g.kind == "cyclic":
            per_group.append([[(o + r) % n for o in range(n)] for r in range(n)])
        else:
            per_group.append([list(p) for p in itertools.permutations(range(n))])
    u = unfolding
    slot = {(int(p), v): s for s, (p, v) in enumerate(zip(u.slot_place.tolist(), u.slot_value))}
    places = u.slot_place.tolist()
    values = list(u.slot_value)
    rows = []
    for labels in itertools.product(*per_group):
        row = np.arange(u.num_slots, dtype=np.int64)
        for s, (p, v) in enumerate(zip(places, values)):
            sh = sym.shapes.get(p)
            if sh is not None:
                row[s] = slot[(p, sh.unflat[sh.apply(sh.flat[v], list(labels))])]
        rows.append(row)
    out = np.array(rows, dtype=np.int64).reshape(len(rows), u.num_slots)
    assert len(out) == math.prod(len(c) for c in per_group) == sym.order
    return out


def compiled_quotient(net: Any, sym: Any, maps: np.ndarray, unfolding: Any, cls: Any, *,
                      max_nodes: int | None = None, max_arcs: int | None = None,
                      max_seconds: float | None = None, progress: bool | None = None) -> tuple[Any, dict]:
    """The symmetry quotient of *net* by the slot permutations *maps* on the
    compiled kernel, as an instance of *cls* (a :class:`analysis.StateSpace`
    whose paths are lifted), and the figures of
    :meth:`SymmetrySystem.figures` (full node, arc and dead-marking counts)."""
    from ..explore.compiled import explored
    from ..explore.compiled.explore import CompiledExplorer

    t0 = _time.perf_counter()
    ex = CompiledExplorer(unfolding)
    ex.symmetric(maps)
    stop_reason = ex.run(max_nodes=max_nodes, max_arcs=max_arcs, max_seconds=max_seconds, progress=progress)
    orbits = ex.orbit_sizes()
    ss = explored(net, ex, stop_reason, t0, cls)
    ss.backend_info["group elements"] = int(len(maps))
    ss.symmetry = sym
    n = ss.num_nodes
    degree = np.zeros(n + 1, dtype=np.int64)
    if n:
        degree[1:] = np.diff(np.asarray(ss.arc_starts(), dtype=np.int64)[1:n + 2])
    dead = ss.dead_markings()
    figures: dict[str, Any] = {"full nodes": int(orbits[1:].sum()), "full arcs": int((orbits * degree).sum()),
                               "full dead markings": int(orbits[dead].sum()) if len(dead) else 0}
    if ss.status != "Full":
        figures["note"] = "a Partial quotient: the full counts are those of the orbits found"
    return ss, figures
