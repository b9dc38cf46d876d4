"""The binding plan of a transition instance: how its enabled bindings are found.

:func:`binding_plan` looks at a transition instance once, when its net is
built, and decides how the code generated for it (:mod:`cpn.emit`) finds the
bindings enabled in a marking.  The result is immutable data, printable with
``print(plan)``:

* **matchers**: each input-arc pattern (a variable or a tuple of patterns)
  that binds a variable not bound before becomes a loop over the *distinct*
  tokens of its place, in the order of the input places' first arcs and, for
  one place, in arc order.  A matcher binds the pattern's new variables and
  compares the ones already bound; a variable whose colour set is not its
  token's is tested for membership.  When the pattern is its place's only
  input term, the place's demand is checked in the loop (*alone*);
* **guard conjuncts** and **demand checks** (for each input place, the sum of
  what all its input arcs take must be in its marking) are placed at the
  earliest step after which all their variables are bound: before any loop,
  or right after the matcher or enumeration that binds their last variable;
* **enumerations**: variables bound nowhere (used by the guard, an input-arc
  expression, the code segment or an output arc) range over their small,
  finite colour set, after the matchers, in order of first use;
* **effects**: what an occurrence does to each place it touches (the terms
  it takes and gives, resets, pure reads through identical double arcs), and
  the code segment that binds its output variables.

Because every matcher iterates over distinct tokens and each token is
determined by the binding, every binding is produced exactly once, and in a
fixed order: the order of the loops (state-space node numbers depend on it).

Every error a model can be rejected for (an unbound variable, a colour set
too large to enumerate, a misused time inscription, a constant output token
outside its place's colour set ...) is raised here, naming the transition.

>>> import cpn
>>> PH = cpn.colours.index("PH", 1, 3)
>>> p = cpn.var("p", PH)
>>> top = cpn.Module("Phil")
>>> think = top.place("Think", PH, init=PH.all()); sticks = top.place("Sticks", PH, init=PH.all())
>>> eat = top.place("Eat", PH)
>>> take = top.transition("Take")
>>> _ = top.arc(think, take, p); _ = top.arc(take, eat, p)
>>> _ = top.arc(sticks, take, lambda p: cpn.ms(p, PH.succ(p)))
>>> print(cpn.Net(top).binding_plan("Take"))
binding plan of transition Phil'Take 1, variables (p)
  1. for each distinct token of Phil'Think 1 matching p: bind p (alone on its place: its demand is checked here)
     demand: Phil'Sticks 1 contains <expression of p>
  effects:
    Phil'Think 1: takes p
    Phil'Sticks 1: takes <expression of p>
    Phil'Eat 1: gives p
"""

# Long by design: the plan's data classes and the one function that builds them, with every refusal of a model in it.

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Union

from .colours import ENUMERATION_LIMIT, ColourSet, values_within
from .errors import InscriptionError
from .flatten import FlatNet, FlatPlace, FlatTransition, same_colour_set
from .inscriptions import NOW, Const, Pattern, Tuple, Var, parameters, term_list
from .runtime import is_number

__all__ = [
    "BindingPlan", "Step", "Matcher", "Inhibitor", "BoundVariable", "Enumeration", "GuardConjunct", "DemandCheck",
    "PlaceEffect", "CodeSegment", "binding_plan", "term_variables", "component_colour_set",
]


# ----------------------------------------------------------------------
# the plan's parts


@dataclass(frozen=True)
class BoundVariable:
    """A variable a matcher binds, and the colour set its values are known to lie in."""

    name: str
    colour_set: ColourSet
    #: the variable's own colour set when the token's component may lie outside it (tested), else None
    check: ColourSet | None = None


@dataclass(frozen=True)
class Matcher:
    """A loop over the distinct tokens of an input place, matching one input-arc pattern."""

    place: int
    place_name: str
    colour_set: ColourSet
    count: int           # tokens of each value the arc takes
    pattern: Pattern     # a Var or a Tuple
    binds: tuple[BoundVariable, ...]
    alone: bool          # the place's only input term: its demand is checked in the loop
    early: Any = None    # the place's input time inscription (tokens taken early), or None

    def describe(self) -> str:
        alone = " (alone on its place: its demand is checked here)" if self.alone else ""
        return (f"for each distinct token of {self.place_name} matching {_show(self.count, self.pattern)}: "
                f"bind {', '.join(b.name for b in self.binds)}{alone}")


@dataclass(frozen=True)
class Enumeration:
    """A loop over every value of a free variable's (small, finite) colour set."""

    variable: str
    colour_set: ColourSet

    def describe(self) -> str:
        return f"for each {self.variable} in colour set {self.colour_set.name} ({self.colour_set.size} values)"


@dataclass(frozen=True)
class GuardConjunct:
    """One conjunct of the guard (a callable of the variables it names)."""

    index: int           # its position in the transition's guard list
    fn: Callable[..., Any]
    variables: tuple[str, ...]

    def describe(self) -> str:
        return f"guard {self.index + 1}: {_callable(self.fn)}({', '.join(self.variables)})"


@dataclass(frozen=True)
class DemandCheck:
    """For one input place: what all its input arcs take must be in its marking."""

    place: int
    place_name: str
    colour_set: ColourSet
    terms: tuple[tuple[int, Any], ...]   # (count, pattern or expression), in arc order
    early: Any = None                    # the input arcs' time inscription (tokens taken early), or None

    def describe(self) -> str:
        return f"demand: {self.place_name} contains {' ++ '.join(_show(k, t) for k, t in self.terms)}"


@dataclass(frozen=True)
class Inhibitor:
    """An inhibitor arc: the transition is enabled only while its place holds fewer than *weight* tokens."""

    place: int
    place_name: str
    weight: int


Binder = Union[Matcher, Enumeration, None]


@dataclass(frozen=True)
class Step:
    """A loop (or, for the first step, none) and the checks placed right after it."""

    binder: Binder
    guards: tuple[GuardConjunct, ...]
    demands: tuple[DemandCheck, ...]


@dataclass(frozen=True)
class PlaceEffect:
    """What an occurrence does to one place it touches."""

    place: int
    place_name: str
    colour_set: ColourSet
    takes: tuple[tuple[int, Any], ...]        # (count, term) of its input arcs
    gives: tuple[tuple[int, Any, Any], ...]   # (count, term, arc delay) of its output arcs
    reset: bool          # a reset arc empties it first
    pure_read: bool      # untimed, identical double arcs: the occurrence leaves it alone
    memo: bool           # explore() may look its new contents up by (old id, values moved)

    def describe(self) -> str:
        if self.pure_read:
            return f"{self.place_name}: read, unchanged"
        parts = ["emptied (reset)"] if self.reset else []
        if self.takes:
            parts.append("takes " + " ++ ".join(_show(k, t) for k, t in self.takes))
        if self.gives:
            parts.append("gives " + " ++ ".join(_show(k, t) + (f" @+{d}" if d is not None else "")
                                                 for k, t, d in self.gives))
        return f"{self.place_name}: {', '.join(parts)}"


@dataclass(frozen=True)
class CodeSegment:
    """The code segment (CPN Tools' action): a callable of input variables returning the outputs."""

    fn: Callable[..., Any]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    output_colour_sets: tuple[ColourSet | None, ...]   # declared colour set of each output, if any


@dataclass(frozen=True)
class BindingPlan:
    """How the enabled bindings of one transition instance are found, and what an occurrence does.

    ``steps[0]`` has no binder (the checks possible before any loop); each
    later step is one nested loop.  The enabled bindings are the value tuples
    of :attr:`variables` that reach the end of the innermost loop.
    """

    transition: str
    variables: tuple[str, ...]            # matcher-bound (in binding order), then enumerated
    input_places: tuple[int, ...]         # sorted
    nonempty: tuple[int, ...]             # input places with a pattern arc: empty means no binding
    inhibitors: tuple[Inhibitor, ...]
    steps: tuple[Step, ...]
    inputs: tuple[tuple[int, tuple[tuple[int, Any], ...]], ...]          # per input place, in first-arc order
    outputs: tuple[tuple[int, tuple[tuple[int, Any, Any], ...]], ...]    # per output place, in first-arc order
    effects: tuple[PlaceEffect, ...]      # per touched place, sorted
    code: CodeSegment | None
    guard: tuple[Callable[..., Any], ...]
    delay: Any                            # the transition delay (a number or a callable)
    timed_net: bool
    value_colour_sets: tuple[tuple[str, ColourSet | None], ...]   # what each variable's values lie in
    num_places: int = 0                   # the net's places (a store key holds their ids, then the time)

    @property
    def matchers(self) -> tuple[Matcher, ...]:
        return tuple(s.binder for s in self.steps if isinstance(s.binder, Matcher))

    @property
    def enumerations(self) -> tuple[Enumeration, ...]:
        return tuple(s.binder for s in self.steps if isinstance(s.binder, Enumeration))

    @property
    def enabling_steps(self) -> int:
        """How many of :attr:`steps` decide whether (and when) a binding is enabled: all but
        the trailing enumerations with no check after them -- free variables that no guard
        and no input arc uses (only the code segment, output arcs or delays do), e.g. a
        random draw modelled as a free variable.  Every enabled prefix (the values of
        :attr:`prefix_variables`) goes on with every combination of their values, in the
        order of :func:`itertools.product` over their colour sets."""
        n = len(self.steps)
        while n > 1:
            last = self.steps[n - 1]
            if not isinstance(last.binder, Enumeration) or last.guards or last.demands:
                break
            n -= 1
        return n

    @property
    def occurrence_enumerations(self) -> tuple[Enumeration, ...]:
        """The enumerations after :attr:`enabling_steps` (see there), in loop order."""
        return tuple(s.binder for s in self.steps[self.enabling_steps:])  # type: ignore[misc]

    @property
    def prefix_variables(self) -> tuple[str, ...]:
        """The variables bound within :attr:`enabling_steps`: :attr:`variables` without the
        :attr:`occurrence_enumerations`' ones (which are its last)."""
        return self.variables[:len(self.variables) - (len(self.steps) - self.enabling_steps)]

    @property
    def written(self) -> frozenset[int]:
        """The places whose multiset an occurrence replaces."""
        return frozenset(e.place for e in self.effects if not e.pure_read)

    @property
    def memo_places(self) -> frozenset[int]:
        return frozenset(e.place for e in self.effects if e.memo)

    def value_colour_set(self, name: str) -> ColourSet | None:
        """The colour set the values of variable *name* are known to lie in (None: not known)."""
        return dict(self.value_colour_sets).get(name)

    def describe(self) -> str:
        lines = [f"binding plan of transition {self.transition}, variables ({', '.join(self.variables)})"]
        if self.inhibitors:
            below = (f"{i.place_name} below {i.weight} tokens" for i in self.inhibitors)
            lines.append("  inhibitors: " + ", ".join(below))
        for i, step in enumerate(self.steps):
            checks = [g.describe() for g in step.guards] + [d.describe() for d in step.demands]
            if step.binder is None:
                if checks:
                    lines.append("  0. before any loop:")
                    lines += [f"     {c}" for c in checks]
                continue
            lines.append(f"  {i}. {step.binder.describe()}")
            lines += [f"     {c}" for c in checks]
        if self.code is not None:
            lines.append(f"  code segment {_callable(self.code.fn)}({', '.join(self.code.inputs)})"
                         + (f" binds {', '.join(self.code.outputs)}" if self.code.outputs else ""))
        lines.append("  effects:")
        lines += [f"    {e.describe()}" for e in self.effects]
        return "\n".join(lines)

    __str__ = describe


# ----------------------------------------------------------------------
# making the plan


def binding_plan(flat: FlatNet, ft: FlatTransition, globals_: dict[str, Var], check_colours: bool = True,
                 timed_net: bool | None = None) -> BindingPlan:
    """The binding plan of transition instance *ft* of *flat*, or an error that names it.

    *globals_* are the net's declared variables; *timed_net* (whether any
    place is timed) is computed when not given.
    """
    tr = ft.decl
    where = f"transition {ft.name}"
    places = flat.places
    if timed_net is None:
        timed_net = any(p.colour_set.timed for p in places)
    scope: dict[str, Var] = dict(globals_)  # the transition's declarations, its module's, the net's
    scope.update(ft.module._declared)
    for v in tr.variables:
        scope[v.name] = v
    arcs = _Arcs(ft, places, where)
    code_outputs = tuple(tr.outputs)
    code_inputs = parameters(tr.code) if tr.code is not None else ()
    for o in code_outputs:
        if not o.isidentifier():
            raise InscriptionError(f"{where}: code segment output {o!r} is not an identifier")
    matchers, bound = _matchers(arcs, places)
    for v in code_outputs:
        if v in bound:
            raise InscriptionError(
                f"{where}: variable {v!r} is an output of the code segment but is also bound by an input arc")
    needed = _needed_variables(tr, arcs, places, code_inputs, code_outputs, where)
    free = _free_variables(needed, bound, code_outputs, scope, where)
    _check_time_inscriptions(tr, arcs, places, timed_net, check_colours, where)
    value_cs: dict[str, ColourSet | None] = {b.name: b.colour_set for m in matchers for b in m.binds}
    value_cs.update((e.variable, e.colour_set) for e in free)
    code = None
    if tr.code is not None:
        decls = [scope.get(o) for o in code_outputs]
        code = CodeSegment(tr.code, code_inputs, code_outputs,
                           tuple(d.colour_set if d is not None else None for d in decls))
    return BindingPlan(
        transition=ft.name,
        variables=tuple(bound) + tuple(e.variable for e in free),
        input_places=tuple(sorted(arcs.ins)),
        nonempty=tuple(p for p in sorted(arcs.ins) if any(isinstance(t, Pattern) for _, t in arcs.ins[p])),
        inhibitors=tuple(Inhibitor(p, places[p].name, w) for p, w in arcs.inhibitors),
        steps=_steps(tr.guard, arcs, places, matchers, free),
        inputs=tuple((p, tuple(ts)) for p, ts in arcs.ins.items()),
        outputs=tuple((p, tuple(ts)) for p, ts in arcs.outs.items()),
        effects=_effects(arcs, places),
        code=code,
        guard=tuple(tr.guard),
        delay=tr.delay,
        timed_net=timed_net,
        value_colour_sets=tuple(value_cs.items()),
        num_places=len(places),
    )


class _Arcs:
    """The arcs of a transition instance, grouped by place (first-arc order), with their time inscriptions checked."""

    def __init__(self, ft: FlatTransition, places: list[FlatPlace], where: str) -> None:
        self.ins: dict[int, list[tuple[int, Any]]] = {}
        self.outs: dict[int, list[tuple[int, Any, Any]]] = {}
        self.in_arcs: dict[int, list[Any]] = {}          # the inscriptions as written, for pure reads
        self.out_arcs: dict[int, list[Any]] = {}
        self.inhibitors: list[tuple[int, int]] = []
        self.resets: set[int] = set()
        self.in_delay: dict[int, Any] = {}  # CPN Tools' time inscriptions on input arcs: take tokens early
        for arc in ft.arcs:
            if arc.kind == "in":
                for k, term in term_list(arc.inscription):
                    if k:
                        self.ins.setdefault(arc.place, []).append((k, term))
                self.in_arcs.setdefault(arc.place, []).append(arc.inscription)
                if arc.delay is not None:
                    self._note_in_delay(arc, places[arc.place], where)
            elif arc.kind == "out":
                for k, term in term_list(arc.inscription):
                    if k:
                        self.outs.setdefault(arc.place, []).append((k, term, arc.delay))
                self.out_arcs.setdefault(arc.place, []).append((arc.inscription, arc.delay))
            elif arc.kind == "inhibitor":
                self.inhibitors.append((arc.place, arc.weight))
            elif arc.kind == "reset":
                self.resets.add(arc.place)

    def _note_in_delay(self, arc: Any, pl: FlatPlace, where: str) -> None:
        if not pl.colour_set.timed:
            raise InscriptionError(
                f"{where}: the input arc from {pl.name} has a time inscription @+{arc.delay}, "
                f"but colour set {pl.colour_set.name} is untimed"
            )
        old = self.in_delay.setdefault(arc.place, arc.delay)
        if old != arc.delay:
            raise InscriptionError(
                f"{where}: the input arcs from {pl.name} have different time inscriptions "
                f"(@+{old} and @+{arc.delay}); use one"
            )


def _matchers(arcs: _Arcs, places: list[FlatPlace]) -> tuple[list[Matcher], list[str]]:
    """The matchers, in input-place then arc order, and the variables they bind, in binding order."""
    bound: list[str] = []
    out: list[Matcher] = []
    for pidx, terms in arcs.ins.items():
        pl = places[pidx]
        for k, term in terms:
            if isinstance(term, (Var, Tuple)) and any(v not in bound for v in term.variables()):
                binds: list[BoundVariable] = []
                _bindings(term, pl.colour_set, bound, binds)
                out.append(Matcher(pidx, pl.name, pl.colour_set, k, term, tuple(binds), len(terms) == 1,
                                   arcs.in_delay.get(pidx)))
    return out, bound


def _bindings(pat: Any, src_cs: ColourSet, bound: list[str], out: list[BoundVariable]) -> None:
    """The variables *pat* binds (appended to *bound* and *out*) when it matches a token of *src_cs*."""
    if isinstance(pat, Var):
        if pat.name not in bound:
            bound.append(pat.name)
            vcs = pat.colour_set
            if vcs is not None and not same_colour_set(vcs, src_cs) and not values_within(src_cs, vcs):
                out.append(BoundVariable(pat.name, vcs, vcs))
            else:
                out.append(BoundVariable(pat.name, src_cs))
    elif isinstance(pat, Tuple):
        for i, item in enumerate(pat.items):
            _bindings(item, component_colour_set(src_cs, i), bound, out)


def _needed_variables(tr: Any, arcs: _Arcs, places: list[FlatPlace], code_inputs: tuple, code_outputs: tuple,
                      where: str) -> list[tuple[str, str]]:
    """``(variable, where it is used)`` for every use outside input-arc patterns, in order of use."""
    needed: list[tuple[str, str]] = []
    for g in tr.guard:
        needed += [(v, "the guard") for v in parameters(g)]
    for pidx, terms in arcs.ins.items():
        for _, term in terms:
            if not isinstance(term, Pattern):
                needed += [(v, f"the input arc from {places[pidx].name}") for v in parameters(term)]
    needed += [(v, "the code segment") for v in code_inputs]
    for v, used in needed:
        if v in code_outputs:
            raise InscriptionError(
                f"{where}: variable {v!r} is an output of the code segment and cannot be used in {used}")
    for pidx, terms in arcs.outs.items():
        for _, term, d in terms:
            needed += [(v, f"the output arc to {places[pidx].name}") for v in term_variables(term)]
            if callable(d):
                needed += [(v, f"the delay of the arc to {places[pidx].name}") for v in parameters(d)]
    if callable(tr.delay):
        needed += [(v, "the transition delay") for v in parameters(tr.delay)]
    # the reserved parameter `now`: the model time of the occurrence (CPN ML time())
    for v, used in needed:
        if v == NOW and (used == "the guard" or used.startswith("the input arc")):
            raise InscriptionError(
                f"{where}: the model time 'now' cannot be used in {used}: the time of an occurrence is "
                f"known only when it occurs; use 'now' in output arcs, the code segment or delays")
    return [(v, used) for v, used in needed if v != NOW]


def _free_variables(needed: list[tuple[str, str]], bound: list[str], code_outputs: tuple,
                    scope: dict[str, Var], where: str) -> list[Enumeration]:
    """The variables bound nowhere, each enumerated over its declared small finite colour set."""
    free: list[Enumeration] = []
    names: set[str] = set()
    for v, used in needed:
        if v in bound or v in code_outputs or v in names:
            continue
        decl = scope.get(v)
        if decl is None or decl.colour_set is None:
            raise InscriptionError(
                f"{where}: variable {v!r} (used in {used}) is bound by no input arc and is not declared; "
                f"bind it on an input arc, make it a code-segment output, or declare it with "
                f"cpn.var({v!r}, COLOURSET) on a small finite colour set to enumerate it")
        cs = decl.colour_set
        if not cs.is_finite or cs.size > ENUMERATION_LIMIT:
            raise InscriptionError(
                f"{where}: variable {v!r} (used in {used}) is bound by no input arc and its colour set "
                f"{cs.describe()} is {'infinite' if not cs.is_finite else f'too large ({cs.size} values)'}; "
                f"free variables must range over a small finite colour set (at most {ENUMERATION_LIMIT} values)")
        free.append(Enumeration(v, cs))
        names.add(v)
    return free


def _check_time_inscriptions(tr: Any, arcs: _Arcs, places: list[FlatPlace], timed_net: bool,
                             check_colours: bool, where: str) -> None:
    """Delays where no token carries a time, bad delays, constant output tokens outside their colour set."""
    if not timed_net:
        # CPN Tools rejects time inscriptions in a net without timed colour sets: no token
        # would carry the time, so the delay would silently do nothing
        if callable(tr.delay) or tr.delay:
            raise InscriptionError(
                f"{where} has the delay {tr.delay!r}, but no colour set of the net is timed, so no token "
                f"carries a time: make the colour sets of the places it feeds timed "
                f"(colours.integer('N', timed=True) ...) or drop the delay")
        for pidx, terms in arcs.outs.items():
            for _, _, adelay in terms:
                if adelay is not None:
                    raise InscriptionError(
                        f"{where}: the output arc to {places[pidx].name} has the time inscription @+{adelay!r}, "
                        f"but no colour set of the net is timed: make {places[pidx].colour_set.name} timed "
                        f"or drop the time inscription")
    for pidx, terms in arcs.outs.items():
        pl = places[pidx]
        for _, term, adelay in terms:
            if isinstance(term, Const) and check_colours:
                pl.colour_set.check(term.value, f"{where}, output arc to place {pl.name}")
            if adelay is not None and not callable(adelay) and not is_number(adelay):
                raise InscriptionError(f"{where}: bad delay {adelay!r} on the arc to place {pl.name}")


def _steps(guard: Any, arcs: _Arcs, places: list[FlatPlace], matchers: list[Matcher],
           free: list[Enumeration]) -> tuple[Step, ...]:
    """Each guard conjunct and demand check placed right after the step that binds its last variable."""
    bound: set[str] = set()
    guards_left = [GuardConjunct(i, g, parameters(g)) for i, g in enumerate(guard)]
    checks_left = sorted(arcs.ins)
    in_loop: set[int] = set()  # places whose demand a matcher alone on them checks

    def ready(binder: Binder) -> Step:
        gs = [g for g in guards_left if set(g.variables) <= bound]
        for g in gs:
            guards_left.remove(g)
        ds = []
        for pidx in list(checks_left):
            terms = arcs.ins[pidx]
            if {v for _, t in terms for v in term_variables(t)} <= bound:
                checks_left.remove(pidx)
                if pidx not in in_loop:
                    pl = places[pidx]
                    ds.append(DemandCheck(pidx, pl.name, pl.colour_set, tuple(terms), arcs.in_delay.get(pidx)))
        return Step(binder, tuple(gs), tuple(ds))

    steps = [ready(None)]
    for m in matchers:
        bound.update(m.pattern.variables())
        if m.alone:
            in_loop.add(m.place)
        steps.append(ready(m))
    for e in free:
        bound.add(e.variable)
        steps.append(ready(e))
    assert not guards_left and not checks_left, (guards_left, checks_left)
    return tuple(steps)


def _effects(arcs: _Arcs, places: list[FlatPlace]) -> tuple[PlaceEffect, ...]:
    out = []
    for pidx in sorted(set(arcs.ins) | set(arcs.outs) | arcs.resets):
        pl = places[pidx]
        timed = pl.colour_set.timed
        reset = pidx in arcs.resets
        takes = tuple(arcs.ins.get(pidx, ()))
        gives = tuple(arcs.outs.get(pidx, ()))
        pure_read = (not timed and not reset and pidx in arcs.in_arcs and pidx in arcs.out_arcs
                     and _same_arcs(arcs.in_arcs[pidx], arcs.out_arcs[pidx]))
        # an explorer can look the new contents up by (old id, values moved) on an
        # untimed place that is not reset (an expression's value is part of the key)
        memo = not pure_read and not timed and not reset
        out.append(PlaceEffect(pidx, pl.name, pl.colour_set, takes, gives, reset, pure_read, memo))
    return tuple(out)


def _same_arcs(a: list, b: list) -> bool:
    """Whether input inscriptions *a* are output inscriptions *b* (same objects, no delays)."""
    if len(a) != len(b):
        return False
    rest = list(b)
    for x in a:
        for i, (y, d) in enumerate(rest):
            if y is x and d is None:
                del rest[i]
                break
        else:
            return False
    return True


# ----------------------------------------------------------------------
# small helpers, shared with the emitters


def term_variables(term: Any) -> tuple[str, ...]:
    """The variables of an arc term: a pattern's, or a callable's parameters."""
    if isinstance(term, Pattern):
        return term.variables()
    return parameters(term)


def component_colour_set(cs: ColourSet, i: int) -> ColourSet:
    """The colour set of component *i* of the tuples (or records) of *cs*, or *cs* when it has none."""
    comps = getattr(cs, "components", None)
    if comps is None and hasattr(cs, "fields"):
        comps = tuple(cs.fields.values())  # type: ignore[attr-defined]
    if comps is None and hasattr(cs, "base"):
        return component_colour_set(cs.base, i)  # type: ignore[attr-defined]
    if comps is not None and i < len(comps):
        return comps[i]
    return cs


def _callable(fn: Any) -> str:
    name = getattr(fn, "__name__", None)
    return "expression" if name in (None, "<lambda>") else name


def _show(k: int, term: Any) -> str:
    """A term as CPN Tools would write it: ``2`(p, q)``, ``p``, ``<expression of p, q>``."""
    count = f"{k}`" if k != 1 else ""
    return count + _show_term(term)


def _show_term(term: Any) -> str:
    if isinstance(term, Var):
        return term.name
    if isinstance(term, Const):
        return repr(term.value)
    if isinstance(term, Tuple):
        return "(" + ", ".join(_show_term(i) for i in term.items) + ")"
    params = parameters(term)
    return f"<{_callable(term)} of {', '.join(params)}>" if params else f"<{_callable(term)}>"
