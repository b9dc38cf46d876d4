"""The compiled backend: nets with finite colour sets, unfolded to integer
vectors and explored by a machine-code kernel (numba).

:func:`compiled_state_space` explores a net whose unfolding
(:func:`cpn.unfold.unfold`) exists; :func:`why_not` says why a net or an
option set cannot use this backend (``None`` when it can).  The result is an
ordinary :class:`analysis.StateSpace`, node for node the one the Python
backend gives: the report, queries, CTL and counterexamples cannot tell the
two apart.
"""

from __future__ import annotations

import time as _time
from typing import Any

from . import jit_cache

jit_cache.check()  # before any kernel loads: a kernel inlining another file's function must not stay stale

__all__ = ["available", "why_not", "compiled_state_space"]


def available() -> str | None:
    """``None`` when numba imports, else why not."""
    try:
        import numba  # noqa: F401
    except Exception as e:  # noqa: BLE001 -- any import failure means: not available
        return f"numba is not importable ({type(e).__name__}: {e})"
    return None


def why_not(net: Any, *, stop: Any = None, branching: Any = None, condense: bool = False) -> str | None:
    """Why the compiled backend cannot explore *net* with these options, or ``None``."""
    import cpn

    if not isinstance(net, cpn.Net):
        return f"{type(net).__name__} is not a cpn.Net (a wrapper is explored through its own successor_keys)"
    if (type(net).successors is not cpn.Net.successors or type(net).successor_keys is not cpn.Net.successor_keys
            or "successors" in net.__dict__ or "successor_keys" in net.__dict__):
        return f"net {net.name} overrides its successors (a reduction or filter): they are explored as given"
    if net.is_timed:
        return f"net {net.name} is timed (the compiled backend runs untimed nets)"
    if stop is not None:
        return "a stop predicate is a Python function of states"
    if branching is not None:
        return "branching options are applied to Python binding elements"
    return available()


def compiled_state_space(net: Any, unfolding: Any = None, *, max_nodes: int | None = None,
                         max_arcs: int | None = None, max_seconds: float | None = None,
                         progress: bool | None = None) -> Any:
    """Explore *net* with the compiled backend (its unfolding made if not given)."""
    from cpn.unfold import unfold

    from ..statespace import StateSpace
    from .explore import CompiledExplorer

    t0 = _time.perf_counter()
    u = unfolding if unfolding is not None else unfold(net)
    ex = CompiledExplorer(u, compact=True)
    stop_reason = ex.run(max_nodes=max_nodes, max_arcs=max_arcs, max_seconds=max_seconds, progress=progress)
    return explored(net, ex, stop_reason, t0, StateSpace)


def explored(net: Any, ex: Any, stop_reason: str | None, t0: float, cls: Any) -> Any:
    """The state space (an instance of *cls*, a :class:`analysis.StateSpace`) of a
    finished :class:`~.explore.CompiledExplorer` run begun at ``perf_counter()``
    *t0*, with its backend's statistics (``backend_info``)."""
    peak = ex.nbytes()  # with the buffers' room to grow
    store, arcs, out_start, parent_arc = ex.result()
    memory = ex.nbytes()  # trimmed to what was found: rows, table, per-node and per-arc arrays
    status = "Full" if stop_reason is None else "Partial"
    if len(store) == 0:
        import numpy as np

        out_start, parent_arc = np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64)
    ss = cls(net, store, arcs, out_start, parent_arc, status, stop_reason, _time.perf_counter() - t0, False)
    ss.backend = "compiled"
    u = ex.u
    ss.backend_info = {"slots": u.num_slots, "binding elements": u.num_transitions,
                       "words per state": ex.layout.nwords, "widenings": ex.widenings,
                       "bytes for nodes": memory["nodes"], "bytes for arcs": memory["arcs"],
                       "peak bytes": peak["nodes"] + peak["arcs"]}
    return ss
