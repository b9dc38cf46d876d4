"""The compiled net: flat instances, initial state, enabling, firing, successors.

:class:`Net` flattens a module hierarchy and compiles every transition
instance once (see :mod:`cpn.compiler`).  It is the transition-system
interface that simulation and analysis build on:

* :attr:`Net.initial_state`;
* :meth:`Net.enabled` -- the binding elements that may occur next (enabled at
  the earliest time at which anything is, and of the highest priority);
* :meth:`Net.fire` -- a pure function ``(state, binding element) -> state``;
* :meth:`Net.successors` -- all ``(binding element, state)`` pairs;
* :attr:`TransitionInstance.reads` / ``writes`` -- the places each transition
  instance reads and writes (LTSmin's dependency matrix).

>>> import cpn
>>> PH = cpn.colours.index("PH", 1, 3)
>>> p = cpn.var("p", PH)
>>> top = cpn.Module("Phil")
>>> think = top.place("Think", PH, init=PH.all())
>>> eat = top.place("Eat", PH)
>>> sticks = top.place("Sticks", PH, init=PH.all())
>>> take = top.transition("Take")
>>> _ = top.arc(think, take, p)
>>> _ = top.arc(sticks, take, lambda p: cpn.ms(p, PH.succ(p)))
>>> _ = top.arc(take, eat, p)
>>> net = cpn.Net(top)
>>> net.enabled(net.initial_state)
[(Phil'Take 1, <p=ph(1)>), (Phil'Take 1, <p=ph(2)>), (Phil'Take 1, <p=ph(3)>)]
>>> s1 = net.fire(net.initial_state, net.enabled(net.initial_state)[0])
>>> print(net.format_state(s1))
Phil'Think 1: 1`ph(2)++1`ph(3)
Phil'Eat 1: 1`ph(1)
Phil'Sticks 1: 1`ph(3)
>>> net.enabled(s1)
[]
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from .binding_plan import BindingPlan
from .compiler import CompiledTransition, compile_transition
from .constant import ConstantMemo
from .encoding import encode_state
from .succ_cache import SuccessorCache
from .errors import CPNError, ModelError, NotEnabledError, UnknownElementError
from .flatten import flatten
from .gcpause import paused_gc
from .inscriptions import Var
from .module import Module
from .multiset import MultiSet, TimedMultiSet
from .state import BindingElement, PlaceInstance, State, TransitionInstance

__all__ = ["Net"]

_SHIFT_MEMO_LIMIT = 1 << 18


class Net:
    """A hierarchical CPN, flattened and compiled.

    Parameters
    ----------
    top:
        The top module (CPN Tools: the prime page).
    declarations:
        Variables that inscriptions anywhere may name by parameter.
    check_colours:
        Check every produced token against its place's colour set (default).
    name:
        A name for reports (defaults to the top module's name).
    properties:
        Named properties the model claims, as formula texts (``{"safe":
        'AG not marked("Top\'Unsafe 1")'}``, the grammar of ``docs/ctl.md``).
        The engine only keeps them; ``cpn report`` checks them.
    """

    def __init__(
        self,
        top: Module,
        declarations: Iterable[Var] = (),
        check_colours: bool = True,
        name: str | None = None,
        properties: Mapping[str, str] | None = None,
    ) -> None:
        self.top = top
        self._check_colours = bool(check_colours)
        self.name = name or top.name
        self.properties: dict[str, str] = dict(properties or {})
        for k, v in self.properties.items():
            if not isinstance(k, str) or not isinstance(v, str):
                raise ModelError(f"net {self.name}: properties must map names to formula texts, got {k!r}: {v!r}")
        with paused_gc():  # a large net is millions of objects (cpn.gcpause)
            self._build(flatten(top), declarations, check_colours)

    def _build(self, flat: Any, declarations: Iterable[Var], check_colours: bool) -> None:
        """The instances, the compiled transitions, the initial state and the priority groups of *flat*."""
        self._flat = flat
        globals_: dict[str, Var] = {}
        for v in declarations:
            if not isinstance(v, Var):
                raise ModelError(f"net {self.name}: declarations must be variables (cpn.var), got {v!r}")
            old = globals_.get(v.name)
            if old is not None and old.colour_set is not v.colour_set:
                raise ModelError(f"net {self.name}: variable {v.name!r} declared twice with different colour sets "
                                 f"({getattr(old.colour_set, 'name', None)} and {getattr(v.colour_set, 'name', None)})")
            globals_[v.name] = v
        self.places: tuple[PlaceInstance, ...] = tuple(
            PlaceInstance(p.index, p.name, p.colour_set, p.module, p.instance, tuple(p.members)) for p in flat.places
        )
        timed_net = any(p.colour_set.timed for p in flat.places)
        memo = ConstantMemo()
        compiled = [compile_transition(flat, ft, globals_, check_colours, timed_net, memo) for ft in flat.transitions]
        self._compiled: tuple[CompiledTransition, ...] = tuple(compiled)
        self.transitions: tuple[TransitionInstance, ...] = tuple(
            TransitionInstance(c.index, c.name, ft.module.name, ft.instance, c.priority, c.variables, c.reads, c.writes)
            for c, ft in zip(compiled, flat.transitions)
        )
        for c, ti in zip(compiled, self.transitions):
            c.bind_instance(ti)  # the fused successor generator yields binding elements of ti
        for ti, ft in zip(self.transitions, flat.transitions):
            if ti.variables:  # else the instance's () already
                ti.colour_sets = tuple(_var_cs(ft, v, globals_) for v in ti.variables)  # type: ignore[attr-defined]
        self.is_timed = any(p.colour_set.timed for p in self.places)
        self._place_alias = dict(flat.aliases)
        self._trans_alias = dict(flat.transition_aliases)
        self._timed_places = tuple(p.index for p in self.places if p.colour_set.timed)
        init = []
        for p in flat.places:
            if p.colour_set.timed:
                if isinstance(p.init, TimedMultiSet):
                    init.append(p.init)
                else:
                    init.append(TimedMultiSet((v, 0) for v in p.init))
            else:
                init.append(MultiSet._make(dict(p.init.items())))
        self.initial_state = State(tuple(init), 0)
        # priority groups, highest first, for untimed enabling
        groups: dict[int, list[int]] = {}
        for c in compiled:
            groups.setdefault(c.priority, []).append(c.index)
        self._groups = [(prio, tuple(idx)) for prio, idx in sorted(groups.items())]
        self._filters = [_witness_filter(compiled, idx) for _, idx in self._groups]
        self._single_priority = len(self._groups) <= 1
        self._writes = tuple(tuple(sorted(t.writes)) for t in self.transitions)
        self._timed_flags = tuple(p.colour_set.timed for p in self.places)
        self._shift_memo: tuple = (None, {})
        self._succ_cache: Any = None

    # -- lookups ------------------------------------------------------------
    @property
    def initial_marking(self) -> State:
        return self.initial_state

    def place(self, name: str | int) -> PlaceInstance:
        """A place instance by name (``"Module'Place 1"``, any fusion member or
        port name, or the bare ``"Place"`` when unique) or index."""
        return self.places[self.place_index(name)]

    def place_index(self, name: str | int) -> int:
        if isinstance(name, int):
            if not 0 <= name < len(self.places):
                raise UnknownElementError(f"no place instance with index {name}; the net has {len(self.places)}")
            return name
        if name in self._place_alias:
            return self._place_alias[name]
        matches = {i for alias, i in self._place_alias.items()
                   if alias.rsplit(" ", 1)[0] == name or alias.split("'", 1)[1].rsplit(" ", 1)[0] == name}
        if len(matches) == 1:
            return matches.pop()
        if matches:
            names = sorted(self.places[i].name for i in matches)
            raise UnknownElementError(f"place name {name!r} is ambiguous: {names}")
        raise UnknownElementError(
            f"net {self.name} has no place {name!r}; place instances: {[p.name for p in self.places][:20]}"
        )

    def transition(self, name: str | int | TransitionInstance) -> TransitionInstance:
        """A transition instance by name (``"Module'Trans 1"`` or a unique bare name),
        index, or the instance itself (checked to belong to this net)."""
        if isinstance(name, TransitionInstance):
            if 0 <= name.index < len(self.transitions) and self.transitions[name.index] is name:
                return name
            raise UnknownElementError(f"transition instance {name.name} belongs to another net than {self.name}")
        if isinstance(name, int):
            return self.transitions[name]
        if name in self._trans_alias:
            return self.transitions[self._trans_alias[name]]
        matches = [t for t in self.transitions
                   if t.label == name or t.label.split("'", 1)[1] == name]
        if len(matches) == 1:
            return matches[0]
        if matches:
            raise UnknownElementError(f"transition name {name!r} is ambiguous: {[t.name for t in matches]}")
        raise UnknownElementError(
            f"net {self.name} has no transition {name!r}; transition instances: "
            f"{[t.name for t in self.transitions][:20]}"
        )

    def source(self, transition: str | int | TransitionInstance) -> str:
        """The generated Python source of a transition instance."""
        return self._compiled[self.transition(transition).index].source

    def binding_plan(self, transition: str | int | TransitionInstance) -> BindingPlan:
        """The binding plan of a transition instance (:mod:`cpn.binding_plan`; ``print`` it)."""
        return self._compiled[self.transition(transition).index].plan

    # -- states -------------------------------------------------------------
    def state(self, marking: Mapping[str, Any], time: Any = 0) -> State:
        """A state from ``{place name: multiset or iterable}``; absent places are empty."""
        ms_ = [MultiSet() if not p.colour_set.timed else TimedMultiSet() for p in self.places]
        for name, tokens in marking.items():
            i = self.place_index(name)
            cs = self.places[i].colour_set
            if isinstance(tokens, TimedMultiSet):
                m = tokens
            else:
                m = tokens if isinstance(tokens, MultiSet) else MultiSet(list(tokens))
                if cs.timed:
                    m = TimedMultiSet((v, time) for v in m)
            for v in m.distinct():
                cs.check(v, f"place {self.places[i].name}")
            ms_[i] = m
        return State(tuple(ms_), time)

    def tokens(self, state: State, place: str | int) -> MultiSet:
        """The multiset on a place instance."""
        return state.marking[self.place_index(place)]

    def marking(self, state: State) -> dict[str, MultiSet]:
        """``{place instance name: multiset}`` for the non-empty places."""
        return {p.name: m for p, m in zip(self.places, state.marking) if m}

    def format_state(self, state: State, empty: bool = False) -> str:
        """The marking in CPN Tools' text, one place instance per line."""
        lines = []
        for p, m in zip(self.places, state.marking):
            if m or empty:
                lines.append(f"{p.name}: {m.text(p.colour_set.show, p.colour_set.key)}")
        if self.is_timed:
            lines.append(f"time: {state.time}")
        return "\n".join(lines)

    def format_binding(self, be: BindingElement) -> str:
        """A binding element as CPN Tools prints it, values shown by their colour sets."""
        t = be.transition
        css = getattr(t, "colour_sets", (None,) * len(t.variables))
        inner = ",".join(
            f"{k}={cs.show(v) if cs is not None else repr(v)}" for k, v, cs in zip(t.variables, be.values, css)
        )
        return f"({t.name}, <{inner}>)"

    def condense(self, state: State) -> State:
        """Time condensation (the time-equivalence method): model time set to 0,
        timestamps made relative to it, those in the past set to 0."""
        if not self.is_timed:
            return state
        now = state.time
        marking = state.marking
        m = None
        for i in self._timed_places:
            x = marking[i]
            if x:
                y = x.shifted(-now, 0)
                if y is not x:  # shifted() returns the multiset itself when nothing moves
                    if m is None:
                        m = list(marking)
                    m[i] = y
        if m is None:
            return state if not now else State(marking, 0)
        return State(tuple(m), 0)

    # -- enabling and firing -------------------------------------------------
    def enabled(self, state: State) -> list[BindingElement]:
        """The binding elements that may occur next in *state*.

        Untimed: those enabled, of the highest priority.  Timed: those enabled
        at the earliest time ``t >= state.time`` at which any is (see
        :meth:`enabling_time`), then of the highest priority.
        """
        return [be for be, _ in self._enabled_timed(state)[1]] if self.is_timed else self._enabled_untimed(state.marking)

    def _enabled_untimed(self, marking: tuple) -> list[BindingElement]:
        comp = self._compiled
        trs = self.transitions
        BE = BindingElement
        for g, (_, group) in enumerate(self._groups):
            out = []
            for i in _candidates(self._filters[g], group, marking):
                t = trs[i]
                for b in comp[i].enum(marking):
                    out.append(BE(t, b))
            if out:
                return out
        return []

    def _enabled_timed(self, state: State) -> tuple[Any, list]:
        now = state.time
        found = []
        comp = self._compiled
        trs = self.transitions
        for c in comp:
            t = trs[c.index]
            for b, rt in c.enum(state.marking):
                found.append((BindingElement(t, b), rt if rt > now else now))
        if not found:
            return None, []
        tmin = min(rt for _, rt in found)
        ready = [(be, rt) for be, rt in found if rt <= tmin]
        if not self._single_priority:
            best = min(be.transition.priority for be, _ in ready)
            ready = [(be, rt) for be, rt in ready if be.transition.priority == best]
        return tmin, ready

    def enabling_time(self, state: State) -> Any:
        """The earliest model time ``>= state.time`` at which a binding element is
        enabled, or ``None`` in a dead marking."""
        if not self.is_timed:
            return state.time if self._enabled_untimed(state.marking) else None
        return self._enabled_timed(state)[0]

    def enabled_at(self, state: State) -> tuple[Any, list[BindingElement]]:
        """``(time, binding elements)``: what may occur next and at which model time.

        For an untimed net the time is ``state.time``; in a dead marking the
        result is ``(None, [])``.
        """
        if not self.is_timed:
            bes = self._enabled_untimed(state.marking)
            return (state.time if bes else None), bes
        t, ready = self._enabled_timed(state)
        return t, [be for be, _ in ready]

    def occur(self, state: State, be: BindingElement, time: Any = None) -> State:
        """The state after *be* occurs at *time* (default: ``state.time``), **unchecked**.

        For simulators that took *be* from :meth:`enabled_at`; use :meth:`fire`
        for a checked occurrence.
        """
        t = state.time if time is None else time
        return State(self._compiled[be.transition.index].apply(state.marking, be.values, t), t)

    def is_enabled(self, state: State, be: BindingElement) -> bool:
        return be in self.enabled(state)

    def fire(self, state: State, be: BindingElement) -> State:
        """The state after *be* occurs in *state* (checked: *be* must be enabled)."""
        if self.is_timed:
            t, ready = self._enabled_timed(state)
            if not any(b == be for b, _ in ready):
                raise NotEnabledError(
                    f"binding element {self.format_binding(be)} is not enabled in this state "
                    f"(model time {state.time}; enabled: {[self.format_binding(b) for b, _ in ready][:10]})"
                )
            return self._occur(state, be, t)
        if be not in self._enabled_untimed(state.marking):
            raise NotEnabledError(
                f"binding element {self.format_binding(be)} is not enabled in this state "
                f"(enabled: {[self.format_binding(b) for b in self.enabled(state)][:10]})"
            )
        return State(self._compiled[be.transition.index].apply(state.marking, be.values, 0), 0)

    def _occur(self, state: State, be: BindingElement, t: Any) -> State:
        return State(self._compiled[be.transition.index].apply(state.marking, be.values, t), t)

    def successors(self, state: State) -> list[tuple[BindingElement, State]]:
        """All ``(binding element, successor state)`` pairs of *state*."""
        if not self.is_timed:
            m = state[0]
            comp = self._compiled
            for g, (_, group) in enumerate(self._groups):
                out: list = []
                for i in _candidates(self._filters[g], group, m):
                    out.extend(comp[i].succ(m))
                if out:
                    return out
            return []
        t, ready = self._enabled_timed(state)
        return [(be, self._occur(state, be, t)) for be, _ in ready]

    def successor_keys(self, marking: tuple, key: tuple, store: Any,
                       condense: bool = False) -> list[tuple[tuple, tuple]]:
        """The successors of a state in a state store's terms: what explorers call.

        *marking* is made of the store's canonical multisets and *key* is its
        store key (one id per place, then the time).  Returns
        ``((transition instance, values), successor key)`` pairs: the
        successors of :meth:`successors`, in its order, their multisets
        interned in ``store.tables`` (per place, ``intern(multiset)`` and
        ``intern_counts(counts, hash)``, see :class:`analysis.explore.store.PlaceTable`;
        ``store.interners`` lists the ``intern_counts`` of each place).
        ``(transition, values)`` equals (and hashes like) the
        :class:`BindingElement`.  With *condense*, successors are condensed
        (:meth:`condense`).

        For untimed nets the generated code fires and interns in one go, so
        a successor that is already known costs no multiset or state object,
        and a :class:`cpn.succ_cache.SuccessorCache` replays what a transition
        yielded for the same multisets on its input places.
        A subclass that overrides :meth:`successors` (a reduction, a filter)
        is honoured: its successors are keyed instead.
        """
        if (not self.is_timed and type(self).successors is _NET_SUCCESSORS
                and "successors" not in self.__dict__):
            cache = self._succ_cache
            if cache is None or cache.store is not store:
                cache = self._succ_cache = SuccessorCache(self, store)
            fns = cache.fns
            for fil, (_, group) in zip(self._filters, self._groups):
                out: list = []
                for i in group if fil is None else _candidates(fil, group, marking):
                    fns[i](marking, key, out)
                if out:
                    return out
            return []
        out = self.successors(State(marking, key[-1]))
        if condense and self.is_timed:
            return self._condensed_keys(out, marking, key, store)
        tables = store.tables
        writes = self._writes
        res = []
        for be, s in out:
            mk = s[0]
            k = list(key)
            for i in writes[be[0].index]:
                x = mk[i]
                if x is not marking[i]:
                    k[i] = tables[i].intern(x)
            k[-1] = s[1]
            res.append((be, tuple(k)))
        return res

    def _condensed_keys(self, out: list, marking: tuple, key: tuple, store: Any) -> list:
        """Successors condensed in store terms: what :meth:`condense` does (time 0,
        timestamps of timed places shifted by the successor's time, floored at 0),
        with the shift of a place the occurrence did not touch memoised per
        (place, canonical multiset id, time): few distinct triples, most of the shifts."""
        tables = store.tables
        memo = self._shift_memo
        if memo[0] is not store:
            memo = self._shift_memo = (store, {})
        shifts = memo[1]
        timed = self._timed_flags
        writes = self._writes
        places = range(len(self.places))
        res = []
        for be, s in out:
            mk, t = s
            k = list(key)
            touched = writes[be[0].index]
            for i in places:
                x = mk[i]
                if timed[i]:
                    if x is marking[i]:  # untouched: the parent's canonical multiset
                        mkey = (i, key[i], t)
                        j = shifts.get(mkey)
                        if j is None:
                            if len(shifts) >= _SHIFT_MEMO_LIMIT:
                                shifts.clear()
                            j = shifts[mkey] = tables[i].intern(x.shifted(-t, 0))
                        k[i] = j
                    else:
                        k[i] = tables[i].intern(x.shifted(-t, 0))
                elif i in touched and x is not marking[i]:
                    k[i] = tables[i].intern(x)
            k[-1] = 0
            res.append((be, tuple(k)))
        return res

    def encode(self, state: State) -> bytes:
        """The canonical bytes of *state* (:func:`cpn.encoding.encode_state`): equal
        states give equal bytes in every process."""
        return encode_state(state)

    def binding_element(self, transition: str | int, **binding: Any) -> BindingElement:
        """Make a binding element from a transition name and variable values."""
        t = self.transition(transition)
        missing = [v for v in t.variables if v not in binding]
        extra = [k for k in binding if k not in t.variables]
        if missing or extra:
            raise ModelError(
                f"transition {t.name} has variables {list(t.variables)}; missing {missing}, unknown {extra}"
            )
        return BindingElement(t, tuple(binding[v] for v in t.variables))

    def __repr__(self) -> str:
        kind = "timed " if self.is_timed else ""
        return f"<{kind}net {self.name}: {len(self.places)} place instances, {len(self.transitions)} transition instances>"


def _var_cs(ft: Any, name: str, globals_: dict) -> Any:
    for v in ft.decl.variables:
        if v.name == name:
            return v.colour_set
    v = ft.module._declared.get(name) or globals_.get(name)
    return v.colour_set if v is not None else None


#: a priority group of at least this many transition instances skips those whose witness place is empty
_FILTER_MIN = 64


def _witness_filter(compiled: Any, group: tuple[int, ...]) -> tuple[tuple, tuple] | None:
    """For a large priority group: ``(always, ((place, transitions), ...))``.

    Each transition instance with an input place that must not be empty for
    it to be enabled (its generated code returns at once when it is: a place
    of the plan's ``nonempty``) is listed under the first such place, its
    *witness*; the others are always tried.  In a marking, only the listed
    transitions of the non-empty places need to be tried: the others yield
    nothing.  None for a small group (trying them all is as fast)."""
    if len(group) < _FILTER_MIN:
        return None
    always: list[int] = []
    by_place: dict[int, list[int]] = {}
    for i in group:
        c = compiled[i]
        if c.constant is not None:
            witness = c.constant.demands[0][0] if c.constant.demands else None
        else:
            witness = c.plan.nonempty[0] if c.plan.nonempty else None
        if witness is None:
            always.append(i)
        else:
            by_place.setdefault(witness, []).append(i)
    return tuple(always), tuple((p, tuple(ts)) for p, ts in sorted(by_place.items()))


def _candidates(fil: tuple | None, group: tuple[int, ...], marking: tuple) -> Any:
    """The transition instances of *group* that may be enabled in *marking*, in index order."""
    if fil is None:
        return group
    always, by_place = fil
    out = list(always)
    for p, ts in by_place:
        if marking[p]._d:
            out.extend(ts)
    out.sort()
    return out


_NET_SUCCESSORS = Net.successors
