"""Emitters: a binding plan (:mod:`cpn.binding_plan`) written as Python source.

One transition instance's functions, each chosen by a :class:`Mode`:

* ``enum(M)`` (:attr:`Mode.ENUM`) yields the enabled bindings (value tuples
  in the order of the plan's variables; for a timed net ``(binding, ready
  time)``): the plan's steps as nested loops, each check right after the loop
  that binds its last variable, ``continue`` (or, before any loop,
  ``return``) when it fails;
* ``apply(M, b, now)`` (:attr:`Mode.APPLY`) returns the marking tuple after
  binding *b* occurs: the code segment, then the plan's effects, one new
  multiset per written place (untimed: its hash updated, not recomputed;
  timed: its hash made when first asked for);
* ``succ(M)`` (:attr:`Mode.SUCC`, untimed nets) is the enumeration fused with
  firing, yielding ``(binding element, state)``;
* ``explore(I, X, M, PK, O)`` (:attr:`Mode.EXPLORE`, untimed nets) is fused too
  and interns the written places through a state store's per-place
  ``intern_counts(counts, hash) -> id`` functions *I*, with memos *X*
  (:class:`PlaceMemo`: old id -> values moved -> new id) for the places the
  plan marks ``memo``; it appends ``((transition, values), successor key)``
  to the list *O* (a plain function, not a generator: an explorer wants the
  list, and a generator's resumption per successor cost more than the
  append), the key written as one tuple display for a net of at most
  :data:`KEY_TUPLE_PLACES` places;
* ``prefix(M)`` (:attr:`Mode.PREFIX`, when the plan has
  :attr:`~cpn.binding_plan.BindingPlan.occurrence_enumerations`) is ``enum``
  cut before those trailing free variables that no guard or input arc uses:
  it yields the enabled values of the plan's ``prefix_variables`` (timed:
  ``(prefix, ready time)``); each stands for the bindings ``prefix + c``
  for every ``c`` of the product of those variables' colour sets, the order
  in which ``enum`` yields them.  The simulator counts them without listing.

:func:`generate` writes all of them and compiles them into one namespace.
"""

# Long by design: one emitter per part of a binding plan, shared by the modes; split by mode, each mode would repeat them.

from __future__ import annotations

import enum
import itertools
from collections.abc import Callable
from typing import Any

from .binding_plan import BindingPlan, DemandCheck, Enumeration, Matcher, PlaceEffect, component_colour_set
from .colours import ColourSet, membership_code, product_components, values_within
from .errors import CPNError, InscriptionError
from .flatten import same_colour_set
from .inscriptions import NOW, Const, Pattern, Tuple, Var, parameters
from .multiset import MultiSet, TimedMultiSet, _items_hash, _token_memo, token_hash
from .runtime import (
    FastMember, IntOrStrSet, add_demand, add_expr, add_untimed, code_out, colour_error, covers, delay_error, explain,
    guard_bool, guard_label, in_context, input_in_colour_set, is_number, member_test, nonneg, output_error,
    put_timed, ready_time, sub_expr, sub_timed,
)
from .state import BindingElement, State

__all__ = ["Mode", "generate", "MEMO_LIMIT", "KEY_TUPLE_PLACES", "PlaceMemo"]

MEMO_LIMIT = 1 << 17  # entries of one place's memo in explore(); emptied when full
KEY_TUPLE_PLACES = 32  # up to this many places, explore() writes the successor key as one tuple display


class PlaceMemo(dict):
    """One place's memo in ``explore()``: old id -> {values moved -> new id}.

    The inner dict of the parent's id is looked up once per call, so an
    occurrence looks its values up alone (no key tuple to build and hash);
    :attr:`entries` counts the inner entries, and the memo is emptied when
    they reach :data:`MEMO_LIMIT`, so that its memory stays bounded.

    >>> m = PlaceMemo()
    >>> m.setdefault(7, {})["a"] = 8; m.entries += 1
    >>> m, m.entries
    ({7: {'a': 8}}, 1)
    """

    __slots__ = ("entries",)

    def __init__(self) -> None:
        super().__init__()
        self.entries = 0


_NO_MEMO: dict = {}  # the inner memo of an id not seen yet (never written)


class Mode(enum.Enum):
    """Which function of a transition instance an emitter writes."""

    ENUM = "enum"        # the enabled bindings
    APPLY = "apply"      # the marking after one occurrence
    SUCC = "succ"        # enumeration fused with firing: (binding element, state)
    EXPLORE = "explore"  # fused, and interning the written places in a store: ((transition, values), key)
    PREFIX = "prefix"    # the enabled prefixes: enum without the trailing occurrence-only enumerations

    @property
    def fused(self) -> bool:
        """Fires inside the enumeration's loops (input places' dicts already at hand)."""
        return self in (Mode.SUCC, Mode.EXPLORE)


def runtime_namespace() -> dict[str, Any]:
    """The names generated code uses for the runtime helpers (:mod:`cpn.runtime`) and types."""
    return {
        "_MS": MultiSet._make, "_TMS": TimedMultiSet._make, "_acc": add_demand, "_covers": covers,
        "_ready": ready_time, "_sub_t": sub_timed, "_sub_e": sub_expr, "_add_u": add_untimed, "_put": put_timed,
        "_code_out": code_out, "_IE": InscriptionError, "_CPNError": CPNError, "_MSType": MultiSet,
        "_TMSType": TimedMultiSet, "_onew": object.__new__, "_nonneg": nonneg, "_tnew": tuple.__new__,
        "_BE": BindingElement, "_State": State, "_T": None, "_hget": _token_memo.get, "_th": token_hash,
        "_ihash": _items_hash, "_NOM": _NO_MEMO,
    }


def generate(plan: BindingPlan, check_colours: bool = True) -> tuple[dict, str]:
    """The namespace holding ``enum``, ``apply`` (and for untimed nets ``succ``, ``explore``; for a plan
    with occurrence-only enumerations ``prefix``) of *plan*, and their source."""
    e = _Emitter(plan, check_colours)
    enum_src = e.enumerator(Mode.ENUM)
    if plan.occurrence_enumerations:
        enum_src += "\n\n" + e.enumerator(Mode.PREFIX)
    fused_src = e.enumerator(Mode.SUCC) + "\n\n" + e.enumerator(Mode.EXPLORE) if not plan.timed_net else ""
    apply_src = e.applier()
    source = enum_src + "\n\n" + apply_src + "\n\n" + fused_src + "\n"
    ns = dict(e.ns)
    ns["_explain"] = explain
    ns["_ctx"] = in_context
    ns["_gbool"] = guard_bool
    ns["_incs"] = input_in_colour_set
    ns["_labels"] = inscription_labels(plan)
    ns["_src"] = source.split("\n")
    exec(compile(source, f"<cpn transition {plan.transition}>", "exec"), ns)
    return ns, source


class _Emitter:
    """Source lines and a namespace of constants for one transition instance's functions."""

    def __init__(self, plan: BindingPlan, check_colours: bool) -> None:
        self.plan = plan
        self.check_colours = check_colours
        self.where = f"transition {plan.transition}"
        self.lines: list[str] = []
        self.ns: dict[str, Any] = runtime_namespace()
        self._n = itertools.count()

    # -- source building ------------------------------------------------
    def const(self, value: Any, prefix: str = "_k") -> str:
        name = f"{prefix}{next(self._n)}"
        self.ns[name] = value
        return name

    def tmp(self, prefix: str = "_t") -> str:
        return f"{prefix}{next(self._n)}"

    def emit(self, depth: int, line: str) -> None:
        self.lines.append("    " * depth + line)

    def handlers(self) -> None:
        """The except clauses that name the transition, the inscription and the binding."""
        self.emit(1, "except _CPNError as e:")
        self.emit(2, f"raise _ctx(e, locals(), {self.where!r}, globals())")
        self.emit(1, "except Exception as e:")
        self.emit(2, f"raise _IE(_explain(e, locals(), {self.where!r}, globals())) from e")

    # -- values -----------------------------------------------------------
    @staticmethod
    def vname(v: str) -> str:
        return "now" if v == NOW else f"v_{v}"

    def value_code(self, pat: Any) -> str:
        if isinstance(pat, Var):
            return self.vname(pat.name)
        if isinstance(pat, Const):
            return self.const(pat.value)
        if isinstance(pat, Tuple):
            return "(" + "".join(self.value_code(i) + ", " for i in pat.items) + ")"
        raise AssertionError(pat)  # pragma: no cover

    def call_code(self, fn: Callable) -> str:
        return f"{self.const(fn, '_f')}({', '.join(self.vname(p) for p in parameters(fn))})"

    def not_member(self, val: str, member: str) -> str:
        """Code for "*val* is not in the colour set held in constant *member*"."""
        container = self.ns[member]
        if isinstance(container, FastMember):  # the colour set's test, inline
            code = membership_code(container.cs, val, f"{val} in {self.const(container.cs, '_cs')}")
            if code is not None:
                return f"not {code}"
        if isinstance(container, IntOrStrSet) and container.ints:
            return f"({val} not in {member} or {val}.__class__ is bool or {val}.__class__ is float)"
        return f"{val} not in {member}"

    @property
    def key_tuple(self) -> bool:
        """explore() writes the successor key as one tuple display (a net of few places)."""
        return 0 < self.plan.num_places <= KEY_TUPLE_PLACES

    def key_slot(self, pidx: int) -> str:
        """Where explore() puts the new id of written place *pidx*."""
        return f"_K{pidx}" if self.key_tuple else f"K[{pidx}]"

    def key_code(self) -> str:
        """The successor key explore() appends: the parent's ids, the written places' new ones."""
        if not self.key_tuple:
            return "tuple(K)"
        written = self.plan.written
        ids = [f"_K{p}" if p in written else f"PK[{p}]" for p in range(self.plan.num_places)]
        return "(" + ", ".join(ids + [f"PK[{self.plan.num_places}]"]) + ")"

    def delay_code(self, d: Any) -> str:
        if d is None:
            return "0"
        if callable(d):
            return f"_nonneg({self.call_code(d)})"
        if is_number(d):
            return repr(d)
        raise InscriptionError(f"bad delay {d!r}")

    # -- the enumerators --------------------------------------------------
    def enumerator(self, mode: Mode) -> str:
        """``enum``, ``succ`` or ``explore``: the plan's steps as nested loops, then the yield of *mode*."""
        plan = self.plan
        self.lines = []
        steps, variables = plan.steps, plan.variables
        if mode is Mode.PREFIX:
            steps, variables = steps[:plan.enabling_steps], plan.prefix_variables
        if mode is Mode.EXPLORE:
            self.emit(0, "def explore(I, X, M, PK, O):")
        elif mode is Mode.PREFIX:
            self.emit(0, "def prefix(M):")
        else:
            self.emit(0, "def succ(M):" if mode.fused else "def enum(M):")
        if mode.fused:
            self.emit(1, "now = 0")
        self.emit(1, "try:")
        depth = 2
        for pidx in plan.input_places:
            self.emit(depth, f"_P{pidx} = M[{pidx}]._d")
        if mode is Mode.EXPLORE:
            self.emit(depth, "_out = O.append")
            for pidx in sorted(plan.written):
                self.emit(depth, f"_I{pidx} = I[{pidx}]")
            for pidx in sorted(plan.memo_places):
                # this call's inner memo: the parent's id is the same for every occurrence
                self.emit(depth, f"_X{pidx} = X[{pidx}]")
                self.emit(depth, f"_Y{pidx} = _X{pidx}.get(PK[{pidx}], _NOM)")
        for inh in plan.inhibitors:
            p, w = inh.place, inh.weight
            self.emit(depth, f"if M[{p}]._d: return" if w == 1 else f"if M[{p}].size >= {w}: return")
        for pidx in plan.nonempty:
            self.emit(depth, f"if not _P{pidx}: return")
        if plan.timed_net:
            self.emit(depth, "_rt = 0")
        evaluated: dict[tuple[int, int], str] = {}  # (place, term) -> the local holding an input expression's value
        loops = itertools.count()
        for step in steps:
            fail = "return"
            if step.binder is not None:
                depth = self.open_loop(step.binder, depth, next(loops))
                fail = "continue"
            for gd in step.guards:
                r = self.tmp("_gv")  # a guard returns a bool: "no", 1 or None are errors, not "true"
                self.emit(depth, f"{r} = {self.call_code(gd.fn)}")
                self.emit(depth, f"if {r} is not True and ({r} is False or _gbool({r}, "
                                 f"{self.const(guard_label(gd.fn, self.where), '_gl')}) is False): {fail}")
            for dc in step.demands:
                self.demand(dc, depth, fail, evaluated)
        btuple = "(" + "".join(self.vname(v) + ", " for v in variables) + ")"
        if mode is Mode.EXPLORE:
            self.firing(depth, mode, evaluated)
            self.emit(depth, f"_out(((_T, {btuple}), {self.key_code()}))")
        elif mode is Mode.SUCC:
            self.firing(depth, mode, evaluated)
            self.emit(depth, f"yield _tnew(_BE, (_T, {btuple})), _tnew(_State, (tuple(L), 0))")
        elif plan.timed_net:
            self.emit(depth, f"yield {btuple}, _rt")
        else:
            self.emit(depth, f"yield {btuple}")
        self.handlers()
        return "\n".join(self.lines)

    def open_loop(self, binder: Matcher | Enumeration, depth: int, number: int) -> int:
        """The loop of a matcher or an enumeration (for a timed net, restoring the ready time
        each iteration); returns the depth of its body."""
        tok = ""
        if isinstance(binder, Matcher):
            tok = self.tmp("_tok")
            header = f"for {tok} in _P{binder.place}:"
        else:
            header = f"for {self.vname(binder.variable)} in {self.const(binder.colour_set.all(), '_all')}:"
        if self.plan.timed_net:
            saved = f"_rtl{number}"
            self.emit(depth, f"{saved} = _rt")
            self.emit(depth, header)
            self.emit(depth + 1, f"_rt = {saved}")
        else:
            self.emit(depth, header)
        depth += 1
        if isinstance(binder, Matcher):
            self.matcher_body(binder, tok, depth)
        return depth

    def matcher_body(self, m: Matcher, tok: str, depth: int) -> None:
        """Bind the matcher's variables from token *tok* (``continue`` when it does not match)."""
        timed = m.colour_set.timed
        if m.alone and not timed and m.count > 1:
            self.emit(depth, f"if _P{m.place}[{tok}] < {m.count}: continue")
        ts = ""
        if m.alone and timed:
            ts = self.tmp()
            self.emit(depth, f"{ts} = _P{m.place}[{tok}]")
            if m.count > 1:
                self.emit(depth, f"if len({ts}) < {m.count}: continue")
        self.match(m.pattern, tok, set(), {b.name: b.check for b in m.binds}, depth, m.colour_set)
        if m.alone and timed:
            k = m.count
            early = f" - {m.early!r}" if m.early is not None else ""
            self.emit(depth, f"if {ts}[{k - 1}]{early} > _rt: _rt = {ts}[{k - 1}]{early}")

    def match(self, pat: Any, expr: str, seen: set[str], checks: dict, depth: int, src_cs: ColourSet) -> None:
        """Match *pat* against the value of *expr*: bind the variables the matcher binds (in *checks*,
        with the colour set to test, if any), compare the others."""
        if isinstance(pat, Var):
            if pat.name in checks and pat.name not in seen:
                seen.add(pat.name)
                self.emit(depth, f"{self.vname(pat.name)} = {expr}")
                check = checks[pat.name]
                if check is not None:
                    self.emit(depth, f"if {self.vname(pat.name)} not in {self.const(check, '_cs')}: continue")
            else:
                self.emit(depth, f"if {expr} != {self.vname(pat.name)}: continue")
        elif isinstance(pat, Const):
            self.emit(depth, f"if {expr} != {self.const(pat.value)}: continue")
        elif isinstance(pat, Tuple):
            t = self.tmp()
            self.emit(depth, f"{t} = {expr}")
            self.emit(depth, f"if not isinstance({t}, tuple) or len({t}) != {len(pat.items)}: continue")
            for i, item in enumerate(pat.items):
                self.match(item, f"{t}[{i}]", seen, checks, depth, component_colour_set(src_cs, i))
        else:  # pragma: no cover
            raise AssertionError(pat)

    def demand(self, dc: DemandCheck, depth: int, fail: str, evaluated: dict) -> None:
        """Code that fails unless the place holds what its input arcs take (for a timed place,
        and raises the ready time ``_rt`` to the time those tokens are ready)."""
        pidx, terms = dc.place, dc.terms
        timed = dc.colour_set.timed
        d = f"_P{pidx}"
        if not timed and len(terms) == 1 and isinstance(terms[0][1], Pattern):
            k, term = terms[0]
            val = self.value_code(term)
            self.emit(depth, f"if {val} not in {d}: {fail}" if k == 1 else f"if {d}.get({val}, 0) < {k}: {fail}")
            return
        incs = f"{self.const(dc.colour_set, '_cs')}, {dc.place_name!r}, {self.where!r}"
        if not timed and len(terms) == 1:
            k, term = terms[0]
            e = self.tmp("_e")
            self.emit(depth, f"{e} = {self.call_code(term)}")
            evaluated[(pidx, 0)] = e
            self.emit(depth, f"if isinstance({e}, _MSType):")
            self.emit(depth + 1, f"if not _covers({d}, {{_v: _n * {k} for _v, _n in {e}._d.items()}}): "
                                 f"_incs({e}, {incs}); {fail}")
            # (the colour-set test inline: the call only to raise)
            member = self.const(member_test(dc.colour_set), "_in")
            self.emit(depth, f"elif {d}.get({e}, 0) < {k}:")
            self.emit(depth + 1, f"if {self.not_member(e, member)}: _incs({e}, {incs})")
            self.emit(depth + 1, fail)
            return
        early = f" - {dc.early!r}" if dc.early is not None else ""
        if timed and len(terms) == 1 and isinstance(terms[0][1], Pattern):
            k, term = terms[0]
            t = self.tmp()
            self.emit(depth, f"{t} = {d}.get({self.value_code(term)})")
            self.emit(depth, f"if {t} is None or len({t}) < {k}: {fail}")
            self.emit(depth, f"if {t}[{k - 1}]{early} > _rt: _rt = {t}[{k - 1}]{early}")
            return
        m = self.tmp("_m")
        self.emit(depth, f"{m} = {{}}")
        exprs: list[str] = []
        for i, (k, term) in enumerate(terms):
            if isinstance(term, Pattern):
                val = self.value_code(term)
                self.emit(depth, f"{m}[{val}] = {m}.get({val}, 0) + {k}")
            else:
                e = self.tmp("_e")
                self.emit(depth, f"{e} = {self.call_code(term)}")
                evaluated[(pidx, i)] = e
                exprs.append(e)
                self.emit(depth, f"_acc({m}, {e}, {k})")
        if timed:
            r = self.tmp("_r")
            self.emit(depth, f"{r} = _ready({d}, {m})")
            self.emit(depth, f"if {r} is None:")
            self.failure(depth + 1, exprs, dc, incs, fail)
            if dc.early is not None:
                self.emit(depth, f"{r} = {r} - {dc.early!r}")
            self.emit(depth, f"if {r} > _rt: _rt = {r}")
        else:
            self.emit(depth, f"if not _covers({d}, {m}):")
            self.failure(depth + 1, exprs, dc, incs, fail)

    def failure(self, depth: int, exprs: list[str], dc: Any, incs: str, fail: str) -> None:
        """An uncovered demand: raise if an input expression asked for a token outside the
        place's colour set (the test inline for a plain value: the call only to raise, so a
        binding that merely fails costs no call), else *fail*."""
        if exprs:
            member = self.const(member_test(dc.colour_set), "_in")
            for e in exprs:
                self.emit(depth, f"if isinstance({e}, _MSType) or {self.not_member(e, member)}: _incs({e}, {incs})")
        self.emit(depth, fail)

    # -- firing -----------------------------------------------------------
    def applier(self) -> str:
        """``apply(M, b, now)``."""
        self.lines = []
        self.emit(0, "def apply(M, b, now):")
        self.emit(1, "try:")
        self.firing(2, Mode.APPLY, {})
        self.emit(2, "return tuple(L)")
        self.handlers()
        return "\n".join(self.lines)

    def firing(self, depth: int, mode: Mode, evaluated: dict) -> None:
        """The occurrence: the code segment, the transition delay, then each touched place's new contents
        into ``L`` (a marking list) or, for :attr:`Mode.EXPLORE`, its id into ``K`` (a key list)."""
        plan = self.plan
        if plan.variables and mode is Mode.APPLY:
            self.emit(depth, ", ".join(self.vname(v) for v in plan.variables) + ", = b")
        if plan.code is not None:
            self.code_segment(depth)
        if plan.timed_net:
            if callable(plan.delay):
                self.emit(depth, f"_tdelay = {self.call_code(plan.delay)}")
                self.emit(depth, f"if not _tdelay >= 0: raise {self.const(delay_error, '_de')}"
                                 f"(_tdelay, {self.where!r}, 'the transition delay')")
            else:
                self.emit(depth, f"_tdelay = {plan.delay!r}")
        if mode is not Mode.EXPLORE:
            self.emit(depth, "L = list(M)")
        elif not self.key_tuple:
            self.emit(depth, "K = list(PK)")
        for eff in plan.effects:
            if not eff.pure_read:
                self.place_update(eff, depth, mode, evaluated)

    def code_segment(self, depth: int) -> None:
        code = self.plan.code
        assert code is not None
        if not code.outputs:
            self.emit(depth, self.call_code(code.fn))
            return
        self.emit(depth, ", ".join(self.vname(v) for v in code.outputs)
                  + f", = _code_out({self.call_code(code.fn)}, {code.outputs!r}, {self.where!r})")
        for o, ocs in zip(code.outputs, code.output_colour_sets):
            if ocs is not None and self.check_colours:
                c = self.const(ocs, "_cs")
                self.emit(depth, f"if {self.vname(o)} not in {c}: raise {self.const(output_error, '_oe')}"
                                 f"({self.vname(o)}, {o!r}, {self.where!r}, {c})")

    def place_update(self, eff: PlaceEffect, depth: int, mode: Mode, evaluated: dict) -> None:
        """One written place: copy its dict, take the input terms, give the output terms, store it."""
        pidx, timed = eff.place, eff.colour_set.timed
        memo = mode is Mode.EXPLORE and eff.memo
        given: dict[int, str] = {}  # output expressions evaluated for the memo key
        mj = mk = mo = ""
        if memo:
            mj, mk, mo = self.memo_lookup(eff, depth, evaluated, given)
            depth += 1
        d, h = self.tmp("_d"), self.tmp("_h")
        if eff.reset:
            self.emit(depth, f"{d} = {{}}")
            self.emit(depth, f"{h} = 0")
        else:
            src = f"_P{pidx}" if mode.fused and eff.takes else f"M[{pidx}]._d"
            self.emit(depth, f"{d} = dict({src})")
            if not timed:
                self.emit(depth, f"{h} = M[{pidx}]._h")
            self.takes(eff, d, h, depth, evaluated)
        self.gives(eff, d, h, depth, given)
        if timed:
            m = self.tmp("_ms")  # its hash is made when first asked for (TimedMultiSet._h)
            self.emit(depth, f"{m} = _onew(_TMSType); {m}._d = {d}; {m}._n = None")
            self.emit(depth, f"L[{pidx}] = {m}")
        elif memo:
            self.emit(depth, f"{mj} = _I{pidx}({d}, {h})")
            self.memo_store(pidx, mj, mk, mo, depth)
            self.emit(depth - 1, f"{self.key_slot(pidx)} = {mj}")
        elif mode is Mode.EXPLORE:
            # the store's place table interns the new contents: its id goes into the key
            self.emit(depth, f"{self.key_slot(pidx)} = _I{pidx}({d}, {h})")
        else:
            m = self.tmp("_ms")
            self.emit(depth, f"{m} = _onew(_MSType); {m}._d = {d}; {m}._h = {h}; {m}._n = None")
            self.emit(depth, f"L[{pidx}] = {m}")

    def memo_lookup(self, eff: PlaceEffect, depth: int, evaluated: dict, given: dict) -> tuple[str, str, str]:
        """explore()'s look-up of a memo place's new id, opening ``if <id> is None:`` (the
        code that makes it goes inside); returns the names of the id, the inner key and the
        flag that the key could be hashed (``""`` when it always can)."""
        pidx = eff.place
        # the new id of this place depends only on its old id and the token values
        # the occurrence moves (an expression's value too): look it up before building
        # the multiset
        vals = []
        hashable = True  # only values of patterns (tokens bound from places, or built of them)
        for i, (_, term) in enumerate(eff.takes):
            if isinstance(term, Pattern):
                vals.append(self.value_code(term))
                continue
            r = evaluated.get((pidx, i))
            if r is None:
                r = evaluated[(pidx, i)] = self.tmp("_r")
                self.emit(depth, f"{r} = {self.call_code(term)}")
            vals.append(r)
            hashable = False
        for i, (_, term, _) in enumerate(eff.gives):
            if isinstance(term, Pattern):
                vals.append(self.value_code(term))
                continue
            r = given[i] = self.tmp("_r")
            self.emit(depth, f"{r} = {self.call_code(term)}")
            # its colours checked before the look-up, on every occurrence: a value that
            # passes is one the memo's equality cannot confuse (no True for 1)
            self.check_output(eff, r, depth)
            vals.append(r)
            hashable = False
        mj = self.tmp("_mj")
        # the inner key: the one value moved, else their tuple
        key = vals[0] if len(vals) == 1 else "(" + "".join(v + ", " for v in vals) + ")"
        mk = key
        if len(vals) > 1 or not hashable:
            mk = self.tmp("_mk")
            self.emit(depth, f"{mk} = {key}")
        mo = ""
        if hashable:
            self.emit(depth, f"{mj} = _Y{pidx}.get({mk})")
        else:
            # an expression's value that cannot be hashed is not a token: the code
            # below says so as it would without the memo
            mo = self.tmp("_mo")
            self.emit(depth, "try:")
            self.emit(depth + 1, f"{mj} = _Y{pidx}.get({mk}); {mo} = True")
            self.emit(depth, "except TypeError:")
            self.emit(depth + 1, f"{mj} = None; {mo} = False")
        self.emit(depth, f"if {mj} is None:")
        return mj, mk, mo

    def memo_store(self, pidx: int, mj: str, mk: str, mo: str, depth: int) -> None:
        """Keep the new id *mj* under key *mk* in this call's inner memo of place *pidx*,
        emptying the place's memo when its entries reach :data:`MEMO_LIMIT`."""
        if mo:
            self.emit(depth, f"if {mo}:")
            depth += 1
        x, y = f"_X{pidx}", f"_Y{pidx}"
        self.emit(depth, f"if {x}.entries >= {MEMO_LIMIT}: {x}.clear(); {x}.entries = 0; {y} = _NOM")
        self.emit(depth, f"if {y} is _NOM: {y} = {x}[PK[{pidx}]] = {{}}")
        self.emit(depth, f"{x}.entries += 1; {y}[{mk}] = {mj}")

    def takes(self, eff: PlaceEffect, d: str, h: str, depth: int, evaluated: dict) -> None:
        timed = eff.colour_set.timed
        for i, (k, term) in enumerate(eff.takes):
            if isinstance(term, Pattern):
                val = self.value_code(term)
                if timed:
                    if not isinstance(term, Var):
                        v = self.tmp("_v")
                        self.emit(depth, f"{v} = {val}")
                        val = v
                    self.sub_timed_inline(d, val, k, depth)
                    continue
                if not isinstance(term, Var):
                    v = self.tmp("_v")
                    self.emit(depth, f"{v} = {val}")
                    val = v
                self.sub_inline(d, h, val, k, depth)
                continue
            r = evaluated.get((eff.place, i))
            if r is None:
                r = self.tmp("_r")
                self.emit(depth, f"{r} = {self.call_code(term)}")
            if timed:
                self.emit(depth, f"_sub_e({d}, {r}, {k}, True)")
            else:
                self.emit(depth, f"if isinstance({r}, _MSType):")
                v, n = self.tmp("_v"), self.tmp("_n")
                self.emit(depth + 1, f"for {v}, {n} in {r}._d.items():")
                self.sub_inline(d, h, v, f"({n} * {k})", depth + 2)
                self.emit(depth, "else:")
                self.sub_inline(d, h, r, k, depth + 1)

    def gives(self, eff: PlaceEffect, d: str, h: str, depth: int, given: dict | None = None) -> None:
        """The output terms; *given* names the locals of output expressions evaluated already."""
        pl_cs, timed, where = eff.colour_set, eff.colour_set.timed, self.where
        member = self.const(member_test(pl_cs), "_in")
        cs = self.const(pl_cs, "_cs")
        for gi, (k, term, adelay) in enumerate(eff.gives):
            if isinstance(term, Pattern):
                val = self.value_code(term)
                needs_check = self.check_colours and self.needs_check(term, pl_cs)
                if isinstance(term, Const) and self.check_colours:
                    pl_cs.check(term.value, f"{where}, output arc to place {eff.place_name}")
                if needs_check or not isinstance(term, Var):
                    t = self.tmp()
                    self.emit(depth, f"{t} = {val}")
                    val = t
                if needs_check:
                    self.emit(depth, f"if {self.not_member(val, member)}: "
                                     + self.raise_colour_error(val, eff, cs))
                if timed:
                    self.put_timed_inline(d, val, self.time_code(adelay), k, depth)
                else:
                    self.add_inline(d, h, val, k, depth)
                continue
            r = given.get(gi) if given else None
            check = self.check_colours and r is None  # (a value evaluated for the memo is checked)
            if r is None:
                r = self.tmp("_r")
                self.emit(depth, f"{r} = {self.call_code(term)}")
            helper = self.const(add_expr, "_ae")
            chk = member if self.check_colours else "None"
            if timed:
                # a multiset through the helper; a single value (the common case) inline
                self.emit(depth, f"if isinstance({r}, _MSType):")
                self.emit(depth + 1, f"{helper}({d}, {r}, {k}, {chk}, {cs}, {eff.place_name!r}, {where!r}, "
                                     f"{self.time_code(adelay)})")
                self.emit(depth, "else:")
                if self.check_colours:
                    self.emit(depth + 1, f"if {self.not_member(r, member)}: " + self.raise_colour_error(r, eff, cs))
                self.put_timed_inline(d, r, self.time_code(adelay), k, depth + 1)
                continue
            self.emit(depth, f"if isinstance({r}, _MSType):")
            v, n = self.tmp("_v"), self.tmp("_n")
            self.emit(depth + 1, f"for {v}, {n} in {r}._d.items():")
            if check:
                self.emit(depth + 2, f"if {self.not_member(v, member)}: "
                                     + self.raise_colour_error(v, eff, cs))
            self.add_inline(d, h, v, f"({n} * {k})", depth + 2)
            self.emit(depth, "else:")
            if check:
                self.emit(depth + 1, f"if {self.not_member(r, member)}: "
                                     + self.raise_colour_error(r, eff, cs))
            self.add_inline(d, h, r, k, depth + 1)

    def check_output(self, eff: PlaceEffect, r: str, depth: int) -> None:
        """Raise unless output value *r* (a value or a multiset) is in its place's colour set."""
        if not self.check_colours:
            return
        member = self.const(member_test(eff.colour_set), "_in")
        cs = self.const(eff.colour_set, "_cs")
        v = self.tmp("_v")
        self.emit(depth, f"if isinstance({r}, _MSType):")
        self.emit(depth + 1, f"for {v} in {r}._d:")
        self.emit(depth + 2, f"if {self.not_member(v, member)}: " + self.raise_colour_error(v, eff, cs))
        self.emit(depth, f"elif {self.not_member(r, member)}: " + self.raise_colour_error(r, eff, cs))

    def raise_colour_error(self, val: str, eff: PlaceEffect, cs: str) -> str:
        return f"raise {self.const(colour_error, '_ce')}({val}, {eff.place_name!r}, {self.where!r}, {cs})"

    def needs_check(self, term: Any, place_cs: ColourSet) -> bool:
        """Whether an output token of pattern *term* must be tested against its place's colour set."""
        if isinstance(term, Const):
            return False  # checked once, when the plan was made
        return not self.known_within(term, place_cs)

    def known_within(self, term: Any, cs: ColourSet) -> bool:
        """Whether the value of pattern *term* is known to lie in *cs* from where its variables'
        values come from (the colour sets of the binding): a variable bound from a place or a
        component of one, enumerated, or a code-segment output tested against its declared
        colour set; a tuple of such into a product, component by component."""
        if isinstance(term, Const):
            return term.value in cs
        if isinstance(term, Var):
            code = self.plan.code
            if code is not None and term.name in code.outputs:
                ocs = code.output_colour_sets[code.outputs.index(term.name)]
                return ocs is not None and self.check_colours and values_within(ocs, cs)
            src = self.plan.value_colour_set(term.name)
            return src is not None and (same_colour_set(src, cs) or values_within(src, cs))
        if isinstance(term, Tuple):
            comps = product_components(cs)
            return (comps is not None and len(comps) == len(term.items)
                    and all(self.known_within(i, c) for i, c in zip(term.items, comps)))
        return False

    def time_code(self, adelay: Any) -> str:
        """The timestamp of a token an output arc with delay *adelay* produces."""
        d = self.delay_code(adelay)
        if d == "0":
            return "now + _tdelay"
        return f"now + _tdelay + {d}"

    def sub_timed_inline(self, d: str, val: str, k: int, depth: int) -> None:
        """Take *k* tokens of value *val* (a name) from timed dict *d*, earliest first
        (:func:`cpn.runtime.sub_timed`, inline)."""
        o = self.tmp("_o")
        self.emit(depth, f"{o} = {d}[{val}]")
        self.emit(depth, f"if len({o}) > {k}: {d}[{val}] = {o}[{k}:]")
        self.emit(depth, f"else: del {d}[{val}]")

    def put_timed_inline(self, d: str, val: str, time: str, k: int, depth: int) -> None:
        """Put *k* tokens of value *val* (a name) with timestamp *time* into timed dict *d*,
        keeping its timestamps sorted (:func:`cpn.runtime.put_timed`, inline)."""
        o, t = self.tmp("_o"), self.tmp("_tt")
        new = f"({t},)" if k == 1 else f"({t},) * {k}"
        self.emit(depth, f"{t} = {time}")
        self.emit(depth, f"{o} = {d}.get({val})")
        self.emit(depth, f"if {o} is None: {d}[{val}] = {new}")
        self.emit(depth, f"elif {o}[-1] <= {t}: {d}[{val}] = {o} + {new}")
        self.emit(depth, f"else: {d}[{val}] = tuple(sorted({o} + {new}))")

    def sub_inline(self, d: str, h: str, val: str, k: Any, depth: int) -> None:
        o = self.tmp("_o")
        self.emit(depth, f"{o} = {d}[{val}]")
        self.emit(depth, f"{h} -= {'' if k == 1 else f'{k} * '}(_hget({val}) or _th({val}))")
        self.emit(depth, f"if {o} > {k}: {d}[{val}] = {o} - {k}")
        self.emit(depth, f"elif {o} == {k}: del {d}[{val}]")
        self.emit(depth, f"else: raise KeyError({val})")

    def add_inline(self, d: str, h: str, val: str, k: Any, depth: int) -> None:
        self.emit(depth, f"{d}[{val}] = {d}.get({val}, 0) + {k}")
        self.emit(depth, f"{h} += {'' if k == 1 else f'{k} * '}(_hget({val}) or _th({val}))")


def inscription_labels(plan: BindingPlan) -> dict:
    """``{code object: "the guard" / "the arc expression to place P" / ...}``, for error messages."""
    labels: dict = {}

    def add(fn: Any, label: str) -> None:
        code = getattr(fn, "__code__", None)
        if code is not None:
            labels.setdefault(code, label)

    names = {e.place: e.place_name for e in plan.effects}
    for gd in plan.guard:
        add(gd, "the guard")
    if plan.code is not None:
        add(plan.code.fn, "the code segment")
    if callable(plan.delay):
        add(plan.delay, "the transition delay")
    for pidx, terms in plan.inputs:
        for _, term in terms:
            if not isinstance(term, Pattern):
                add(term, f"the arc expression from place {names[pidx]}")
    for pidx, terms in plan.outputs:
        for _, term, d in terms:
            if not isinstance(term, Pattern):
                add(term, f"the arc expression to place {names[pidx]}")
            if callable(d):
                add(d, f"the delay of the arc to place {names[pidx]}")
    return labels
