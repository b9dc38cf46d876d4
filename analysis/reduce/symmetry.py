"""Symmetry reduction: one canonical representative per orbit, with the orbit's size.

:class:`SymmetrySystem` wraps a transition system (a net, or the stubborn
sets of :mod:`analysis.reduce.stubborn`) so that every successor is replaced
by the canonical representative of its orbit under a group of colour
permutations.  The quotient graph keeps every arc of each representative,
so the full state space's node and arc counts are the representatives'
orbit sizes summed (weighted by out-degree for the arcs).

**Which permutations.**  The candidates are the colour sets declared
symmetric (``colours.index(..., symmetric=True)``, ``colours.enum(...,
symmetric=True)``) or, when none is, every enumeration and index colour set
of the net's places (this is how the MCC's cyclic and finite enumeration
sorts of symmetric nets are found).  A candidate is **checked** on the net's
unfolding (:func:`cpn.unfold.unfold`), so that a wrong declaration cannot
change a verdict: a permutation of the colour set (applied to every
component of that colour set in every token) must map the initial marking
to itself and the binding elements -- transition instance, demand, effect,
inhibitor and reset arcs -- onto themselves.  If the transposition of the
first two values and the cycle through all of them pass, the group is the
full symmetric group (*n!* permutations); if only the cycle passes, the
rotations (*n*); else the colour set is not permuted (a declared one is an
error that names the binding element that breaks the symmetry).

**Canonical form.**  For the rotations, the least image over all *n*;
for the full group, the values are ordered by a refinement of their
profiles (the tokens they occur in, with the other values replaced by their
class), and the least image is taken over the orderings of the classes
that remain, skipping a class whose values the state cannot tell apart.
Both are exact: two states get the same representative exactly when a
permutation of the group maps one to the other, and the number of
permutations fixing the state gives the orbit size.

**What it keeps.**  The permutations keep the transition instances, so
every formula over atoms that no permutation changes keeps its verdict
(see :mod:`analysis.reduce.formulas`); the integer bounds are kept, and the
multiset bounds are closed under the group (:func:`symmetric_boundedness`).
A path of the quotient is lifted to a real occurrence sequence by replaying
it on the net (:meth:`SymmetrySystem.lift`).

>>> import cpn
>>> from analysis import state_space
>>> from models.classic.philosophers import coloured
>>> ss = state_space(coloured(5), reduce="symmetry")
>>> ss.num_nodes, ss.reduction.info["full nodes"], state_space(coloured(5)).num_nodes
(18, 82, 82)
"""

from __future__ import annotations

import itertools
import math
from collections import Counter
from typing import Any

from cpn import MultiSet, State

from .errors import ReductionError

__all__ = ["SymmetrySystem", "symmetric_boundedness"]

_MAX_CANDIDATES = 100_000  # orderings tried for one state before giving up (never silently)


class _Group:
    """The permutations of one colour set: ``"full"`` (all) or ``"cyclic"`` (rotations)."""

    def __init__(self, cs: Any, kind: str) -> None:
        self.cs = cs
        self.kind = kind
        self.n = cs.size
        self.order = math.factorial(self.n) if kind == "full" else self.n

    def generators(self) -> list[list[int]]:
        n = self.n
        cycle = [(i + 1) % n for i in range(n)]
        if self.kind == "full" and n > 2:
            return [[1, 0] + list(range(2, n)), cycle]
        return [cycle]


class _Shape:
    """How the values of one place's colour set are made of permuted components."""

    def __init__(self, cs: Any, gindex: dict[int, int]) -> None:
        self.cs = cs
        self.leaves = _leaves(cs, gindex)
        self.groups = sorted({g for g, _ in self.leaves if g >= 0})
        self.flat: dict[Any, tuple] = {}
        self.unflat: dict[tuple, Any] = {}
        for v in cs.all():
            f = tuple(_flatten(v, cs, gindex))
            self.flat[v] = f
            self.unflat[f] = v
        self.kinds = tuple(g for g, _ in self.leaves)

    def apply(self, f: tuple, labels: list) -> tuple:
        return tuple(x if g < 0 or labels[g] is None else labels[g][x] for g, x in zip(self.kinds, f))


def _leaves(cs: Any, gindex: dict[int, int]) -> list[tuple[int, Any]]:
    g = gindex.get(id(cs))
    if g is not None:
        return [(g, cs)]
    comps = getattr(cs, "components", None)
    if comps is not None and getattr(cs, "kind", "") == "product":
        return [x for c in comps for x in _leaves(c, gindex)]
    base = getattr(cs, "base", None)
    if base is not None and getattr(cs, "kind", "") == "alias":
        return _leaves(base, gindex)
    return [(-1, cs)]


def _flatten(v: Any, cs: Any, gindex: dict[int, int]) -> list[int]:
    if id(cs) in gindex:
        return [cs.ordinal(v)]
    comps = getattr(cs, "components", None)
    if comps is not None and getattr(cs, "kind", "") == "product":
        return [x for c, w in zip(comps, v) for x in _flatten(w, c, gindex)]
    base = getattr(cs, "base", None)
    if base is not None and getattr(cs, "kind", "") == "alias":
        return _flatten(v, base, gindex)
    return [cs.ordinal(v)]


def _candidates(net: Any, names: Any) -> tuple[list[Any], bool]:
    """The candidate colour sets and whether they were declared (or named)."""
    found: dict[int, Any] = {}

    def walk(cs: Any) -> None:
        if id(cs) in found:
            return
        kind = getattr(cs, "kind", "")
        if kind in ("index", "enum"):
            found[id(cs)] = cs
        for c in getattr(cs, "components", None) or ():
            walk(c)
        if kind == "alias":
            walk(cs.base)

    for p in net.places:
        walk(p.colour_set)
    sets = [cs for cs in found.values() if cs.is_finite and cs.size > 1]
    if names is not None:
        names = [names] if isinstance(names, str) else list(names)
        by_name = {cs.name: cs for cs in sets}
        missing = [n for n in names if n not in by_name]
        if missing:
            raise ReductionError(f"Symmetry(colour_sets=...): net {net.name} has no finite enumeration or index "
                                 f"colour set named {', '.join(map(repr, missing))} on its places; it has "
                                 f"{', '.join(sorted(by_name)) or 'none'}")
        return [by_name[n] for n in names], True
    declared = [cs for cs in sets if getattr(cs, "symmetric", False)]
    if declared:
        return declared, True
    return sets, False


class SymmetrySystem:
    """A transition system whose successors are canonical orbit representatives.

    Parameters
    ----------
    system : transition system
        The net, or a :class:`~analysis.reduce.stubborn.StubbornSystem` over it.
    colour_sets : sequence of str, optional
        The colour sets to permute (by name); default: those declared
        symmetric, else every enumeration and index colour set (each checked).

    Attributes
    ----------
    groups : list
        The colour sets permuted and how (``"full"`` or ``"cyclic"``).
    rejected : dict
        Candidate colour sets left out, with the reason.
    """

    def __init__(self, system: Any, colour_sets: Any = None) -> None:
        net = getattr(system, "base", system)
        self.system = system
        self.net = net
        self.name = system.name
        self.places = system.places
        self.transitions = system.transitions
        self.is_timed = False
        if getattr(net, "is_timed", False):
            raise ReductionError(f"symmetry reduction cannot reduce net {net.name}: it is timed, and the check "
                                 f"of its symmetry runs on the unfolding, which has no timestamps")
        from cpn.unfold import NotUnfoldable, unfold

        try:
            u = unfold(net)
        except NotUnfoldable as e:
            raise ReductionError(f"symmetry reduction checks that net {net.name} is symmetric on its unfolding, "
                                 f"and it cannot be unfolded: {e}") from None
        self.unfolding = u  # the compiled quotient explores it (analysis.reduce.symmetry_compiled)
        cands, declared = _candidates(net, colour_sets)
        self.rejected: dict[str, str] = {}
        groups: list[_Group] = []
        for cs in cands:
            g = self._check(u, cs, groups)
            if isinstance(g, str):
                if declared:
                    raise ReductionError(f"colour set {cs.name} is declared symmetric, but net {net.name} is not "
                                         f"symmetric in it: {g}")
                self.rejected[cs.name] = g
            else:
                groups.append(g)
        if not groups:
            why = "; ".join(f"{k}: {v}" for k, v in self.rejected.items()) or "it has no finite enumeration or " \
                                                                               "index colour set on its places"
            raise ReductionError(f"symmetry reduction found no symmetry in net {net.name} ({why}); explore it "
                                 f"without reduce='symmetry'")
        self.groups = groups
        self.order = math.prod(g.order for g in groups)
        gindex = {id(g.cs): i for i, g in enumerate(groups)}
        self._gindex = gindex
        self.shapes: dict[int, _Shape] = {}
        for p in net.places:
            sh = _Shape(p.colour_set, gindex)
            if sh.groups:
                self.shapes[p.index] = sh
        self.permuted = frozenset(self.shapes)
        self._cache: dict[tuple, tuple] = {}
        self._orbits: dict[tuple, int] = {}
        s0 = system.initial_state
        m0, orbit = self.canonical(s0[0])
        if orbit != 1 or m0 != s0[0]:  # pragma: no cover - the check on the unfolding makes it invariant
            raise ReductionError(f"net {net.name}: the initial marking is not invariant under the symmetry")
        self.initial_state = s0

    # -- the check ------------------------------------------------------------------
    def _check(self, u: Any, cs: Any, others: list) -> Any:
        """The group of *cs* if the net is symmetric in it, else the reason."""
        net = self.net
        gindex = {id(cs): 0}
        slot = {(int(p), v): s for s, (p, v) in enumerate(zip(u.slot_place.tolist(), u.slot_value))}
        shapes = {}
        for p in net.places:
            sh = _Shape(p.colour_set, gindex)
            if sh.groups:
                shapes[p.index] = sh
        if not shapes:
            return "no place holds its values"
        sigs = [_signature(u, e) for e in range(u.num_transitions)]
        have = Counter(sigs)
        init = {s: int(c) for s, c in enumerate(u.initial.tolist()) if c}

        def result(kind: str) -> Any:
            g = _Group(cs, kind)
            for perm in g.generators():
                phi = _slot_map(u, slot, shapes, perm)
                if {phi[s]: c for s, c in init.items()} != init:
                    return "the permutation changes the initial marking"
                for e, sig in enumerate(sigs):
                    m = _map_signature(sig, phi)
                    if have.get(m, 0) != have[sig]:
                        be = u.labels[e]
                        return (f"the permutation {_cycle_text(cs, perm)} maps binding element {be} to one the net "
                                f"does not have")
            return g

        g = result("full")
        if isinstance(g, str):
            why = g
            g = result("cyclic")
            if isinstance(g, str):
                return why if cs.size > 2 else g
        return g

    # -- canonical forms -----------------------------------------------------------------
    def canonical(self, marking: tuple) -> tuple[tuple, int]:
        """The canonical representative of *marking*'s orbit and the orbit's size."""
        toks: dict[int, list] = {}
        for p, sh in self.shapes.items():
            m = marking[p]
            if m:
                fl = sh.flat
                toks[p] = [(fl[v], c) for v, c in m.items()]
        per_group: list[list] = []
        fixed_factor = 1
        for gi, g in enumerate(self.groups):
            if g.kind == "cyclic":
                n = g.n
                per_group.append([[(o - r) % n for o in range(n)] for r in range(n)])
            else:
                cands, factor = self._full_candidates(gi, g, toks)
                per_group.append(cands)
                fixed_factor *= factor
        total = math.prod(len(c) for c in per_group)
        if total > _MAX_CANDIDATES:
            raise ReductionError(f"symmetry reduction of net {self.name}: a state needs {total} orderings to be "
                                 f"made canonical (more than {_MAX_CANDIDATES}); explore without reduce='symmetry'")
        # the least image, place by place: candidates not least on a place are dropped
        shapes = self.shapes
        alive = [list(labels) for labels in itertools.product(*per_group)]
        best = []
        for p, ts in toks.items():
            apply = shapes[p].apply
            imgs = [tuple(sorted((apply(f, labels), c) for f, c in ts)) for labels in alive]
            least = min(imgs)
            if len(alive) > 1:
                alive = [labels for labels, img in zip(alive, imgs) if img == least]
            best.append((p, least))
        hits = len(alive)
        out = list(marking)
        for p, ts in best:
            un = shapes[p].unflat
            out[p] = MultiSet({un[f]: c for f, c in ts})
        return tuple(out), self.order // (hits * fixed_factor)

    def _full_candidates(self, gi: int, g: _Group, toks: dict) -> tuple[list, int]:
        """Orderings (old ordinal -> label) of the values of full group *gi* that
        respect the refined classes, and the number of permutations fixing the state
        that they leave out (classes whose values the state cannot tell apart)."""
        n = g.n
        shapes = self.shapes
        occurs: list[list] = [[] for _ in range(n)]   # value -> (place, flat, count) it occurs in
        for p, ts in toks.items():
            kinds = shapes[p].kinds
            pos = [i for i, k in enumerate(kinds) if k == gi]
            if not pos:
                continue
            for f, c in ts:
                for a in {f[i] for i in pos}:
                    occurs[a].append((p, f, c))
        cell = [0] * n
        ncells = 1
        while True:
            keys = []
            for a in range(n):
                sig = []
                for p, f, c in occurs[a]:
                    kinds = shapes[p].kinds
                    sig.append((p, tuple(x if k < 0 else (-2 if k != gi else (-1 if x == a else cell[x]))
                                         for k, x in zip(kinds, f)), c))
                sig.sort()
                keys.append((cell[a], tuple(sig)))
            order = sorted(set(keys))
            rank = {k: i for i, k in enumerate(order)}
            new = [rank[k] for k in keys]
            cell = new
            if len(order) == ncells:
                break
            ncells = len(order)
        members: list[list[int]] = [[] for _ in range(ncells)]
        for a in range(n):
            members[cell[a]].append(a)
        base = [None] * len(self.groups)
        ident = self._image(toks, base)
        choices: list[list[tuple]] = []
        factor = 1
        for ms in members:
            if len(ms) > 1 and self._interchangeable(gi, n, ms, toks, ident):
                factor *= math.factorial(len(ms))
                choices.append([tuple(ms)])
            else:
                choices.append(list(itertools.permutations(ms)) if len(ms) > 1 else [tuple(ms)])
        total = math.prod(len(c) for c in choices)
        if total > _MAX_CANDIDATES:
            raise ReductionError(f"symmetry reduction of net {self.name}: a state needs {total} orderings of colour "
                                 f"set {g.cs.name} to be made canonical (more than {_MAX_CANDIDATES}); explore "
                                 f"without reduce='symmetry'")
        out = []
        for combo in itertools.product(*choices):
            lab = [0] * n
            k = 0
            for ms in combo:
                for a in ms:
                    lab[a] = k
                    k += 1
            out.append(lab)
        return out, factor

    def _image(self, toks: dict, labels: list) -> tuple:
        shapes = self.shapes
        return tuple((p, tuple(sorted((shapes[p].apply(f, labels), c) for f, c in ts))) for p, ts in toks.items())

    def _interchangeable(self, gi: int, n: int, ms: list[int], toks: dict, ident: tuple) -> bool:
        """Whether every transposition (ms[0] x) fixes the state (then any order of *ms* gives one image)."""
        labels: list = [None] * len(self.groups)
        for x in ms[1:]:
            t = list(range(n))
            t[ms[0]], t[x] = x, ms[0]
            labels[gi] = t
            if self._image(toks, labels) != ident:
                return False
        return True

    def canonical_state(self, state: State) -> State:
        m, _ = self.canonical(state[0])
        return State(m, state[1]) if m != state[0] else state

    # -- the protocol -----------------------------------------------------------------
    def successor_keys(self, marking: tuple, key: tuple, store: Any, condense: bool = False) -> list:
        out = self.system.successor_keys(marking, key, store, condense)
        node = store.node
        cache, orbits = self._cache, self._orbits
        res = []
        for be, k2 in out:
            if node(k2) is None:  # stored keys are canonical
                c = cache.get(k2)
                if c is None:
                    m, orbit = self.canonical(store.marking(k2))
                    c = store.key(State(m, k2[-1]), add=True)
                    orbits[c] = orbit
                    if len(cache) > 1 << 20:
                        cache.clear()
                    cache[k2] = c
                k2 = c
            res.append((be, k2))
        return res

    def successors(self, state: State) -> list:
        return [(be, self.canonical_state(s)) for be, s in self.system.successors(state)]

    def condense(self, state: State) -> State:
        return state

    def encode(self, state: State) -> bytes:
        return self.net.encode(state)

    # -- figures ------------------------------------------------------------------------
    def orbit_size(self, ss: Any, n: int) -> int:
        """The size of the orbit of node *n* of the quotient *ss*."""
        key = ss.key(n)
        o = self._orbits.get(key)
        if o is None:
            o = self._orbits[key] = self.canonical(ss.state(n)[0])[1]
        return o

    def figures(self, ss: Any) -> dict[str, Any]:
        nodes = arcs = dead = 0
        starts = ss.arc_starts() if hasattr(ss, "arc_starts") else None
        dead_set = set(ss.dead_markings())
        for n in range(1, ss.num_nodes + 1):
            o = self.orbit_size(ss, n)
            nodes += o
            if starts is not None and n < len(starts):
                arcs += o * ss.out_degree(n)
            if n in dead_set:
                dead += o
        out = {"full nodes": nodes, "full arcs": arcs, "full dead markings": dead}
        if ss.status != "Full":
            out["note"] = "a Partial quotient: the full counts are those of the orbits found"
        return out

    def describe(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "symmetry group": ", ".join(
                f"{g.cs.name}: {'all ' + str(g.order) + ' permutations' if g.kind == 'full' else str(g.n) + ' rotations'}"
                for g in self.groups),
            "group order": self.order,
            "permuted places": self.permuted,
        }
        if self.rejected:
            out["not symmetric"] = "; ".join(f"{k} ({v})" for k, v in self.rejected.items())
        return out

    # -- counterexamples ----------------------------------------------------------------
    def lift(self, start: State, targets: list[State], hints: list[Any] = ()) -> tuple[list, list[State]]:
        """A real occurrence sequence from *start* through states in the orbits of
        *targets* (representatives of their orbits: this system's canonical ones,
        or the compiled backend's least packed rows), one step each; returns the
        binding elements and the states reached."""
        net = self.net
        s = start
        path, states = [], []
        for i, t in enumerate(targets):
            t = self.canonical_state(t)  # orbits compared by this system's canonical form
            hint = hints[i] if i < len(hints) else None
            choice = None
            for be, s2 in net.successors(s):
                if self.canonical_state(s2) == t:
                    if choice is None or (hint is not None and be[0] is hint[0] and choice[0][0] is not hint[0]):
                        choice = (be, s2)
                    if hint is None or be == hint:
                        break
            if choice is None:  # pragma: no cover - the quotient's arcs are images of real arcs
                raise ReductionError(f"symmetry: cannot lift step {i + 1} of a path of the quotient of {net.name}")
            path.append(choice[0])
            states.append(choice[1])
            s = choice[1]
        return path, states


def _signature(u: Any, e: int) -> tuple:
    a, b = int(u.pre_ptr[e]), int(u.pre_ptr[e + 1])
    pre = tuple(sorted(zip(u.pre_slot[a:b].tolist(), u.pre_count[a:b].tolist())))
    a, b = int(u.eff_ptr[e]), int(u.eff_ptr[e + 1])
    eff = tuple(sorted(zip(u.eff_slot[a:b].tolist(), u.eff_delta[a:b].tolist())))
    a, b = int(u.inh_ptr[e]), int(u.inh_ptr[e + 1])
    inh = tuple(sorted((tuple(range(int(lo), int(hi))), int(w)) for lo, hi, w in
                       zip(u.inh_lo[a:b], u.inh_hi[a:b], u.inh_weight[a:b])))
    a, b = int(u.rst_ptr[e]), int(u.rst_ptr[e + 1])
    rst = tuple(sorted({s for lo, hi in zip(u.rst_lo[a:b].tolist(), u.rst_hi[a:b].tolist()) for s in range(lo, hi)}))
    return (u.labels[e][0].index, pre, eff, inh, rst)


def _map_signature(sig: tuple, phi: list[int]) -> tuple:
    t, pre, eff, inh, rst = sig
    return (t, tuple(sorted((phi[s], c) for s, c in pre)), tuple(sorted((phi[s], c) for s, c in eff)),
            tuple(sorted((tuple(sorted(phi[s] for s in r)), w) for r, w in inh)), tuple(sorted(phi[s] for s in rst)))


def _slot_map(u: Any, slot: dict, shapes: dict, perm: list[int]) -> list[int]:
    out = []
    for s, (p, v) in enumerate(zip(u.slot_place.tolist(), u.slot_value)):
        sh = shapes.get(p)
        if sh is None:
            out.append(s)
            continue
        out.append(slot[(p, sh.unflat[sh.apply(sh.flat[v], [perm])])])
    return out


def _cycle_text(cs: Any, perm: list[int]) -> str:
    vals = cs.all()
    return "{" + ", ".join(f"{cs.show(vals[i])} -> {cs.show(vals[j])}" for i, j in enumerate(perm) if i != j) + "}"


def symmetric_boundedness(ss: Any, b: Any) -> Any:
    """The boundedness section *b* of quotient *ss*, with its multiset bounds
    closed under the symmetry (the full state space's): a value's best upper
    (lower) bound is the largest (least) over the values the group maps it to."""
    from ..report.sections import Boundedness, _text

    sym: SymmetrySystem = ss.symmetry
    net = ss.net
    upper, lower = dict(b.upper_multiset), dict(b.lower_multiset)
    for p, sh in sym.shapes.items():
        name = net.places[p].name
        classes = _value_classes(sym, sh)
        up, lo = upper[name], lower[name]
        u2, l2 = {}, {}
        for cls in classes:
            hi = max(up[v] for v in cls)
            mn = min(lo[v] for v in cls)
            for v in cls:
                if hi:
                    u2[v] = hi
                if mn:
                    l2[v] = mn
        upper[name], lower[name] = MultiSet(u2), MultiSet(l2)
    cs = {p.name: p.colour_set for p in net.places}
    return Boundedness(b.integer, upper, lower, b.max_tokens_in_place, b.max_tokens_per_marking,
                       {k: _text(upper[k], cs[k]) for k in upper}, {k: _text(lower[k], cs[k]) for k in lower})


def _value_classes(sym: SymmetrySystem, sh: _Shape) -> list[list]:
    """The orbits of the group on the values of a place's colour set (union-find over the generators)."""
    vals = list(sh.flat)
    parent = {v: v for v in vals}

    def find(v: Any) -> Any:
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    for gi, g in enumerate(sym.groups):
        for perm in g.generators():
            labels: list = [None] * len(sym.groups)
            labels[gi] = perm
            for v in vals:
                w = sh.unflat[sh.apply(sh.flat[v], labels)]
                a, c = find(v), find(w)
                if a != c:
                    parent[a] = c
    out: dict[Any, list] = {}
    for v in vals:
        out.setdefault(find(v), []).append(v)
    return list(out.values())
