"""Graph algorithms over a state space's arc arrays, in machine code (numba).

:func:`tarjan` is the iterative Tarjan of :func:`analysis.explore.scc.strongly_connected`
step for step -- the same components, numbered in the same completion order
-- over numpy arrays, for state spaces of millions of nodes.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["tarjan"]


@njit(cache=True)
def tarjan(num_nodes, starts, targets):
    """``(comp, count)``: ``comp[v]`` (``v >= 1``) numbered ``1 .. count`` in the
    order Tarjan completes the components; a target 0 is ignored."""
    n1 = num_nodes + 1
    comp = np.zeros(n1, dtype=np.int64)
    none = np.zeros(1, dtype=np.int64)
    ok = np.ones(1, dtype=np.bool_)
    ncomp = _tarjan_into(num_nodes, starts, targets, none, -1, ok, ok, False,
                         np.zeros(n1, dtype=np.int64), np.zeros(n1, dtype=np.int64), comp,
                         np.empty(n1, dtype=np.int64), np.empty(n1, dtype=np.int64), np.empty(n1, dtype=np.int64))
    return comp, ncomp


@njit(cache=True)
def _tarjan_into(num_nodes, starts, targets, arc_tr, t, inner, node_ok, filtered, index, low, comp, stack,
                 work_v, work_i):
    """Tarjan into *comp* (work arrays given, zeroed here); the number of components.

    Targets 0 are ignored; with *filtered*, so is every arc ``a`` without
    ``inner[a]``, with ``arc_tr[a] == t`` or with an end not ``node_ok``."""
    n1 = num_nodes + 1
    for v in range(n1):
        index[v] = 0
        low[v] = 0
        comp[v] = 0
    sp = 0
    counter = 0
    ncomp = 0
    for root in range(1, n1):
        if index[root] or (filtered and not node_ok[root]):
            continue  # (a node not ok keeps component 0: it has no allowed arc)
        counter += 1
        index[root] = counter
        low[root] = counter
        stack[sp] = root
        sp += 1
        wp = 0
        work_v[wp] = root
        work_i[wp] = starts[root]
        wp += 1
        while wp:
            v = work_v[wp - 1]
            i = work_i[wp - 1]
            end = starts[v + 1]
            lv = low[v]
            descended = False
            ok_v = node_ok[v] if filtered else True
            while i < end:
                a = i
                w = targets[a]
                i += 1
                if w == 0:
                    continue
                if filtered and (not ok_v or not inner[a] or arc_tr[a] == t or not node_ok[w]):
                    continue
                if index[w] == 0:
                    low[v] = lv
                    work_i[wp - 1] = i
                    counter += 1
                    index[w] = counter
                    low[w] = counter
                    stack[sp] = w
                    sp += 1
                    work_v[wp] = w
                    work_i[wp] = starts[w]
                    wp += 1
                    descended = True
                    break
                if comp[w] == 0:
                    iw = index[w]
                    if iw < lv:
                        lv = iw
            if descended:
                continue
            low[v] = lv
            wp -= 1
            if lv == index[v]:
                ncomp += 1
                while True:
                    sp -= 1
                    w = stack[sp]
                    comp[w] = ncomp
                    if w == v:
                        break
            if wp:
                u = work_v[wp - 1]
                if lv < low[u]:
                    low[u] = lv
    return ncomp


@njit(cache=True)
def _has_cycle(num_nodes, starts, targets, arc_tr, t, inner, node_ok, comp):
    """Whether an allowed arc joins two nodes of one component (a cycle)."""
    for v in range(1, num_nodes + 1):
        if not node_ok[v]:
            continue
        for a in range(starts[v], starts[v + 1]):
            w = targets[a]
            if inner[a] and arc_tr[a] != t and node_ok[w] and comp[v] == comp[w]:
                return True
    return False


@njit(cache=True)
def _find_cycle(num_nodes, starts, targets, arc_tr, t, inner, node_ok, colour, work_v, work_i):
    """Whether the arcs ``a`` with ``inner[a]``, ``arc_tr[a] != t`` and both ends
    ``node_ok`` close a cycle: a depth-first search that stops at the first arc
    back into its own path (*colour*: 0 unseen, 1 on the path, 2 done)."""
    for v in range(num_nodes + 1):
        colour[v] = 0
    for root in range(1, num_nodes + 1):
        if colour[root] or not node_ok[root]:
            continue
        colour[root] = 1
        wp = 0
        work_v[wp] = root
        work_i[wp] = starts[root]
        wp += 1
        while wp:
            v = work_v[wp - 1]
            i = work_i[wp - 1]
            end = starts[v + 1]
            descended = False
            while i < end:
                a = i
                i += 1
                w = targets[a]
                if not inner[a] or arc_tr[a] == t or not node_ok[w]:
                    continue
                c = colour[w]
                if c == 1:
                    return True
                if c == 0:
                    work_i[wp - 1] = i
                    colour[w] = 1
                    work_v[wp] = w
                    work_i[wp] = starts[w]
                    wp += 1
                    descended = True
                    break
            if descended:
                continue
            colour[v] = 2
            wp -= 1
    return False


@njit(cache=True)
def fairness(num_nodes, starts, targets, arc_tr, num_transitions, inner):
    """Per transition instance: 0 impartial, 1 fair, 2 just, 3 no fairness
    (CPN Tools' definitions, decided on the graph without the transition's arcs,
    over the arcs *inner* to an SCC of the whole graph).

    The commonest verdict in a concurrent net, no fairness, is decided first
    and mostly cheaply: a depth-first search for a cycle among the nodes where
    the transition is enabled stops at the first one it meets.  Only then is
    the SCC decomposition without the transition's arcs computed, over the
    nodes on some cycle of the whole graph (the others are on none)."""
    n1 = num_nodes + 1
    index = np.zeros(n1, dtype=np.int32)
    low = np.zeros(n1, dtype=np.int32)
    comp = np.zeros(n1, dtype=np.int32)
    stack = np.empty(n1, dtype=np.int32)
    work_v = np.empty(n1, dtype=np.int32)
    work_i = np.empty(n1, dtype=np.int64)
    colour = np.zeros(n1, dtype=np.uint8)
    # the nodes on some cycle of the whole graph (an arc inner to their SCC): the only ones
    # that can be on a cycle without a transition's arcs
    oncycle = np.zeros(n1, dtype=np.uint8)
    for v in range(1, n1):
        for a in range(starts[v], starts[v + 1]):
            if inner[a]:
                oncycle[v] = 1
                oncycle[targets[a]] = 1
    enabled = np.zeros(n1, dtype=np.uint8)
    cyclic = np.zeros(n1, dtype=np.uint8)
    out = np.zeros(num_transitions, dtype=np.int64)
    # the arcs of each transition, as (source node) lists: where it is enabled
    count = np.zeros(num_transitions + 1, dtype=np.int64)
    for a in range(len(arc_tr)):
        count[arc_tr[a] + 1] += 1
    for t in range(num_transitions):
        count[t + 1] += count[t]
    fill = count.copy()
    by_t = np.empty(len(arc_tr), dtype=np.int32)
    for v in range(1, n1):
        for a in range(starts[v], starts[v + 1]):
            tt = arc_tr[a]
            by_t[fill[tt]] = v
            fill[tt] += 1
    for t in range(num_transitions):
        for j in range(count[t], count[t + 1]):
            enabled[by_t[j]] = 1
        if count[t + 1] > count[t] and _find_cycle(num_nodes, starts, targets, arc_tr, t, inner, enabled,
                                                    colour, work_v, work_i):
            out[t] = 3
        else:
            _tarjan_into(num_nodes, starts, targets, arc_tr, t, inner, oncycle, True, index, low, comp, stack,
                             work_v, work_i)
            if not _has_cycle(num_nodes, starts, targets, arc_tr, t, inner, oncycle, comp):
                out[t] = 0
            else:
                for v in range(n1):
                    cyclic[v] = 0
                for v in range(1, n1):
                    if not oncycle[v]:
                        continue
                    for a in range(starts[v], starts[v + 1]):
                        if inner[a] and arc_tr[a] != t and comp[v] == comp[targets[a]]:
                            cyclic[comp[v]] = 1
                fair = True
                for j in range(count[t], count[t + 1]):
                    if cyclic[comp[by_t[j]]]:
                        fair = False
                        break
                out[t] = 1 if fair else 2
        for j in range(count[t], count[t + 1]):
            enabled[by_t[j]] = 0
    return out
