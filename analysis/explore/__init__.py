"""Exploration: building a state space and the data it is kept in.

* :mod:`.statespace` -- :class:`StateSpace`, the one door to the nodes, arcs
  and indexes of an explored graph, and :func:`state_space`, which picks a
  backend;
* :mod:`.store` -- the state store (interning markings as rows of integers);
  the only module that knows its layout;
* :mod:`.bfs` -- the one breadth-first explorer, used by :func:`state_space`
  and by every partition worker;
* :mod:`.scc` -- the SCC graph;
* :mod:`.compiled` -- the numba backend for nets that unfold to finite
  counters;
* :mod:`.partitioned` -- exploration split over processes or a Ray cluster.
"""

from .scc import SCCGraph, scc_graph
from .dispatch import state_space
from .statespace import StateSpace

__all__ = ["state_space", "StateSpace", "scc_graph", "SCCGraph"]
