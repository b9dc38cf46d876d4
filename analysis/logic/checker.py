"""The CTL model checker: labelling of a state space's nodes bottom-up over the formula, and
the witness or counterexample path that explains a verdict.

:func:`analysis.logic.ctl.check` is the way in; :class:`ModelChecker` keeps the arrays of one
state space (:class:`_Graph`, built once per state space) and the satisfaction sets of the
subformulas checked on it."""

# Long by design: the checker is one class over one state space's arrays: labelling (sat) and explanation (paths) of each operator belong together, operator by operator.

from __future__ import annotations

import difflib
import inspect
import weakref
from collections import deque
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np


from .results import CTLResult, Decision, _Evidence
from .formulas import (
    AF,
    AG,
    AU,
    AX,
    EF,
    EG,
    EU,
    EX,
    TRUE,
    And,
    ArcAnd,
    ArcFormula,
    ArcNot,
    ArcOr,
    ArcPredicate,
    ArcTrue,
    Arith,
    Compare,
    Const,
    Count,
    CTLError,
    CTLNameError,
    Dead,
    Enabled,
    Formula,
    Implies,
    Initial,
    Lit,
    Marked,
    Named,
    Not,
    Occurs,
    Or,
    Predicate,
    Quantified,
    Ref,
    Tokens,
    VarInt,
    as_formula,
    has_placeholder,
    matches,
    substitute,
)

__all__ = ['ModelChecker']


# --------------------------------------------------------------------------- the graph
class _Graph:
    """Compact arrays of a state space, 1-based nodes (index 0 unused)."""

    def __init__(self, ss: Any) -> None:
        self.ss = ss
        n = self.n = ss.num_nodes
        if hasattr(ss, "arc_sources"):
            src = np.asarray(ss.arc_sources(), dtype=np.int64)
            dst = np.asarray(ss.arc_targets(), dtype=np.int64)
            eids = np.asarray(ss.arc_element_ids(), dtype=np.int64)
            elements = list(ss.elements)
        else:  # any object with the documented StateSpace API
            triples = [ss.arc(a) for a in range(1, ss.num_arcs + 1)]
            src = np.array([t[0] for t in triples], dtype=np.int64)
            dst = np.array([t[1] for t in triples], dtype=np.int64)
            ids: dict[Any, int] = {}
            elements = []
            eid = []
            for t in triples:
                k = ids.get(t[2])
                if k is None:
                    k = ids[t[2]] = len(elements)
                    elements.append(t[2])
                eid.append(k)
            eids = np.array(eid, dtype=np.int64)
        self.src, self.dst, self.eids, self.elements = src, dst, eids, elements
        self.m = len(src)
        self.outdeg = np.bincount(src, minlength=n + 1)[: n + 1] if self.m else np.zeros(n + 1, dtype=np.int64)
        if hasattr(ss, "in_index"):  # a StateSpace: its indexes, built once
            self.out_order = range(self.m)  # arcs are stored by source node
            self.out_starts = ss.arc_starts()
            self.in_starts, self.in_order = ss.in_index()
        else:
            order = np.argsort(src, kind="stable")
            self.out_order = order.tolist()
            self.out_starts = np.searchsorted(src[order], np.arange(n + 2)).tolist()
            iorder = np.argsort(dst, kind="stable")
            self.in_order = iorder.tolist()
            self.in_starts = np.searchsorted(dst[iorder], np.arange(n + 2)).tolist()
        self.src_l = src.tolist()
        self.dst_l = dst.tolist()
        if hasattr(ss, "is_expanded"):
            exp = np.zeros(n + 1, dtype=bool)
            k = getattr(ss, "num_expanded", None)
            if k is not None:
                exp[1 : k + 1] = True
            else:
                exp[1:] = [ss.is_expanded(i) for i in range(1, n + 1)]
        else:
            exp = np.ones(n + 1, dtype=bool)
            exp[0] = False
        self.expanded = exp
        self.partial = getattr(ss, "status", "Full") != "Full"
        self.trans = np.array([be.transition.index for be in elements], dtype=np.int64)[eids] if self.m else \
            np.zeros(0, dtype=np.int64)
        self.atoms: dict[Any, np.ndarray] = {}

    def out(self, v: int) -> list[int]:
        return self.out_order[self.out_starts[v]:self.out_starts[v + 1]]

    def inc(self, v: int) -> list[int]:
        return self.in_order[self.in_starts[v]:self.in_starts[v + 1]]

    def nodes_array(self) -> np.ndarray:
        return np.zeros(self.n + 1, dtype=bool)


_GRAPHS: "weakref.WeakKeyDictionary[Any, _Graph]" = weakref.WeakKeyDictionary()


def _graph(ss: Any) -> _Graph:
    if hasattr(ss, "derived"):  # a StateSpace keeps it (built once)
        return ss.derived("ctl graph", _Graph)  # type: ignore[no-any-return]
    try:
        g = _GRAPHS.get(ss)
    except TypeError:
        return _Graph(ss)
    if g is None or g.n != ss.num_nodes or g.m != ss.num_arcs:
        g = _Graph(ss)
        try:
            _GRAPHS[ss] = g
        except TypeError:  # pragma: no cover - not weak-referenceable
            pass
    return g


# --------------------------------------------------------------------------- checker
class ModelChecker:
    """Evaluates formulas over one state space.

    Graph arrays and atomic propositions are cached per state space, so
    checking many formulas is cheap.  ``predicates`` gives the meaning of
    identifiers used in formula texts (``"AG safe"``): each value is a
    formula, a formula text, or a node predicate callable.
    """

    def __init__(self, ss: Any, predicates: Mapping[str, Any] | None = None,
                 domains: Mapping[str, Any] | None = None) -> None:
        self.ss = ss
        self.net = ss.net
        self.g = _graph(ss)
        self.predicates = dict(predicates or {})
        self.domains = dict(domains or {})
        self._instances_memo: dict[Any, list[tuple[dict[str, Any], Formula]]] = {}
        self._decided: list[Decision] = []
        self._memo: dict[Any, np.ndarray] = {}
        self._next: dict[Any, list[int]] = {}  # EU: per node the arc to follow towards the goal
        self._resolving: set[str] = set()
        self._context: Any = None

    # public -----------------------------------------------------------------
    def check(self, formula: Any, node: int = 1, name: str | None = None) -> CTLResult:
        f = as_formula(formula)
        if getattr(self.ss, "reduction", None) is not None:  # refuse what the reduction does not preserve
            self.ss.reduction.require_formula(self.ss, f, self.predicates, node)
        self._context = f
        g = self.g
        if not (isinstance(node, int) and 1 <= node <= g.n):
            raise CTLError(f"no node {node!r} in this state space; nodes are 1..{g.n}")
        sat = self.sat(f)
        holds = bool(sat[node])
        self._decided = []
        ev = self.explain(f, node, holds)
        res = CTLResult(f, holds, node, partial=g.partial, name=name, decisions=list(self._decided),
                        _sat=sat, _ss=self.ss)
        if ev is not None:
            res.kind = "witness" if holds else "counterexample"
            nodes = [node]
            for a in ev.arcs:
                nodes.append(g.dst_l[a])
            res.nodes = nodes
            els = g.elements
            eids = g.eids
            res.path = [els[int(eids[a])] for a in ev.arcs]
            res.loop = ev.loop
            lift = getattr(self.ss, "lift_path", None)
            if lift is not None and res.path:  # a symmetry quotient: a real occurrence sequence
                qn, qloop = res.nodes, res.loop
                res.path, res.loop = lift(node, qn[1:], res.path, qloop)
                if qloop is not None:
                    cyc = len(qn) - 1 - qloop
                    res.nodes = qn[:qloop + 1] + [qn[qloop + 1 + (i % cyc)] for i in range(len(res.path) - qloop)]
        else:
            res.nodes = [node]
        return res

    def sat(self, f: Formula) -> np.ndarray:
        """Boolean array indexed by node (index 0 unused): where *f* holds."""
        try:
            key: Any = f
            hit = self._memo.get(key)
        except TypeError:  # unhashable literal inside
            key = id(f)
            hit = self._memo.get(key)
        if hit is not None:
            return hit
        r = self._eval(f)
        r[0] = False
        r.flags.writeable = False
        self._memo[key] = r
        return r

    # evaluation ----------------------------------------------------------------
    def _eval(self, f: Formula) -> np.ndarray:
        g = self.g
        if isinstance(f, Const):
            r = np.full(g.n + 1, f.value, dtype=bool)
            return r
        if isinstance(f, Not):
            return ~self.sat(f.sub)
        if isinstance(f, And):
            return self.sat(f.left) & self.sat(f.right)
        if isinstance(f, Or):
            return self.sat(f.left) | self.sat(f.right)
        if isinstance(f, Implies):
            return ~self.sat(f.left) | self.sat(f.right)
        if isinstance(f, EX):
            ok = self.sat(f.sub)[g.dst] & self._arcs_sat(f.via)
            r = g.nodes_array()
            r[g.src[ok]] = True
            return r
        if isinstance(f, AX):
            bad = ~self.sat(f.sub)[g.dst] & self._arcs_sat(f.via)
            r = np.ones(g.n + 1, dtype=bool)
            r[g.src[bad]] = False
            return r
        if isinstance(f, EF):
            return self._eu(TRUE, f.sub).copy()
        if isinstance(f, EU):
            return self._eu(f.left, f.right).copy()
        if isinstance(f, AG):
            return ~self._eu(TRUE, Not(f.sub))
        if isinstance(f, AF):
            return self._au(TRUE, f.sub)
        if isinstance(f, AU):
            return self._au(f.left, f.right)
        if isinstance(f, EG):
            return self._eg(f.sub).copy()
        if isinstance(f, Quantified):
            insts = self._instances(f)
            r = np.full(g.n + 1, f.kind == "forall", dtype=bool)
            for _, inst in insts:
                if f.kind == "forall":
                    r &= self.sat(inst)
                else:
                    r |= self.sat(inst)
            return r
        return self._atom(f).copy()

    # quantifiers --------------------------------------------------------------------
    def _instances(self, f: Quantified) -> list[tuple[dict[str, Any], Formula]]:
        """``(values, body with the values put in)`` for every value of the domain, in its order."""
        try:
            hit = self._instances_memo.get(f)
        except TypeError:
            hit = None
        if hit is not None:
            return hit
        out = []
        for v in self._domain(f):
            env = f.bind(v)
            out.append((env, substitute(f.body, env)))
        try:
            self._instances_memo[f] = out
        except TypeError:
            pass
        return out

    def _domain(self, f: Quantified) -> tuple:
        d = f.domain
        if not isinstance(d, str):
            return tuple(d)
        where = f"CTL formula {_text(self._context or f)}: {f.kind} {f.binder()} in {d}"
        if d in self.domains:
            given = self.domains[d]
            if hasattr(given, "is_finite") and callable(getattr(given, "all", None)):
                if not _finite(given):
                    raise CTLError(f"{where}: colour set {d} is not finite; give a finite colour set or the values")
                return tuple(given.all())
            return tuple(given)
        found = _colour_sets(self.net)
        cs = found.get(d)
        if cs is None:
            near = difflib.get_close_matches(d, list(found) + list(self.domains), n=5, cutoff=0.5)
            hint = f"; did you mean {', '.join(near)}?" if near else ""
            known = ", ".join(sorted(k for k, c in found.items() if _finite(c))) or "none"
            raise CTLNameError(
                f"{where}: no colour set {d!r} in net {self.net.name} nor in the domains given to check{hint} "
                f"(finite colour sets of the net: {known}; or write the values: {f.kind} {f.binder()} in {{v1, v2}}: ...)"
            )
        if not _finite(cs):
            raise CTLError(
                f"{where}: colour set {_describe(cs)} is not finite, so it cannot be quantified over; "
                f"use a finite colour set, pass domains={{{d!r}: [...]}} to check, or write the values "
                f"({f.kind} {f.binder()} in {{v1, v2, ...}}: ...)"
            )
        return tuple(cs.all())

    def _eu(self, a: Formula, b: Formula) -> np.ndarray:
        """E[a U b] by backward breadth-first search from the b-nodes; records
        for each node the arc that starts a shortest path to a b-node."""
        key = ("EU", a, b)
        hit = self._memo.get(key)
        if hit is not None:
            return hit
        g = self.g
        sa = self.sat(a).tolist()
        res = self.sat(b).tolist()
        nxt = [-1] * (g.n + 1)
        queue = deque(i for i in range(1, g.n + 1) if res[i])
        src, in_order, in_starts = g.src_l, g.in_order, g.in_starts
        while queue:
            v = queue.popleft()
            for pos in in_order[in_starts[v]:in_starts[v + 1]]:
                u = src[pos]
                if not res[u] and sa[u]:
                    res[u] = True
                    nxt[u] = pos
                    queue.append(u)
        r = np.array(res, dtype=bool)
        r[0] = False
        r.flags.writeable = False
        self._memo[key] = r
        self._next[key] = nxt
        return r

    def _au(self, a: Formula, b: Formula) -> np.ndarray:
        """A[a U b] on maximal paths: a node holds if b does, or if a does, it has
        a successor and every arc leads to a node that holds (counting arcs)."""
        g = self.g
        sa = self.sat(a).tolist()
        res = self.sat(b).tolist()
        outdeg = g.outdeg.tolist()
        left = list(outdeg)
        queue = deque(i for i in range(1, g.n + 1) if res[i])
        src, in_order, in_starts = g.src_l, g.in_order, g.in_starts
        while queue:
            v = queue.popleft()
            for pos in in_order[in_starts[v]:in_starts[v + 1]]:
                u = src[pos]
                if res[u]:
                    continue
                left[u] -= 1
                if left[u] == 0 and sa[u] and outdeg[u] > 0:
                    res[u] = True
                    queue.append(u)
        return np.array(res, dtype=bool)

    def _eg(self, a: Formula) -> np.ndarray:
        """EG a on maximal paths: the greatest set of a-nodes each of which is a
        dead end or has an arc into the set (prune nodes that lose all such arcs)."""
        key = ("EG", a)
        hit = self._memo.get(key)
        if hit is not None:
            return hit
        g = self.g
        alive_np = self.sat(a).copy()
        if g.m:
            inside = np.bincount(g.src[alive_np[g.dst]], minlength=g.n + 1)[: g.n + 1]
        else:
            inside = np.zeros(g.n + 1, dtype=np.int64)
        alive = alive_np.tolist()
        left = inside.tolist()
        outdeg = g.outdeg.tolist()
        queue = deque(i for i in range(1, g.n + 1) if alive[i] and left[i] == 0 and outdeg[i] > 0)
        for i in queue:
            alive[i] = False
        src, in_order, in_starts = g.src_l, g.in_order, g.in_starts
        while queue:
            v = queue.popleft()
            for pos in in_order[in_starts[v]:in_starts[v + 1]]:
                u = src[pos]
                if alive[u]:
                    left[u] -= 1
                    if left[u] == 0:
                        alive[u] = False
                        queue.append(u)
        r = np.array(alive, dtype=bool)
        r.flags.writeable = False
        self._memo[key] = r
        return r

    # atoms ------------------------------------------------------------------------
    def _atom(self, f: Formula) -> np.ndarray:
        g = self.g
        if isinstance(f, Dead):
            return (g.outdeg == 0) & g.expanded
        if isinstance(f, Initial):
            r = g.nodes_array()
            if g.n:
                r[1] = True
            return r
        if isinstance(f, Marked):
            return self._tokens(self._place(f.place, f)) > 0
        if isinstance(f, Enabled):
            ts = self._transitions(f.transition, f)
            r = g.nodes_array()
            r[g.src[np.isin(g.trans, ts)]] = True
            return r
        if isinstance(f, Compare):
            left, right = self._int(f.left, f), self._int(f.right, f)
            op = f.op
            if op == "=":
                return left == right
            if op == "!=":
                return left != right
            if op == "<":
                return left < right
            if op == "<=":
                return left <= right
            if op == ">":
                return left > right
            return left >= right
        if isinstance(f, Predicate):
            return self._node_predicate(f.fn, f.text())
        if isinstance(f, Named):
            return self._named(f)
        raise CTLError(f"cannot evaluate {f!r} of type {type(f).__name__} as a CTL formula")

    def _named(self, f: Named) -> np.ndarray:
        if f.name not in self.predicates:
            near = difflib.get_close_matches(f.name, list(self.predicates), n=5, cutoff=0.5)
            hint = f"; did you mean {', '.join(near)}?" if near else ""
            known = ", ".join(sorted(self.predicates)) or "none given"
            raise CTLNameError(
                f"unknown predicate {f.name!r} in a CTL formula{hint} (pass predicates={{{f.name!r}: ...}} to "
                f"check; known predicates: {known}; built-ins: dead, initial, marked, enabled, tokens, count, occurs)"
            )
        if f.name in self._resolving:
            raise CTLError(f"predicate {f.name!r} is defined in terms of itself")
        self._resolving.add(f.name)
        try:
            return self.sat(as_formula(self.predicates[f.name])).copy()
        finally:
            self._resolving.discard(f.name)

    def _node_predicate(self, fn: Callable, name: str) -> np.ndarray:
        g = self.g
        ss = self.ss
        two = _arity(fn) >= 2
        r = g.nodes_array()
        try:
            if two:
                for n in range(1, g.n + 1):
                    r[n] = bool(fn(ss, n))
            else:
                for n in range(1, g.n + 1):
                    r[n] = bool(fn(ss.state(n)))
        except CTLError:
            raise
        except Exception as e:
            raise CTLError(f"node predicate {name} failed in node {n}: {type(e).__name__}: {e}") from e
        return r

    def _int(self, e: Any, f: Formula) -> np.ndarray:
        if isinstance(e, Lit):
            return np.full(self.g.n + 1, e.value, dtype=np.int64)
        if isinstance(e, Tokens):
            return self._tokens(self._place(e.place, f))
        if isinstance(e, VarInt):
            raise CTLError(f"CTL formula {_text(self._context or f)}: {e.name} is not bound by a forall or exists")
        if isinstance(e, Count):
            i = self._place(e.place, f)
            key = ("count", i, e.value)
            try:
                hit = self.g.atoms.get(key)
            except TypeError:
                key, hit = None, None
            if hit is None:
                ss = self.ss
                v = e.value
                hit = np.zeros(self.g.n + 1, dtype=np.int64)
                if has_placeholder(v, (Ref,)):
                    raise CTLError(f"CTL formula {_text(self._context or f)}: {e.text()} uses a variable that no "
                                   f"forall or exists binds")
                if has_placeholder(v):
                    hit[1:] = [sum(k for w, k in ss.state(n).marking[i].items() if matches(v, w))
                               for n in range(1, self.g.n + 1)]
                else:
                    hit[1:] = [ss.state(n).marking[i].count(v) for n in range(1, self.g.n + 1)]
                if key is not None:
                    self.g.atoms[key] = hit
            return hit
        if isinstance(e, Arith):
            lft, rgt = self._int(e.left, f), self._int(e.right, f)
            return lft + rgt if e.op == "+" else lft - rgt
        raise CTLError(f"cannot evaluate {e!r} as an integer expression")

    def _tokens(self, i: int) -> np.ndarray:
        key = ("tokens", i)
        hit = self.g.atoms.get(key)
        if hit is None:
            ss = self.ss
            hit = np.zeros(self.g.n + 1, dtype=np.int64)
            hit[1:] = [len(ss.state(n).marking[i]) for n in range(1, self.g.n + 1)]
            self.g.atoms[key] = hit
        return hit

    def _arcs_sat(self, a: ArcFormula | None) -> np.ndarray:
        g = self.g
        if a is None or isinstance(a, ArcTrue):
            return np.ones(g.m, dtype=bool)
        if isinstance(a, ArcNot):
            return ~self._arcs_sat(a.sub)
        if isinstance(a, ArcAnd):
            return self._arcs_sat(a.left) & self._arcs_sat(a.right)
        if isinstance(a, ArcOr):
            return self._arcs_sat(a.left) | self._arcs_sat(a.right)
        if isinstance(a, Occurs):
            ts = self._transitions(a.transition, a)
            mask = np.isin(g.trans, ts)
            if a.binding:
                for t in ts:
                    var_names = self.net.transitions[t].variables
                    unknown = [k for k, _ in a.binding if k not in var_names]
                    if unknown:
                        raise CTLNameError(
                            f"CTL formula {_text(self._context or a)}: transition {self.net.transitions[t].name} has no "
                            f"variable {unknown[0]!r}; its variables are {list(var_names)}"
                        )
                want = dict(a.binding)
                if has_placeholder(tuple(want.values()), (Ref,)):
                    raise CTLError(f"CTL formula {_text(self._context or a)}: {a.text()} uses a variable that no "
                                   f"forall or exists binds")
                per_el = np.array([
                    be.transition.index in ts and all(be.binding.get(k) == v for k, v in want.items())
                    for be in g.elements
                ], dtype=bool)
                mask &= per_el[g.eids] if g.m else mask
            return mask
        if isinstance(a, ArcPredicate):
            fn = a.fn
            name = a.text()
            try:
                if _arity(fn) >= 2:
                    return np.array([bool(fn(self.ss, p + 1)) for p in range(g.m)], dtype=bool)
                per_el = np.array([bool(fn(be)) for be in g.elements], dtype=bool)
            except CTLError:
                raise
            except Exception as e:
                raise CTLError(f"arc predicate {name} failed: {type(e).__name__}: {e}") from e
            return per_el[g.eids] if g.m else np.zeros(0, dtype=bool)
        raise CTLError(f"cannot evaluate {a!r} of type {type(a).__name__} as an arc formula")

    # names -------------------------------------------------------------------------
    def _place(self, name: str, f: Any) -> int:
        net = self.net
        try:
            return net.place_index(name)
        except KeyError as e:
            if "ambiguous" in str(e):
                raise CTLNameError(f"CTL formula {_text(self._context or f)}: {e}") from None
            cands: list[str] = []
            for p in net.places:
                cands.append(p.name)
                cands.extend(m for m in p.members if m != p.name)
            near = difflib.get_close_matches(name, cands, n=5, cutoff=0.4)
            if not near:
                bare = {c.split("'", 1)[-1].rsplit(" ", 1)[0]: c for c in cands}
                near = [bare[b] for b in difflib.get_close_matches(name, list(bare), n=5, cutoff=0.4)]
            hint = f"; did you mean: {', '.join(_dq(x) for x in near)}?" if near else ""
            shown = ", ".join(p.name for p in net.places[:20]) + (" ..." if len(net.places) > 20 else "")
            raise CTLNameError(
                f"CTL formula {_text(self._context or f)}: net {net.name} has no place {name!r}{hint} (place instances: {shown})"
            ) from None

    def _transitions(self, name: str, f: Any) -> list[int]:
        net = self.net
        out = [t.index for t in net.transitions
               if name in (t.name, t.label, t.label.split("'", 1)[-1])]
        if out:
            return out
        try:
            return [net.transition(name).index]
        except KeyError:
            pass
        cands = [t.name for t in net.transitions]
        near = difflib.get_close_matches(name, cands, n=5, cutoff=0.4)
        if not near:
            bare = {c.split("'", 1)[-1].rsplit(" ", 1)[0]: c for c in cands}
            near = [bare[b] for b in difflib.get_close_matches(name, list(bare), n=5, cutoff=0.4)]
        hint = f"; did you mean: {', '.join(_dq(x) for x in near)}?" if near else ""
        shown = ", ".join(cands[:20]) + (" ..." if len(cands) > 20 else "")
        raise CTLNameError(
            f"CTL formula {_text(self._context or f)}: net {net.name} has no transition {name!r}{hint} (transition instances: {shown})"
        )

    # explanations ------------------------------------------------------------------
    def explain(self, f: Formula, v: int, want: bool) -> _Evidence | None:
        """A path from node *v* showing that *f* evaluates to *want* there, or
        ``None`` when no single path does (universal claims, atoms)."""
        g = self.g
        if isinstance(f, Not):
            return self.explain(f.sub, v, not want)
        if isinstance(f, (And, Or)):
            if want == isinstance(f, Or):  # one side decides: explain it
                for sub in (f.left, f.right):
                    if bool(self.sat(sub)[v]) == want:
                        return self.explain(sub, v, want)
                return None  # pragma: no cover - guaranteed by the evaluation
            # both sides matter: a path explains it only when one side needs none
            left, right = self.explain(f.left, v, want), self.explain(f.right, v, want)
            if left is not None and right is not None:
                return None
            return left if left is not None else right
        if isinstance(f, Implies):
            if want:
                if self.sat(f.right)[v]:
                    return self.explain(f.right, v, True)
                return self.explain(f.left, v, False)
            return self.explain(f.right, v, False)
        if isinstance(f, (EX, AX)):
            if want != isinstance(f, EX):
                return None
            sub = self.sat(f.sub)
            via = self._arcs_sat(f.via)
            for pos in g.out(v):
                if via[pos] and bool(sub[g.dst_l[pos]]) == want:
                    return self._then([pos], f.sub, want)
            return None  # pragma: no cover - guaranteed by the evaluation
        if isinstance(f, (EF, EU)) and want:
            a, b = (TRUE, f.sub) if isinstance(f, EF) else (f.left, f.right)
            return self._towards(("EU", a, b), v, b, True)
        if isinstance(f, AG) and not want:
            return self._towards(("EU", TRUE, Not(f.sub)), v, f.sub, False)
        if isinstance(f, EG) and want:
            return self._lasso(self._eg(f.sub), v)
        if isinstance(f, AF) and not want:
            return self._lasso(self._eg(Not(f.sub)), v)
        if isinstance(f, Quantified):
            if want == (f.kind == "forall"):
                return None  # every instance agrees: no single path explains it
            for env, inst in self._instances(f):
                if bool(self.sat(inst)[v]) == want:
                    self._decided.append(Decision(f, env, inst, v, want))
                    return self.explain(inst, v, want)
            return None  # pragma: no cover - guaranteed by the evaluation
        if isinstance(f, AU) and not want:
            nb = Not(f.right)
            bad = And(Not(f.left), nb)
            if self._eu(nb, bad)[v]:
                return self._towards(("EU", nb, bad), v, bad, True)
            return self._lasso(self._eg(nb), v)
        return None

    def _then(self, arcs: list[int], sub: Formula, want: bool) -> _Evidence:
        end = self.g.dst_l[arcs[-1]] if arcs else None
        rest = self.explain(sub, end, want) if end is not None else None
        if rest is None:
            return _Evidence(arcs)
        loop = None if rest.loop is None else rest.loop + len(arcs)
        return _Evidence(arcs + rest.arcs, loop)

    def _towards(self, key: tuple, v: int, goal: Formula, want: bool) -> _Evidence:
        self._eu(key[1], key[2])
        nxt = self._next[key]
        arcs = []
        dst = self.g.dst_l
        while nxt[v] >= 0:
            arcs.append(nxt[v])
            v = dst[nxt[v]]
        rest = self.explain(goal, v, want)
        if rest is None:
            return _Evidence(arcs)
        return _Evidence(arcs + rest.arcs, None if rest.loop is None else rest.loop + len(arcs))

    def _lasso(self, alive: np.ndarray, v: int) -> _Evidence:
        """A maximal path from *v* inside *alive*: to a dead end, or a lasso."""
        g = self.g
        on_path: dict[int, int] = {v: 0}
        arcs: list[int] = []
        dst = g.dst_l
        while True:
            choice = -1
            closing = -1
            ending = -1
            for pos in g.out(v):
                w = dst[pos]
                if not alive[w]:
                    continue
                if w in on_path:
                    closing = pos
                    break
                if ending < 0 and g.outdeg[w] == 0:
                    ending = pos
                if choice < 0:
                    choice = pos
            if closing >= 0:
                arcs.append(closing)
                return _Evidence(arcs, on_path[dst[closing]])
            if ending >= 0:
                arcs.append(ending)
                return _Evidence(arcs)
            if choice < 0:  # v is a dead end (maximal finite path)
                return _Evidence(arcs)
            arcs.append(choice)
            v = dst[choice]
            on_path[v] = len(arcs)


def _text(f: Any) -> str:
    if hasattr(f, "pretty"):
        return f.pretty()
    return f.text() if hasattr(f, "text") else repr(f)


def _finite(cs: Any) -> bool:
    f = getattr(cs, "is_finite", False)
    return bool(f() if callable(f) else f)


def _describe(cs: Any) -> str:
    try:
        return cs.describe()
    except Exception:
        return type(cs).__name__


def _colour_sets(net: Any) -> dict[str, Any]:
    """The colour sets a net uses, by name: of its places and transition variables, and their components."""
    out: dict[str, Any] = {}
    stack: list[Any] = [p.colour_set for p in net.places]
    for t in net.transitions:
        stack.extend(c for c in getattr(t, "colour_sets", ()) or () if c is not None)
    seen: set[int] = set()
    while stack:
        cs = stack.pop()
        if id(cs) in seen:
            continue
        seen.add(id(cs))
        name = getattr(cs, "name", None)
        if isinstance(name, str):
            out.setdefault(name, cs)
        for attr in ("components", "base"):
            sub = getattr(cs, attr, None)
            if isinstance(sub, (tuple, list)):
                stack.extend(sub)
            elif sub is not None and hasattr(sub, "is_finite"):
                stack.append(sub)
        fields = getattr(cs, "fields", None)
        if isinstance(fields, dict):
            stack.extend(v for v in fields.values() if hasattr(v, "is_finite"))
    return out


def _dq(s: str) -> str:
    return '"' + s + '"'


def _arity(fn: Callable) -> int:
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return 1
    return sum(1 for p in sig.parameters.values()
               if p.default is p.empty and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD))

