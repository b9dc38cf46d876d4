"""Mutually exclusive slots, proven by place invariants: fields that hold an index.

A 0/1 place invariant of the unfolding is a set *I* of slots on which every
unfolded transition puts back as many tokens as it takes (the sum of its
effects over *I* is 0).  The number of tokens on *I* is then the same in every
reachable marking; when the initial marking puts exactly one token on *I*,
every reachable marking marks exactly one slot of *I*, once.  Any subset *G*
of *I* is then marked at most once: the state of *G* is *which* slot holds the
token, or none, and :class:`~.layout.Layout` stores it as one field holding
an index (``0`` for none, ``1 .. len(G)`` for the marked member) in
``len(G).bit_length()`` bits instead of ``len(G)``.  On the process models of
the Model Checking Contest this packs a state into far fewer words: the
131 one-bit slots of SharedMemory-PT-000010 (three words) need 37 bits.

The invariants are found by a closure: from a seed slot (not in an invariant found before), while some
transition is unbalanced on the set (it takes a token from the set and puts
none back, or the other way round), add one of the slots it puts to (or takes
from); a choice is a branch of a depth-first search, the forced moves are
made first, and the search has a budget.  Every set it returns is an
invariant by construction (each transition's sum of effects over it is 0 and
the initial marking puts one token on it); the search only decides how many
it finds.  Nets with reset arcs have none (a reset breaks every invariant).

>>> import cpn
>>> from cpn.unfold import unfold
>>> top = cpn.Module("M")
>>> idle = top.place("idle", cpn.UNIT, init=[()])
>>> busy = top.place("busy", cpn.UNIT)
>>> done = top.place("done", cpn.UNIT)
>>> for a, b, name in ((idle, busy, "start"), (busy, done, "stop"), (done, idle, "reset")):
...     t = top.transition(name); _ = top.arc(a, t, ()), top.arc(t, b, ())
>>> exclusive_groups(unfold(cpn.Net(top)))
[(0, 1, 2)]
"""

from __future__ import annotations

import weakref
from typing import Any

import numpy as np

__all__ = ["exclusive_groups", "invariants"]

#: the work of a whole search: transitions' balances looked at or copied
BUDGET = 400_000
#: the most unfolded transitions and slots searched (the search costs about their sum per seed)
MAX_SIZE = 20_000


def invariants(u: Any, budget: int = BUDGET) -> list[frozenset]:
    """Sets of slots of unfolding *u* that every reachable marking marks exactly
    once (0/1 place invariants whose initial token sum is 1), as found within
    *budget* units of work (a transition's balance looked at or copied); in the
    order found, without repeats."""
    S, U = u.num_slots, u.num_transitions
    if S == 0 or len(u.rst_lo) or S + U > MAX_SIZE:
        return []
    eff: list[dict[int, int]] = [{} for _ in range(U)]
    touch: list[list[int]] = [[] for _ in range(S)]
    slots, deltas = u.eff_slot.tolist(), u.eff_delta.tolist()
    ptr = u.eff_ptr.tolist()
    for t in range(U):
        e = eff[t]
        for j in range(ptr[t], ptr[t + 1]):
            if deltas[j]:
                e[slots[j]] = e.get(slots[j], 0) + deltas[j]
        for s in e:
            touch[s].append(t)
    init = [int(x) for x in u.initial.tolist()]
    found: dict[frozenset, None] = {}
    seen: set[frozenset] = set()
    covered: set[int] = set()  # slots of an invariant found: not seeds again
    steps = 0
    for seed in range(S):
        if init[seed] > 1 or not touch[seed] or seed in covered:
            continue
        stack = [(frozenset((seed,)), {t: eff[t][seed] for t in touch[seed]}, init[seed])]
        while stack and steps < budget:
            members, bal, tokens = stack.pop()
            if members in seen:
                continue
            seen.add(members)
            steps += len(bal)
            # the unbalanced transition with the fewest ways to balance it (forced moves first)
            best: list[int] | None = None
            for t, b in bal.items():
                if b == 0:
                    continue
                if b not in (1, -1):
                    best = []
                    break
                ways = [x for x, d in eff[t].items() if d == -b and x not in members and init[x] + tokens <= 1]
                if best is None or len(ways) < len(best):
                    best = ways
                    if not ways:
                        break
            if best is None:
                if tokens == 1:
                    found[members] = None
                    covered.update(members)
                continue
            for x in reversed(best):
                steps += len(bal)
                nb = dict(bal)
                for t in touch[x]:
                    nb[t] = nb.get(t, 0) + eff[t][x]
                stack.append((members | {x}, nb, tokens + init[x]))
        if steps >= budget:
            break
    return list(found)


_CACHE: "weakref.WeakKeyDictionary[Any, tuple]" = weakref.WeakKeyDictionary()  # unfolding -> (budget, groups)


def exclusive_groups(u: Any, budget: int = BUDGET) -> list[tuple[int, ...]]:
    """Disjoint groups of slots of *u*, each marked at most once in every
    reachable marking (a subset of an invariant of :func:`invariants`), chosen
    greedily by the bits they save: a group of *k* slots takes
    ``k.bit_length()`` bits instead of *k*.  Each group's slots ascend; groups
    come in the order of their first slot.  Worked out once per unfolding (as
    the unfolding itself, load-time work: :func:`cpn.unfold.unfold`)."""
    got = _CACHE.get(u)
    if got is not None and got[0] == budget:
        return list(got[1])
    groups = _choose(u, budget)
    _CACHE[u] = (budget, tuple(groups))
    return groups


def _choose(u: Any, budget: int) -> list[tuple[int, ...]]:
    left = np.ones(u.num_slots, dtype=bool)
    cands = [np.array(sorted(i), dtype=np.int64) for i in invariants(u, budget)]
    groups = []
    while True:
        best, gain = None, 0
        for c in cands:
            g = c[left[c]]
            k = len(g)
            if k - k.bit_length() > gain:
                best, gain = g, k - k.bit_length()
        if best is None:
            break
        groups.append(tuple(int(s) for s in best))
        left[best] = False
    return sorted(groups)
