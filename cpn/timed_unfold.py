"""A timed net's unfolding, made as a simulation meets new token values.

A timed net's colour sets are often infinite (the timed protocol's ``INT``
and ``STRING``), so it cannot be unfolded ahead as :mod:`cpn.unfold` unfolds
an untimed one.  The tokens a run meets are few, though, so
:class:`TimedKernelNet` unfolds *lazily*, for :mod:`cpn.timed_kernel`:

* a **slot** per (place, value) met, numbered in the order met;
* an **element** per binding of a transition instance without its free
  variables (a *prefix*, :mod:`cpn.sim_index`) over *explored* slots: the
  transition's own enumeration run on a marking that holds every explored
  value of its input places many times, so an element is exactly a binding
  whose guard holds and whose tokens exist among the explored slots.  Its
  demand, its enumeration key (per loop of the enumeration: the slot its token
  loop matches, or the rank of its enumerated value) and, per combination of
  its free variables, its **effect**: the counter changes the Python ``apply``
  makes, in its order (per place what the input arcs take, then what the
  output arcs put), each put with its time offset (the transition's delay plus
  the arc's);
* an effect whose evaluation fails, whose delay is not a non-negative int or
  whose token is outside its colour set is marked: the kernel hands that step
  to the Python ``apply``, which raises as it does on the Python path.

The invariant is that every slot holding tokens is explored, so every enabled
binding is a known element.  A slot is explored when a token first reaches it:
the kernel stops after that step, the transitions that read its place are
enumerated for the bindings that use it, and the run goes on.  An unfolding
that keeps growing (tokens that record a time or a serial number, as in the
performance protocol) is given up before its growth costs more than the run it
serves (:data:`GROWTHS_FREE`, :data:`EFFECTS_FREE` and the rates after them).

Refused (the Python path runs them): untimed nets (:mod:`cpn.sim_kernel`),
inhibitor and reset arcs, inscriptions that read the model time ``now``, input
time inscriptions that are not ints, inscriptions that draw random numbers.

>>> from models.classic import timed_protocol
>>> kn = timed_kernel_net(timed_protocol.net())
>>> kn.labels  # the one binding over the initial marking's 14 values: (transition, prefix)
[(0, (1, 'Modellin', 100))]
>>> len(kn.slot_value), [kn.values[p][i] for p, fresh in enumerate(kn.fresh) for i in fresh]
(15, [(1, 'Modellin')])

The 15th slot is the packet its occurrence puts on ``A``, not explored yet.
"""

from __future__ import annotations

import weakref
from typing import Any

import numpy as np

from .inscriptions import NOW, Pattern, parameters
from .multiset import MultiSet, TimedMultiSet
from .randomness import random_source
from .runtime import IntOrStrSet, code_out, member_test
from .sim_index import dependency_index
from .sim_kernel import NotSimulable, _NoDraws, _pack, _value, per_net

__all__ = [
    "EFFECTS_FREE",
    "EFFECTS_PER_STEP",
    "GROWTHS_FREE",
    "GROWTH_STEPS",
    "MAX_EFFECTS",
    "MAX_WORK",
    "NotSimulable",
    "TimedKernelNet",
    "timed_kernel_net",
]

#: the most effects (element x free-variable combination) an unfolding may hold
MAX_EFFECTS = 1 << 17
#: the times an unfolding may grow before its kernels have made any step
GROWTHS_FREE = 48
#: an unfolding may grow once more every GROWTH_STEPS steps its kernels make
GROWTH_STEPS = 64
#: the effects an unfolding may hold before its kernels have made any step
EFFECTS_FREE = 12288
#: the effects more an unfolding may hold per step its kernels make
EFFECTS_PER_STEP = 8
#: the most effects the unfolding's rebuilds may write in all
MAX_WORK = 1 << 21
_SATURATED = 1 << 62  # tokens of each value in the marking an element is enumerated on
#: times (timestamps and the clock) the kernel holds: beyond, a state runs on the Python path
MAX_TIME = 1 << 61
_RANK = -(1 << 62)  # key entries below 0 are enumeration ranks (_RANK + rank), not slots

_CACHE: weakref.WeakKeyDictionary[Any, Any] = weakref.WeakKeyDictionary()


def timed_kernel_net(net: Any) -> TimedKernelNet:
    """The :class:`TimedKernelNet` of *net* (one per net, grown by every run), or
    :class:`~cpn.sim_kernel.NotSimulable`."""
    return per_net(_CACHE, net, TimedKernelNet)


def _is_int(x: Any) -> bool:
    return x.__class__ is int


def _member(v: Any, member: Any) -> bool:
    """The generated code's colour-set test (:meth:`cpn.emit._Emitter.not_member`), negated."""
    try:
        if v not in member:
            return False
    except TypeError:  # unhashable: not a token
        return False
    return not (isinstance(member, IntOrStrSet) and member.ints and v.__class__ in (bool, float))


class _Zeros:
    """The timestamps of a saturated timed value: more tokens than any demand, all ready at 0."""

    __slots__ = ()

    def __len__(self) -> int:
        return _SATURATED

    def __getitem__(self, i: int) -> int:
        return 0


def _refusal(net: Any) -> str | None:
    """Why the kernel cannot run *net*, or None."""
    if not net.is_timed:
        return f"net {net.name} is untimed (cpn.sim_kernel runs it)"
    if getattr(net, "_flat", None) is None:
        return f"net {getattr(net, 'name', net)} has no flat net"
    if not getattr(net, "_check_colours", True):
        return f"net {net.name} was built with check_colours=False"
    for comp in net._compiled:
        plan = comp.plan
        where = f"net {net.name}: transition {comp.name}"
        if plan.inhibitors or any(e.reset for e in plan.effects):
            return f"{where} has an inhibitor or reset arc"
        fns = list(plan.guard) + [plan.delay] + [d for _, ts in plan.outputs for _, _, d in ts]
        fns += [t for _, ts in plan.inputs for _, t in ts] + [t for _, ts in plan.outputs for _, t, _ in ts]
        if plan.code is not None:
            fns.append(plan.code.fn)
        for fn in fns:
            if callable(fn) and not isinstance(fn, Pattern) and NOW in parameters(fn):
                return f"{where}: an inscription reads the model time"
        for m in plan.matchers:
            if m.early is not None and not _is_int(m.early):
                return f"{where}: input time inscription {m.early!r} is not an int"
        for s in plan.steps:
            for dc in s.demands:
                if dc.early is not None and not _is_int(dc.early):
                    return f"{where}: input time inscription {dc.early!r} is not an int"
    return None


class TimedKernelNet:
    """A timed net's lazy unfolding and the kernel's arrays of it (see the module docstring)."""

    def __init__(self, net: Any) -> None:
        why = _refusal(net)
        if why is not None:
            raise NotSimulable(why)
        self.net = net
        self.index = dependency_index(net)
        places = net.places
        self.values: list[list] = [[] for _ in places]
        self.ix: list[dict] = [{} for _ in places]
        self.fresh: list[set[int]] = [set() for _ in places]  # value indexes not explored yet
        self.timed = [p.colour_set.timed for p in places]
        self.members = [member_test(p.colour_set) for p in places]
        self.sid: list[list[int]] = [[] for _ in places]  # per place and value index: the slot
        ntr = len(net.transitions)
        self.known: list[dict] = [{} for _ in range(ntr)]  # per transition: prefix -> element
        # the kernel's static arrays, appended to as the unfolding grows (slots and
        # elements numbered in the order met)
        self.flat: dict[str, list] = {name: [] for name in (
            "slot_place", "slot_timed", "el_tr", "pre_el", "pre_slot", "pre_count", "pre_early", "key_slot",
            "eff_base", "eff_esc", "op_ptr", "op_slot", "op_delta", "op_toff")}
        self.flat["op_ptr"].append(0)
        self.slot_value: list = []
        self.labels: list[tuple[int, tuple]] = []  # per element: (transition, prefix)
        self._params: dict[Any, tuple[str, ...]] = {}
        self._memo: dict = {}  # (inscription, its arguments) -> its value, for one element
        self.num_effects = 0
        self.growths = 0  # how often the unfolding grew
        self.work = 0  # the effects its rebuilds wrote
        self.steps = 0  # the steps kernels made on it
        self.failed: str | None = None  # why it may not be used any more
        self.version = 0  # bumped whenever the unfolding grows (kernel states reload)
        self._arrays: tuple | None = None
        self._early = [self._early_of(c.plan) for c in net._compiled]
        self._prefix_enums = [self._prefix_ranks(c.plan, bool(pl.extra))
                              for c, pl in zip(net._compiled, self.index.plans)]
        self.kw = max([len(k) for k in self._prefix_enums], default=0) or 1
        for p, m in enumerate(net.initial_state.marking):
            for v in m.distinct():
                self.slot(p, v)
        self.explore()

    # -- the unfolding --------------------------------------------------------
    @staticmethod
    def _early_of(plan: Any) -> dict[int, int]:
        early = {m.place: m.early for m in plan.matchers if m.early is not None}
        for s in plan.steps:
            for dc in s.demands:
                if dc.early is not None:
                    early[dc.place] = dc.early
        return early

    @staticmethod
    def _prefix_ranks(plan: Any, factored: bool) -> list:
        """Per loop of the element's enumeration (the enabling steps when the free
        variables are factored out, else all): ``(None, matcher)`` for a token loop,
        ``(variable, {value: rank})`` for an enumeration."""
        out = []
        for s in plan.steps[:plan.enabling_steps] if factored else plan.steps:
            b = s.binder
            if b is None:
                continue
            if hasattr(b, "variable"):
                out.append((b.variable, {v: i for i, v in enumerate(b.colour_set.all())}))
            else:
                out.append((None, b))
        return out

    def slot(self, p: int, v: Any) -> int:
        """The index of value *v* among place *p*'s slots (a new, unexplored slot if new)."""
        i = self.ix[p].get(v)
        if i is None:
            i = self.ix[p][v] = len(self.values[p])
            self.values[p].append(v)
            self.fresh[p].add(i)
            self.sid[p].append(len(self.slot_value))
            self.slot_value.append(v)
            self.flat["slot_place"].append(p)
            self.flat["slot_timed"].append(1 if self.timed[p] else 0)
        return i

    def _call(self, fn: Any, b: dict) -> Any:
        """``fn`` on its parameters' values in binding *b*; the results of one element's
        combinations are remembered by those values (``self._memo``: most inscriptions
        use few of the free variables, so 510 combinations take a few evaluations)."""
        ps = self._params.get(fn)
        if ps is None:
            ps = self._params[fn] = parameters(fn)
        args = tuple([b[q] for q in ps])
        key = (fn, args)
        try:
            return self._memo[key]
        except KeyError:
            r = self._memo[key] = fn(*args)
            return r
        except TypeError:  # an unhashable value
            return fn(*args)

    def _moved(self, term: Any, k: int, b: dict, output: bool = False) -> list[tuple[Any, int]] | None:
        """The ``(value, count)`` an arc term moves (as :func:`cpn.sim_kernel._tokens`), or
        None for a timed multiset on an output arc (its own time offsets: left to Python;
        on an input arc it takes its counts, as :func:`cpn.runtime.add_demand` does)."""
        if isinstance(term, Pattern):
            return [(_value(term, b), k)]
        r = self._call(term, b)
        if output and isinstance(r, TimedMultiSet):
            return None
        if isinstance(r, MultiSet):
            return [(v, n * k) for v, n in r.items()]
        return [(r, k)]

    def explore(self, occupied: Any = None, steps: int = 0) -> bool:
        """Explore the slots in *occupied* (``(place, index)`` pairs; default: every
        unexplored one): enumerate the bindings of the transitions that read their
        places that use them.  Returns whether the unfolding grew.  *steps* is how
        many steps the kernel has made on this net so far: an unfolding that keeps
        growing (a token that records a time or a serial number) is given up
        (:class:`~cpn.sim_kernel.NotSimulable`) before its growth costs more than
        the run it serves."""
        new: dict[int, set[int]] = {}
        for p, fresh in enumerate(self.fresh):
            hit = set(fresh) if occupied is None else {i for q, i in occupied if q == p} & fresh
            if hit:
                fresh -= hit
                new[p] = hit
        if not new:
            return False
        self.growths += 1
        try:
            if (self.growths > GROWTHS_FREE + steps // GROWTH_STEPS or self.work > MAX_WORK
                    or self.num_effects > EFFECTS_FREE + EFFECTS_PER_STEP * steps):
                raise NotSimulable(f"net {self.net.name}: the values its tokens take keep growing ({self.growths} "
                                   f"times new values in {steps} steps, {self.num_effects} binding elements): "
                                   f"the Python path runs it")
            for j in sorted({j for p in new for j in self.index.readers[p]}):
                self._discover(j, new)
        except NotSimulable as e:  # half grown: no kernel may use it again
            self.failed = str(e)
            try:
                _CACHE[self.net] = e
            except TypeError:
                pass
            raise
        self.version += 1
        self.work += self.num_effects
        self._arrays = None
        return True

    def _saturated(self, plan: Any, only: tuple[int, set[int]] | None) -> tuple:
        """A marking of every explored value of *plan*'s input places, many times (of
        place ``only[0]``, only the values ``only[1]``)."""
        m = list(self.net.initial_state.marking)
        zeros = _Zeros()
        for p in range(len(m)):
            if p not in plan.input_places:
                m[p] = TimedMultiSet._make({}) if self.timed[p] else MultiSet._make({})
                continue
            if only is not None and only[0] == p:
                vals = [self.values[p][i] for i in sorted(only[1])]
            else:
                vals = [v for i, v in enumerate(self.values[p]) if i not in self.fresh[p]]
            if self.timed[p]:
                m[p] = TimedMultiSet._make({v: zeros for v in vals})
            else:
                m[p] = MultiSet._make({v: _SATURATED for v in vals})
        return tuple(m)

    def _discover(self, j: int, new: dict[int, set[int]]) -> None:
        """Add the elements of transition *j* that use a value of *new* (per place, the
        value indexes explored just now); on a place with one input term, only those
        values are offered to it, so that old combinations are not enumerated again."""
        net = self.net
        plan = net._compiled[j].plan
        enum = self.index.plans[j].enum
        known = self.known[j]
        terms = dict(plan.inputs)
        hit = [p for p in plan.input_places if p in new]
        # (a single pattern term takes one value: a binding that uses a new value there is
        # found with only the new values offered; an expression may take old and new ones)
        if any(len(terms.get(p, ())) != 1 or not isinstance(terms[p][0][1], Pattern) for p in hit):
            offers: list = [None]
        else:
            offers = [(p, new[p]) for p in hit]
        trip = _NoDraws()
        try:
            with random_source(trip):
                for only in offers:
                    for prefix, _ in enum(self._saturated(plan, only)):
                        if prefix not in known:
                            known[prefix] = len(self.labels)
                            self._element(j, prefix)
        except NotSimulable:
            raise
        except Exception as e:  # noqa: BLE001 -- the Python path runs (and reports) it
            raise NotSimulable(f"net {net.name}: enumerating transition {net._compiled[j].name} "
                               f"over the values met raised {type(e).__name__}: {e}") from None
        if trip.drawn:
            raise NotSimulable(f"net {net.name}: an inscription draws random numbers")

    def _element(self, j: int, prefix: tuple) -> None:
        """Append element *prefix* of transition *j*: its demand, key and effects."""
        comp = self.net._compiled[j]
        plan = comp.plan
        pl = self.index.plans[j]
        names = plan.variables[:len(plan.variables) - len(pl.extra)]
        binding = dict(zip(names, prefix))
        dem: dict[int, int] = {}
        for p, terms in plan.inputs:
            for k, term in terms:
                for v, n in self._moved(term, k, binding) or ():
                    if n:
                        s = self.sid[p][self.ix[p][v]]
                        dem[s] = dem.get(s, 0) + n
        key = []
        for var, b in self._prefix_enums[j]:
            if var is None:
                key.append(self.sid[b.place][self.ix[b.place][_value(b.pattern, binding)]])
            else:
                key.append(_RANK + b[binding[var]])
        self._memo = {}
        effects = [self._effect(plan, {**binding, **dict(zip(pl.extra, c))}) for c in pl.combos]
        self._memo = {}
        self.num_effects += len(effects)
        if self.num_effects > MAX_EFFECTS:
            raise NotSimulable(f"net {self.net.name}: more than {MAX_EFFECTS} binding elements met")
        f = self.flat
        e = len(self.labels)
        self.labels.append((j, prefix))
        f["el_tr"].append(j)
        early = self._early[j]
        for s, n in dem.items():
            f["pre_el"].append(e)
            f["pre_slot"].append(s)
            f["pre_count"].append(n)
            f["pre_early"].append(early.get(f["slot_place"][s], 0))
        f["key_slot"].extend(key + [0] * (self.kw - len(key)))
        f["eff_base"].append(len(f["eff_esc"]))
        for ops in effects:
            f["eff_esc"].append(1 if ops is None else 0)
            for s, d, off in ops or ():
                f["op_slot"].append(s)
                f["op_delta"].append(d)
                f["op_toff"].append(off)
            f["op_ptr"].append(len(f["op_slot"]))

    def _effect(self, plan: Any, b: dict) -> tuple | None:
        """The counter changes ``(slot, delta, time offset)`` of one binding's occurrence,
        or None (left to Python)."""
        try:
            code = plan.code
            if code is not None:
                res = self._call(code.fn, b)
                if code.outputs:
                    b.update(zip(code.outputs, code_out(res, code.outputs, plan.transition)))
                    for o, ocs in zip(code.outputs, code.output_colour_sets):
                        if ocs is not None and b[o] not in ocs:
                            return None
            d = plan.delay
            td = self._call(d, b) if callable(d) else d
            if not _is_int(td) or td < 0 or td > MAX_TIME:
                return None
            ops = []
            for eff in plan.effects:
                if eff.pure_read:
                    continue
                p = eff.place
                sid, ix = self.sid[p], self.ix[p]
                for k, term in eff.takes:
                    moved = self._moved(term, k, b)
                    if moved is None:
                        return None
                    for v, n in moved:
                        if n:
                            ops.append((sid[ix[v]], -n, 0))
                member = self.members[p]
                for k, term, ad in eff.gives:
                    off = 0 if ad is None else (self._call(ad, b) if callable(ad) else ad)
                    if not _is_int(off) or off < 0 or td + off > MAX_TIME:
                        return None
                    moved = self._moved(term, k, b, output=True)
                    if moved is None:
                        return None
                    for v, n in moved:
                        if n:
                            if not _member(v, member):
                                return None
                            ops.append((sid[self.slot(p, v)], n, td + off))
            return tuple(ops)
        except Exception:  # noqa: BLE001 -- the Python apply raises it, with its context
            return None

    # -- the kernel's arrays ------------------------------------------------------
    def arrays(self) -> tuple:
        """``(S, so, kw, labels, elements, slots, transitions)`` of the unfolding as it
        stands (made once per version)."""
        if self._arrays is None:
            self._arrays = self._build()
        return self._arrays

    def _build(self) -> tuple:
        f = {name: np.asarray(v, dtype=np.int64) for name, v in self.flat.items()}
        ns = len(self.slot_value)
        ntr = len(self.net.transitions)
        ne = len(self.labels)
        tr_n = np.bincount(f["el_tr"], minlength=ntr).astype(np.int64)
        tr_lo = np.zeros(ntr, dtype=np.int64)
        tr_lo[1:] = np.cumsum(tr_n)[:-1]
        pre_ptr = np.zeros(ne + 1, dtype=np.int64)  # (the demands are appended in element order)
        pre_ptr[1:] = np.cumsum(np.bincount(f["pre_el"], minlength=ne))
        by_slot = np.argsort(f["pre_slot"], kind="stable")
        dep_ptr = np.zeros(ns + 1, dtype=np.int64)
        dep_ptr[1:] = np.cumsum(np.bincount(f["pre_slot"], minlength=ns))
        slot_new = np.zeros(ns, dtype=np.int64)
        readers = self.index.readers
        for p, fresh in enumerate(self.fresh):
            if readers[p]:
                for i in fresh:
                    slot_new[self.sid[p][i]] = 1
        by_place = np.argsort(f["slot_place"], kind="stable")
        place_ptr = np.zeros(len(self.values) + 1, dtype=np.int64)
        place_ptr[1:] = np.cumsum(np.bincount(f["slot_place"], minlength=len(self.values)))
        static = dict(
            tr_lo=tr_lo, tr_n=tr_n, tr_prio=self.index.priority, tr_mult=[pl.mult for pl in self.index.plans],
            tr_nkey=[len(k) for k in self._prefix_enums], pre_ptr=pre_ptr, pre_slot=f["pre_slot"],
            pre_count=f["pre_count"], pre_early=f["pre_early"], key_slot=f["key_slot"],
            eff_base=f["eff_base"], op_ptr=f["op_ptr"], op_slot=f["op_slot"], op_delta=f["op_delta"],
            op_toff=f["op_toff"], eff_esc=f["eff_esc"], dep_ptr=dep_ptr, dep_e=f["pre_el"][by_slot],
            slot_timed=f["slot_timed"], slot_new=slot_new, slot_place=f["slot_place"], el_tr=f["el_tr"],
            place_ptr=place_ptr, place_slot=by_place,
        )
        from ._tsim_jit import STATIC

        S, so = _pack([np.asarray(static[name], dtype=np.int64) for name in STATIC])
        return S, so, self.kw, self.labels, ne, ns, ntr
