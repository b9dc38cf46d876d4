"""Modules (CPN Tools: pages): places, transitions, arcs and substitution transitions.

A module is data: it records what the modeller declares and checks names and
arcs as they are added.  Flattening into place and transition instances and
compiling happen in :class:`cpn.Net`.

>>> from cpn import colours, var, ms
>>> PH = colours.index("PH", 1, 3)
>>> p = var("p", PH)
>>> top = Module("Philosophers")
>>> think = top.place("Think", PH, init=PH.all())
>>> eat = top.place("Eat", PH)
>>> t = top.transition("Start")
>>> _ = top.arc(think, t, p)
>>> _ = top.arc(t, eat, p)
>>> [pl.name for pl in top.places], [tr.name for tr in top.transitions]
(['Think', 'Eat'], ['Start'])
>>> top.place("Think", PH)
Traceback (most recent call last):
...
cpn.errors.ModelError: module Philosophers already has a place named 'Think'
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from .colours import ColourSet
from .errors import HierarchyError, ModelError
from .inscriptions import P_NORMAL, Tuple, Var, term_list
from .multiset import MultiSet, TimedMultiSet

__all__ = ["Module", "Place", "Transition", "Arc", "Substitution", "PORT_KINDS"]

#: the values of ``Module.place(..., port=)``: an input, output or input/output port
PORT_KINDS = ("in", "out", "io")


@dataclass(eq=False, repr=False)
class Place:
    """A place of a module (not yet an instance)."""

    module: "Module"
    name: str
    colour_set: ColourSet
    init: MultiSet
    port: str | None = None
    fusion: str | None = None

    def __repr__(self) -> str:
        extra = f", port={self.port}" if self.port else ""
        extra += f", fusion={self.fusion!r}" if self.fusion else ""
        return f"<place {self.module.name}'{self.name} : {self.colour_set.name}{extra}>"


@dataclass(eq=False, repr=False)
class Transition:
    """A transition of a module, with its guard, code segment, delay and priority."""

    module: "Module"
    name: str
    guard: tuple[Callable, ...] = ()
    code: Callable | None = None
    outputs: tuple[str, ...] = ()
    delay: Any = 0
    priority: int = P_NORMAL
    variables: tuple[Var, ...] = ()

    def __repr__(self) -> str:
        return f"<transition {self.module.name}'{self.name}>"


@dataclass(eq=False, repr=False)
class Arc:
    """An arc between a place and a transition.

    ``kind`` is ``"in"`` (place to transition), ``"out"`` (transition to
    place), ``"inhibitor"`` or ``"reset"``.
    """

    place: Place
    transition: Transition
    kind: str
    inscription: Any = None
    delay: Any = None
    weight: int = 1

    def __repr__(self) -> str:
        return f"<{self.kind} arc {self.place.name} - {self.transition.name}>"


@dataclass(eq=False, repr=False)
class Substitution:
    """A substitution transition: an instance of *submodule* whose ports are
    assigned to socket places of the enclosing module."""

    module: "Module"
    name: str
    submodule: "Module"
    assignment: dict[str, Place] = field(default_factory=dict)

    def __repr__(self) -> str:
        return f"<substitution transition {self.module.name}'{self.name} -> {self.submodule.name}>"


class Module:
    """A module (CPN Tools: page) of a hierarchical net."""

    def __init__(self, name: str, declarations: Iterable[Var] = ()) -> None:
        if not isinstance(name, str) or not name or "'" in name:
            raise ModelError(f"a module needs a non-empty name without quotes, got {name!r}")
        self.name = name
        self._places: dict[str, Place] = {}
        self._transitions: dict[str, Transition] = {}
        self._substitutions: dict[str, Substitution] = {}
        self._arcs: list[Arc] = []
        self._declared: dict[str, Var] = {}
        for v in declarations:
            self.declare(v)

    # -- views ------------------------------------------------------------
    @property
    def places(self) -> tuple[Place, ...]:
        return tuple(self._places.values())

    @property
    def transitions(self) -> tuple[Transition, ...]:
        return tuple(self._transitions.values())

    @property
    def substitutions(self) -> tuple[Substitution, ...]:
        return tuple(self._substitutions.values())

    @property
    def arcs(self) -> tuple[Arc, ...]:
        return tuple(self._arcs)

    @property
    def ports(self) -> tuple[Place, ...]:
        return tuple(p for p in self._places.values() if p.port)

    @property
    def declared(self) -> Mapping[str, Var]:
        return dict(self._declared)

    def __repr__(self) -> str:
        return (
            f"<module {self.name}: {len(self._places)} places, {len(self._transitions)} transitions, "
            f"{len(self._substitutions)} substitution transitions>"
        )

    # -- declarations -----------------------------------------------------
    def declare(self, *variables: Var) -> None:
        """Declare variables that inscriptions of this module may name by parameter."""
        for v in variables:
            if not isinstance(v, Var):
                raise ModelError(f"module {self.name}: declare() takes variables, got {v!r}")
            old = self._declared.get(v.name)
            if old is not None and old.colour_set is not v.colour_set:
                raise ModelError(
                    f"module {self.name}: variable {v.name!r} declared twice with different colour sets "
                    f"({old.colour_set.name if old.colour_set is not None else None} and "
                    f"{v.colour_set.name if v.colour_set is not None else None})"
                )
            self._declared[v.name] = v

    def _check_name(self, name: str, what: str) -> None:
        if not isinstance(name, str) or not name or "'" in name:
            raise ModelError(f"module {self.name}: a {what} needs a non-empty name without quotes, got {name!r}")
        if name in self._places and what == "place":
            raise ModelError(f"module {self.name} already has a place named {name!r}")
        if what != "place" and (name in self._transitions or name in self._substitutions):
            raise ModelError(f"module {self.name} already has a transition named {name!r}")

    def place(
        self,
        name: str,
        colour_set: ColourSet,
        init: Any = None,
        port: str | None = None,
        fusion: str | None = None,
    ) -> Place:
        """Add a place.

        ``init`` is a multiset, or an iterable of tokens (a ``list``, ``tuple``
        such as ``PH.all()``, ``set`` or ``range``).  ``port`` is ``"in"``,
        ``"out"`` or ``"io"`` for a port place; ``fusion`` names a fusion set.
        """
        self._check_name(name, "place")
        if not isinstance(colour_set, ColourSet):
            raise ModelError(
                f"place {self.name}'{name}: expected a colour set, got {colour_set!r} "
                f"of type {type(colour_set).__name__}"
            )
        if port is not None and port not in PORT_KINDS:
            raise ModelError(f"place {self.name}'{name}: port must be one of {PORT_KINDS}, got {port!r}")
        if port is not None and fusion is not None:
            raise HierarchyError(f"place {self.name}'{name}: a port place cannot also be in fusion set {fusion!r}")
        pl = Place(self, name, colour_set, _initial(init, f"place {self.name}'{name}", colour_set), port, fusion)
        self._places[name] = pl
        return pl

    def transition(
        self,
        name: str,
        guard: Callable | Iterable[Callable] | None = None,
        code: Callable | None = None,
        outputs: Iterable[str] | str = (),
        delay: Any = 0,
        priority: int = P_NORMAL,
        variables: Iterable[Var] = (),
    ) -> Transition:
        """Add a transition.

        ``guard``: a callable or a list of callables (all must hold).
        ``code``: the code segment, a callable of input variables; ``outputs``
        names the variables it binds.  ``delay``: number or callable (the
        CPN Tools ``@+d`` of the transition).  ``priority``: smaller is higher
        (``P_HIGH`` = 100, ``P_NORMAL`` = 1000, ``P_LOW`` = 10000).
        ``variables``: declarations of variables used only by parameter name.
        """
        self._check_name(name, "transition")
        if (guard is None and code is None and outputs == () and variables == () and type(delay) is int
                and delay == 0 and type(priority) is int):
            tr = Transition(self, name, (), None, (), delay, priority, ())  # nothing to check: the common case
            self._transitions[name] = tr
            return tr
        where = f"transition {self.name}'{name}"
        if guard is None:
            guards: tuple = ()
        elif callable(guard):
            guards = (guard,)
        elif isinstance(guard, (str, bytes)) or not isinstance(guard, Iterable):
            raise ModelError(
                f"{where}: guard = {guard!r} ({type(guard).__name__}); expected a callable returning a bool "
                f"(e.g. lambda x: x > 0), a list of them, or None"
            )
        else:
            guards = tuple(guard)
        for g in guards:
            if not callable(g):
                raise ModelError(f"{where}: a guard must be a callable, got {g!r}")
        if code is not None and not callable(code):
            raise ModelError(f"{where}: the code segment must be a callable, got {code!r}")
        if isinstance(outputs, str):
            outputs = (outputs,)
        outputs = tuple(outputs)
        if outputs and code is None:
            raise ModelError(f"{where}: outputs {outputs} given without a code segment")
        if not isinstance(priority, int) or isinstance(priority, bool):
            raise ModelError(f"{where}: priority must be an int (smaller is higher), got {priority!r}")
        if not callable(delay) and not _is_number(delay):
            raise ModelError(f"{where}: delay must be a number or a callable, got {delay!r}")
        if _is_number(delay) and not 0 <= delay < math.inf:
            raise ModelError(f"{where}: {_bad_delay(delay)}")
        tr = Transition(self, name, guards, code, outputs, delay, priority, tuple(variables))
        self._transitions[name] = tr
        return tr

    def substitute(self, name: str, submodule: "Module", assignment: Mapping[str, Any] | None = None) -> Substitution:
        """Add a substitution transition instantiating *submodule*.

        ``assignment`` maps each port of *submodule* (by name, or the
        :class:`Place`) to a socket place of this module (a :class:`Place`
        or its name).
        """
        self._check_name(name, "transition")
        if not isinstance(submodule, Module):
            raise HierarchyError(
                f"substitution transition {self.name}'{name}: expected a Module, got {submodule!r}"
            )
        assign: dict[str, Place] = {}
        for port, socket in (assignment or {}).items():
            pname = port.name if isinstance(port, Place) else port
            if pname not in submodule._places:
                raise HierarchyError(
                    f"substitution transition {self.name}'{name}: module {submodule.name} has no place {pname!r}"
                )
            if not submodule._places[pname].port:
                raise HierarchyError(
                    f"substitution transition {self.name}'{name}: place {submodule.name}'{pname} is not a port"
                )
            assign[pname] = self._resolve_place(socket, f"substitution transition {self.name}'{name}")
        sub = Substitution(self, name, submodule, assign)
        self._substitutions[name] = sub
        return sub

    # -- arcs ---------------------------------------------------------------
    def _resolve_place(self, p: Any, where: str) -> Place:
        if isinstance(p, Place):
            if p.module is not self:
                raise ModelError(f"{where}: place {p.module.name}'{p.name} belongs to another module")
            return p
        if isinstance(p, str) and p in self._places:
            return self._places[p]
        raise ModelError(f"{where}: module {self.name} has no place {p!r}")

    def _resolve_transition(self, t: Any, where: str) -> Transition:
        if isinstance(t, Transition):
            if t.module is not self:
                raise ModelError(f"{where}: transition {t.module.name}'{t.name} belongs to another module")
            return t
        if isinstance(t, str) and t in self._transitions:
            return self._transitions[t]
        if isinstance(t, str) and t in self._substitutions or isinstance(t, Substitution):
            raise ModelError(
                f"{where}: {t!r} is a substitution transition; connect its module through port places instead"
            )
        raise ModelError(f"{where}: module {self.name} has no transition {t!r}")

    def arc(self, source: Any, target: Any, inscription: Any = None, delay: Any = None, both: bool = False) -> Arc:
        """Add an arc; its direction is given by the order of *source* and *target*.

        From a place to a transition: an input arc; the other way: an output
        arc, which may have a ``delay`` (CPN Tools ``@+d``: produced tokens get
        timestamp now + d).  A ``delay`` on an input arc from a timed place is
        CPN Tools' input-arc time inscription: its tokens may be taken up to
        ``d`` time units before their timestamps.  ``both=True``
        makes a double arc (CPN Tools BOTHDIR): the inscription is consumed and
        produced again.  An inscription of ``None`` means one unit token ``()``.
        """
        src_is_place = isinstance(source, Place) or (isinstance(source, str) and source in self._places)
        where = f"module {self.name}: arc {getattr(source, 'name', source)} -> {getattr(target, 'name', target)}"
        tgt_is_place = isinstance(target, Place) or (isinstance(target, str) and target in self._places)
        if not src_is_place and not tgt_is_place:
            names = [n for n in (source, target) if isinstance(n, str)]
            raise ModelError(
                f"{where}: an arc joins a place and a transition, but module {self.name} has no place "
                + " or ".join(repr(n) for n in names or [source, target])
            )
        if src_is_place and tgt_is_place:
            raise ModelError(f"{where}: both ends are places; an arc joins a place and a transition")
        if inscription is None:
            inscription = ()
        terms = term_list(inscription)  # validates early
        if src_is_place:
            pl = self._resolve_place(source, where)
            tr = self._resolve_transition(target, where)
            if delay is not None and not both and (not _is_number(delay) or not 0 <= delay < math.inf):
                raise ModelError(
                    f"{where}: the time inscription of an input arc must be a non-negative number (finite), got {delay!r}"
                )
            arc = Arc(pl, tr, "in", inscription, None if both else delay)
            self._arcs.append(arc)
            if both:
                self._arcs.append(Arc(pl, tr, "out", inscription, delay))
        else:
            tr = self._resolve_transition(source, where)
            pl = self._resolve_place(target, where)
            if delay is not None and not callable(delay) and not _is_number(delay):
                raise ModelError(f"{where}: delay must be a number or a callable, got {delay!r}")
            if _is_number(delay) and not 0 <= delay < math.inf:
                raise ModelError(f"{where}: {_bad_delay(delay)}")
            arc = Arc(pl, tr, "out", inscription, delay)
            self._arcs.append(arc)
            if both:
                self._arcs.append(Arc(pl, tr, "in", inscription))
        self._note_vars(terms)
        return arc

    def add_arcs(self, arcs: Iterable[tuple[Any, Any, Any]]) -> None:
        """Add many arcs at once: each ``(source, target, inscription)`` as ``arc(source, target, inscription)``.

        The same arcs, in the same order, with the same checks and errors as one
        :meth:`arc` call each; faster for a large net (a P/T net read from PNML):
        an arc between a :class:`Place` and a :class:`Transition` of this module
        has its inscription checked once per inscription object.

        >>> from cpn import UNIT
        >>> m = Module("M")
        >>> a, t = m.place("A", UNIT), m.transition("T")
        >>> m.add_arcs([(a, t, None), (t, a, None), ("A", "T", None)])
        >>> m.arcs
        (<in arc A - T>, <out arc A - T>, <in arc A - T>)
        """
        seen: dict[int, Any] = {}  # id -> an inscription already checked (kept alive, so the id is its own)
        append = self._arcs.append
        for source, target, inscription in arcs:
            ts, tt = type(source), type(target)
            if ts is Place and tt is Transition and source.module is self and target.module is self:
                pl, tr, kind = source, target, "in"
            elif ts is Transition and tt is Place and source.module is self and target.module is self:
                pl, tr, kind = target, source, "out"
            else:
                self.arc(source, target, inscription)
                continue
            if inscription is None:
                inscription = ()
            if seen.get(id(inscription)) is not inscription:
                self._note_vars(term_list(inscription))  # validates, as arc() does
                seen[id(inscription)] = inscription
            append(Arc(pl, tr, kind, inscription, None))

    def both(self, place: Any, transition: Any, inscription: Any = None) -> Arc:
        """A double arc (consume and produce the same tokens)."""
        return self.arc(place, transition, inscription, both=True)

    def inhibitor(self, place: Any, transition: Any, weight: int = 1) -> Arc:
        """An inhibitor arc: *transition* is enabled only while *place* holds fewer than *weight* tokens."""
        where = f"module {self.name}: inhibitor arc"
        if not isinstance(weight, int) or weight < 1:
            raise ModelError(f"{where}: weight must be a positive int, got {weight!r}")
        arc = Arc(self._resolve_place(place, where), self._resolve_transition(transition, where), "inhibitor", weight=weight)
        self._arcs.append(arc)
        return arc

    def reset(self, place: Any, transition: Any) -> Arc:
        """A reset arc: firing *transition* empties *place*."""
        where = f"module {self.name}: reset arc"
        arc = Arc(self._resolve_place(place, where), self._resolve_transition(transition, where), "reset")
        self._arcs.append(arc)
        return arc

    def _note_vars(self, terms: list[tuple[int, Any]]) -> None:
        for _, term in terms:
            for v in _pattern_vars(term):
                if v.name not in self._declared:
                    self._declared[v.name] = v


def _pattern_vars(term: Any) -> list[Var]:
    if isinstance(term, Var):
        return [term]
    if isinstance(term, Tuple):
        out = []
        for i in term.items:
            out.extend(_pattern_vars(i))
        return out
    return []


def _bad_delay(delay: float) -> str:
    what = "negative delay" if delay < 0 else "delay"
    return f"{what} {delay!r}; expected a finite number >= 0"


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _initial(init: Any, where: str, cs: ColourSet) -> MultiSet:
    if init is None:
        return MultiSet()
    if isinstance(init, TimedMultiSet):
        if not cs.timed:
            raise ModelError(f"{where}: a timed initial marking for the untimed colour set {cs.name}")
        tokens = list(init.timed_items())
    elif isinstance(init, MultiSet):
        tokens = None
        ms_ = init
    elif isinstance(init, (list, tuple, set, frozenset, range)) or hasattr(init, "__iter__") and not isinstance(init, (str, bytes, dict)):
        ms_ = MultiSet(list(init))
        tokens = None
    else:
        raise ModelError(
            f"{where}: the initial marking must be a multiset or an iterable of tokens, got {init!r}; "
            f"for a single token write ms({init!r})"
        )
    if isinstance(init, TimedMultiSet):
        for v, _ in tokens:  # type: ignore[union-attr]
            cs.check(v, f"{where}, initial marking")
        return init
    for v in ms_.distinct():
        cs.check(v, f"{where}, initial marking")
    return ms_
