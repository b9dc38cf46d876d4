"""Which CTL formulas a reduction preserves (:func:`refusal`).

* **Stubborn sets for deadlocks** (no formula given): the set of reachable
  dead markings is kept exactly, so formulas that only ask whether a dead
  marking with some property is reachable: ``EF phi`` where *phi* implies
  ``dead`` (``EF dead``, ``EF (dead and marked("P"))``) and ``AG psi``
  where ``not psi`` implies ``dead`` (``AG not dead``, ``AG (dead implies
  ...)``), and boolean combinations of them.
* **Stubborn sets for formulas** (``Stubborn(properties=...)``: visible
  places and the cycle proviso): LTL without next over the visible places,
  which in CTL is a boolean combination of ``AG``, ``EF``, ``AF``, ``EG``,
  ``A[ U ]`` and ``E[ U ]`` applied to formulas without temporal operators
  whose atoms read visible places only (``marked``, ``tokens``, ``count``)
  or are ``dead``; plus the deadlock formulas above.  Next (``EX``,
  ``AX``), nested temporal operators, ``enabled`` (the reduced graph omits
  arcs) and Python node predicates (they may read any place) are refused.
* **Symmetry**: all of CTL, next and nesting included, over atoms that no
  permutation changes: ``dead``, ``marked``, ``tokens``, ``enabled``,
  ``count`` of places whose colour set the symmetry does not permute.
  ``initial``, Python predicates, ``count`` of a permuted colour and arc
  formulas with bindings are refused.

Atoms at the top level (outside every temporal operator) speak of the
initial marking, which every reduced graph has as node 1: any atom but
``enabled`` may appear there.
"""

from __future__ import annotations

from typing import Any

from ..logic.formulas import (
    AF,
    AG,
    AU,
    EF,
    EG,
    EU,
    And,
    ArcAnd,
    ArcNot,
    ArcOr,
    ArcPredicate,
    ArcTrue,
    Arith,
    Compare,
    Const,
    Count,
    Dead,
    Enabled,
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
    Tokens,
    VarInt,
    _Next,
    _Unary,
    _Until,
    as_formula,
    parse,
)

__all__ = ["refusal"]

_PATH = (AG, EF, AF, EG, EU, AU)


def refusal(r: Any, formula: Any, predicates: dict, net: Any, node: int = 1) -> str | None:
    """Why reduction *r* does not preserve the verdict of *formula* in *node*
    (``None`` when it does)."""
    f = parse(formula) if isinstance(formula, str) else as_formula(formula)
    ctx = _Context(r, predicates, net)
    if "sweep" in r.methods:
        return "the sweep-line keeps no graph to check formulas on; its report gives the dead markings and bounds"
    if "stubborn" in r.methods and node != 1:
        return f"a stubborn-set graph answers for the initial marking only, not for node {node}"
    return ctx.top(f)


class _Context:
    def __init__(self, r: Any, predicates: dict, net: Any) -> None:
        self.r = r
        self.stubborn = "stubborn" in r.methods
        self.symmetry = "symmetry" in r.methods
        self.predicates = predicates
        self.net = net
        self._resolving: set[str] = set()

    # -- structure ---------------------------------------------------------------
    def top(self, f: Any) -> str | None:
        """A boolean combination of preserved formulas."""
        f = self.resolve(f)
        if isinstance(f, (Not,)):
            return self.top(f.sub)
        if isinstance(f, (And, Or, Implies)):
            return self.top(f.left) or self.top(f.right)
        if isinstance(f, Quantified):
            return self.top(f.body)
        if not self.stubborn:
            return self.symmetric(f)
        if _temporal_free(f, self):
            return self.atoms(f, top=True)
        if isinstance(f, EF) and self.implies_dead(f.sub) or isinstance(f, AG) and self.negation_implies_dead(f.sub):
            return self.atoms(f.sub, top=True) if not self.symmetry else self.symmetric(f.sub)
        if not self.r.proviso:
            return ("stubborn sets for deadlocks keep only the dead markings: they answer EF phi where phi "
                    "implies dead and AG psi where not psi implies dead; give the formula to "
                    "Stubborn(properties=...) to keep it")
        if isinstance(f, _Next):
            return "stubborn sets do not preserve next (EX, AX)"
        if isinstance(f, _PATH):
            for sub in f.children():
                sub = self.resolve(sub)
                if not _temporal_free(sub, self):
                    return "stubborn sets preserve LTL without next: one temporal operator with no temporal " \
                           "operator inside"
                why = self.atoms(sub, top=False)
                if why:
                    return why
            return None
        return f"stubborn sets cannot answer {type(f).__name__}"  # pragma: no cover

    def resolve(self, f: Any) -> Any:
        while isinstance(f, Named):
            v = self.predicates.get(f.name)
            if v is None:  # the checker reports the unknown name
                return f
            if f.name in self._resolving:
                return f
            self._resolving.add(f.name)
            f = parse(v) if isinstance(v, str) else as_formula(v)
        return f

    # -- atoms -------------------------------------------------------------------
    def atoms(self, f: Any, top: bool) -> str | None:
        """Why an atom of temporal-free *f* is not kept (stubborn sets, and symmetry if combined)."""
        for a in self.iter_atoms(f):
            if self.symmetry:
                why = self.symmetric_atom(a)
                if why:
                    return why
            if isinstance(a, Enabled):
                return ("enabled(...) is read off the arcs of the graph, and a stubborn-set graph omits arcs; "
                        "write the condition over markings")
            if top or isinstance(a, Const):
                continue
            if isinstance(a, Dead):
                # under a temporal operator, dead is an atom of every place (any step may lead to a dead
                # marking): kept only when every place is visible
                if self.r.visible is not None and len(self.r.visible) < len(self.net.places):
                    return ("dead under a temporal operator depends on every place, but only the places of the "
                            "formulas given to Stubborn(properties=...) are visible; give this formula there, "
                            "which makes every place visible")
                continue
            if isinstance(a, Initial):
                if self.r.visible is not None:
                    return "initial compares every place, but only the places of the formulas given are visible"
                continue
            if isinstance(a, (Predicate, Named)):
                if self.r.visible is not None:
                    return ("a Python node predicate may read any place; only the places of the formulas given to "
                            "Stubborn(properties=...) are visible")
                continue
            for place in _places(a):
                try:
                    i = self.net.place_index(place)
                except (KeyError, ValueError):
                    continue  # the checker names the unknown place
                if self.r.visible is not None and i not in self.r.visible:
                    return (f"place {self.net.places[i].name} is not visible to this stubborn-set reduction; "
                            f"give the formula to Stubborn(properties=...) so that its places are kept")
        return None

    def iter_atoms(self, f: Any) -> list:
        f = self.resolve(f)
        if isinstance(f, Not):
            return self.iter_atoms(f.sub)
        if isinstance(f, (And, Or, Implies)):
            return self.iter_atoms(f.left) + self.iter_atoms(f.right)
        if isinstance(f, Quantified):
            return self.iter_atoms(f.body)
        if isinstance(f, (_Unary, _Next, _Until)):
            out = []
            for c in f.children():
                out += self.iter_atoms(c)
            if isinstance(f, _Next) and f.via is not None:
                out.append(f.via)
            return out
        return [f]

    def symmetric(self, f: Any) -> str | None:
        for a in self.iter_atoms(f):
            why = self.symmetric_atom(a)
            if why:
                return why
        return None

    def symmetric_atom(self, a: Any) -> str | None:
        if isinstance(a, Initial):
            return "initial names one marking of its orbit; the symmetry quotient keeps orbits"
        if isinstance(a, (Predicate, Named)):
            return "a Python node predicate may tell permuted colours apart"
        if isinstance(a, (ArcPredicate,)):
            return "a Python arc predicate may tell permuted colours apart"
        if isinstance(a, Occurs) and a.binding:
            return "occurs(...) with a binding names colours that the symmetry permutes"
        if isinstance(a, (ArcNot, ArcAnd, ArcOr)):
            for sub in ((a.sub,) if isinstance(a, ArcNot) else (a.left, a.right)):
                why = self.symmetric_atom(sub)
                if why:
                    return why
        for place, value in _counts(a):
            try:
                i = self.net.place_index(place)
            except (KeyError, ValueError):
                continue
            sym = self.r.info.get("permuted places", ())
            if i in sym:
                return (f"count({place!r}, {value!r}) names a colour of place {self.net.places[i].name}, "
                        f"which the symmetry permutes; use tokens(...) or a formula over all colours")
        return None

    # -- deadlock formulas ------------------------------------------------------------
    def implies_dead(self, f: Any) -> bool:
        f = self.resolve(f)
        if isinstance(f, Dead):
            return True
        if isinstance(f, Const):
            return not f.value
        if isinstance(f, And):
            return self.implies_dead(f.left) or self.implies_dead(f.right)
        if isinstance(f, Or):
            return self.implies_dead(f.left) and self.implies_dead(f.right)
        if isinstance(f, Not):
            return self.negation_implies_dead(f.sub)
        if isinstance(f, Quantified) and f.kind == "exists":
            return self.implies_dead(f.body)
        return False

    def negation_implies_dead(self, f: Any) -> bool:
        f = self.resolve(f)
        if isinstance(f, Not):
            return self.implies_dead(f.sub)
        if isinstance(f, Const):
            return bool(f.value)
        if isinstance(f, Or):
            return self.negation_implies_dead(f.left) or self.negation_implies_dead(f.right)
        if isinstance(f, Implies):
            return self.implies_dead(f.left) or self.negation_implies_dead(f.right)
        if isinstance(f, And):
            return self.negation_implies_dead(f.left) and self.negation_implies_dead(f.right)
        if isinstance(f, Quantified) and f.kind == "forall":
            return self.negation_implies_dead(f.body)
        return False


def _temporal_free(f: Any, ctx: _Context) -> bool:
    f = ctx.resolve(f)
    if isinstance(f, (_Unary, _Next, _Until)):
        return False
    if isinstance(f, Not):
        return _temporal_free(f.sub, ctx)
    if isinstance(f, (And, Or, Implies)):
        return _temporal_free(f.left, ctx) and _temporal_free(f.right, ctx)
    if isinstance(f, Quantified):
        return _temporal_free(f.body, ctx)
    return True


def _int_places(e: Any) -> list[str]:
    if isinstance(e, (Tokens, Count)):
        return [e.place]
    if isinstance(e, Arith):
        return _int_places(e.left) + _int_places(e.right)
    return []


def _places(a: Any) -> list[str]:
    if isinstance(a, Marked):
        return [a.place]
    if isinstance(a, Compare):
        return _int_places(a.left) + _int_places(a.right)
    return []


def _int_counts(e: Any) -> list[tuple[str, Any]]:
    if isinstance(e, Count):
        return [(e.place, e.value)]
    if isinstance(e, Arith):
        return _int_counts(e.left) + _int_counts(e.right)
    return []


def _counts(a: Any) -> list[tuple[str, Any]]:
    if isinstance(a, Compare):
        return _int_counts(a.left) + _int_counts(a.right)
    return []


# names used only for isinstance checks above; keep linters quiet about them
_UNUSED = (ArcTrue, Lit, VarInt)
