"""Compiling transition instances into fast Python functions.

Each transition instance gets two generated functions:

* ``enum(M)`` yields the bindings (tuples of values in the order of
  :attr:`CompiledTransition.variables`) enabled in marking tuple ``M`` --
  for a timed net it yields ``(binding, ready_time)``;
* ``apply(M, binding, now)`` returns the marking tuple after the occurrence.

The **binding plan** is chosen once here: input-arc patterns with unbound
variables become nested loops over the distinct tokens of their place
(*matchers*), in arc order; each guard conjunct and each per-place demand
check is placed right after the step that binds its last variable; variables
bound nowhere are enumerated over their (small, finite) colour set.  Because
every matcher iterates over *distinct* tokens and each token is determined by
the binding, every binding is produced exactly once.

The generated source of a transition is kept in
:attr:`CompiledTransition.source` for the curious.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Callable, Iterable
from typing import Any

from .colours import ENUMERATION_LIMIT, ColourSet
from .errors import CPNError, ColourError, InscriptionError
from .flatten import FlatNet, FlatPlace, FlatTransition, same_colour_set
from .inscriptions import NOW, Const, Pattern, Tuple, Var, parameters, term_list
from .multiset import MultiSet, TimedMultiSet, _items_hash, _token_memo, token_hash
from .state import BindingElement, State

__all__ = ["CompiledTransition", "compile_transition"]


class CompiledTransition:
    """One transition instance, analysed at once and compiled on first use.

    The binding plan's variables, the reads and writes and every error a
    model can be rejected for are worked out when the net is built; the
    generated functions (``enum``, ``apply``, ``succ``, ``explore``, their
    ``source`` and ``namespace``) are made the first time one is asked for,
    so a large net loads in time linear in its size and a backend that never
    runs them (the compiled one) never pays for them.
    """

    _LAZY = frozenset(("enum", "apply", "succ", "explore", "namespace", "source"))

    def __init__(self, index: int, name: str, priority: int, variables: tuple[str, ...],
                 reads: frozenset[int], writes: frozenset[int], inputs: frozenset[int],
                 outputs: frozenset[int], build: Callable[[], tuple[dict, str]],
                 memo_places: frozenset[int] = frozenset()) -> None:
        self.index = index
        self.name = name
        self.priority = priority
        self.variables = variables
        self.reads = reads
        self.writes = writes
        self.inputs = inputs
        self.outputs = outputs
        self._build = build
        self._instance: Any = None
        self.memo_places = memo_places  # places explore() takes a memo dict for (X[p])

    def bind_instance(self, ti: Any) -> None:
        """The transition instance the fused generators put in their binding elements."""
        self._instance = ti
        ns = self.__dict__.get("namespace")
        if ns is not None:
            ns["_T"] = ti

    def __getattr__(self, name: str) -> Any:
        if name in CompiledTransition._LAZY:
            ns, source = self._build()
            ns["_T"] = self._instance
            self.namespace = ns
            self.source = source
            self.enum = ns["enum"]
            self.apply = ns["apply"]
            self.succ = ns.get("succ")
            self.explore = ns.get("explore")
            return self.__dict__[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def __repr__(self) -> str:
        return f"<compiled transition {self.name}>"


_MEMO_LIMIT = 1 << 17  # entries of one place's memo in explore(); emptied when full


def _num(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


class _Gen:
    """Source-code builder with a namespace of constants."""

    def __init__(self) -> None:
        self.lines: list[str] = []
        self.ns: dict[str, Any] = {}
        self._n = itertools.count()

    def const(self, value: Any, prefix: str = "_k") -> str:
        name = f"{prefix}{next(self._n)}"
        self.ns[name] = value
        return name

    def tmp(self, prefix: str = "_t") -> str:
        return f"{prefix}{next(self._n)}"

    def emit(self, depth: int, line: str) -> None:
        self.lines.append("    " * depth + line)


# ----------------------------------------------------------------------
# runtime helpers used by generated code


def _acc(dem: dict, r: Any, k: int) -> None:
    if isinstance(r, MultiSet):
        for v, n in r.items():
            dem[v] = dem.get(v, 0) + n * k
    else:
        dem[r] = dem.get(r, 0) + k


def _covers(d: dict, dem: dict) -> bool:
    for v, n in dem.items():
        if n and d.get(v, 0) < n:
            return False
    return True


def _ready(d: dict, dem: dict) -> Any:
    """Ready time of demand *dem* on a timed place dict, or None when not covered."""
    rt = 0
    for v, n in dem.items():
        if not n:
            continue
        ts = d.get(v)
        if ts is None or len(ts) < n:
            return None
        t = ts[n - 1]
        if t > rt:
            rt = t
    return rt


def _sub_untimed(d: dict, v: Any, k: int) -> None:
    c = d[v] - k
    if c:
        d[v] = c
    else:
        del d[v]


def _sub_timed(d: dict, v: Any, k: int) -> None:
    rest = d[v][k:]
    if rest:
        d[v] = rest
    else:
        del d[v]


def _sub_expr(d: dict, r: Any, k: int, timed: bool) -> None:
    dem: dict = {}
    _acc(dem, r, k)
    for v, n in dem.items():
        if n:
            (_sub_timed if timed else _sub_untimed)(d, v, n)


def _add_untimed(d: dict, v: Any, k: int) -> None:
    d[v] = d.get(v, 0) + k


def _put(d: dict, v: Any, t: Any, k: int) -> None:
    ts = d.get(v)
    if ts is None:
        d[v] = (t,) * k
    elif ts[-1] <= t:
        d[v] = ts + (t,) * k
    else:
        d[v] = tuple(sorted(ts + (t,) * k))


def _code_out(result: Any, names: tuple[str, ...], where: str) -> tuple:
    if isinstance(result, dict):
        missing = [n for n in names if n not in result]
        if missing:
            raise InscriptionError(f"{where}: the code segment returned {result!r}, missing outputs {missing}")
        return tuple(result[n] for n in names)
    if len(names) == 1:
        return (result,)
    if isinstance(result, tuple) and len(result) == len(names):
        return result
    raise InscriptionError(
        f"{where}: the code segment must return a dict or a tuple of {len(names)} values "
        f"for outputs {list(names)}, got {result!r}"
    )


# ----------------------------------------------------------------------


def _vars_of(term: Any) -> tuple[str, ...]:
    if isinstance(term, Pattern):
        return term.variables()
    return parameters(term)


def compile_transition(
    flat: FlatNet,
    ft: FlatTransition,
    globals_: dict[str, Var],
    check_colours: bool = True,
    timed_net: bool | None = None,
) -> CompiledTransition:
    """Analyse one transition instance; its enum/apply functions are generated on first use.

    *timed_net* (whether any place is timed) is computed when not given; a
    net passes it, so that building a net does not scan its places once per
    transition.
    """
    tr = ft.decl
    where = f"transition {ft.name}"
    places = flat.places
    if timed_net is None:
        timed_net = any(p.colour_set.timed for p in places)

    # variable scope: the transition's declarations, its module's, the net's
    scope: dict[str, Var] = dict(globals_)
    scope.update(ft.module._declared)
    for v in tr.variables:
        scope[v.name] = v

    ins: dict[int, list[tuple[int, Any]]] = {}
    outs: dict[int, list[tuple[int, Any, Any]]] = {}
    in_arcs: dict[int, list[Any]] = {}
    out_arcs: dict[int, list[Any]] = {}
    inhibitors: list[tuple[int, int]] = []
    resets: set[int] = set()
    in_delay: dict[int, Any] = {}  # CPN Tools' time inscriptions on input arcs: take tokens early
    for arc in ft.arcs:
        if arc.kind == "in":
            for k, term in term_list(arc.inscription):
                if k:
                    ins.setdefault(arc.place, []).append((k, term))
            in_arcs.setdefault(arc.place, []).append(arc.inscription)
            if arc.delay is not None:
                pl = places[arc.place]
                if not pl.colour_set.timed:
                    raise InscriptionError(
                        f"{where}: the input arc from {pl.name} has a time inscription @+{arc.delay}, "
                        f"but colour set {pl.colour_set.name} is untimed"
                    )
                old = in_delay.setdefault(arc.place, arc.delay)
                if old != arc.delay:
                    raise InscriptionError(
                        f"{where}: the input arcs from {pl.name} have different time inscriptions "
                        f"(@+{old} and @+{arc.delay}); use one"
                    )
        elif arc.kind == "out":
            for k, term in term_list(arc.inscription):
                if k:
                    outs.setdefault(arc.place, []).append((k, term, arc.delay))
            out_arcs.setdefault(arc.place, []).append((arc.inscription, arc.delay))
        elif arc.kind == "inhibitor":
            inhibitors.append((arc.place, arc.weight))
        elif arc.kind == "reset":
            resets.add(arc.place)

    code_outputs = tuple(tr.outputs)
    code_inputs = parameters(tr.code) if tr.code is not None else ()
    for o in code_outputs:
        if not o.isidentifier():
            raise InscriptionError(f"{where}: code segment output {o!r} is not an identifier")

    # -- plan: matchers ---------------------------------------------------
    bound: list[str] = []
    bound_cs: dict[str, ColourSet | None] = {}
    matchers: list[tuple[int, int, Any]] = []  # (place, count, pattern)
    for pidx, terms in ins.items():
        for k, term in terms:
            if isinstance(term, (Var, Tuple)):
                new = [v for v in term.variables() if v not in bound]
                if new:
                    matchers.append((pidx, k, term))
                    for v in new:
                        bound.append(v)
                        bound_cs[v] = None  # set by match_code to the component's colour set
    for v in code_outputs:
        if v in bound:
            raise InscriptionError(
                f"{where}: variable {v!r} is an output of the code segment but is also bound by an input arc"
            )

    # variables needed elsewhere
    needed: list[tuple[str, str]] = []  # (var, used in)
    for g in tr.guard:
        needed += [(v, "the guard") for v in parameters(g)]
    for pidx, terms in ins.items():
        for _, term in terms:
            if not isinstance(term, Pattern):
                needed += [(v, f"the input arc from {places[pidx].name}") for v in parameters(term)]
    needed += [(v, "the code segment") for v in code_inputs]
    for v, used in needed:
        if v in code_outputs:
            raise InscriptionError(
                f"{where}: variable {v!r} is an output of the code segment and cannot be used in {used}"
            )
    for pidx, terms in outs.items():
        for _, term, d in terms:
            needed += [(v, f"the output arc to {places[pidx].name}") for v in _vars_of(term)]
            if callable(d):
                needed += [(v, f"the delay of the arc to {places[pidx].name}") for v in parameters(d)]
    if callable(tr.delay):
        needed += [(v, "the transition delay") for v in parameters(tr.delay)]

    # the reserved parameter `now`: the model time of the occurrence (CPN ML time())
    for v, used in needed:
        if v == NOW and (used == "the guard" or used.startswith("the input arc")):
            raise InscriptionError(
                f"{where}: the model time 'now' cannot be used in {used}: the time of an occurrence is "
                f"known only when it occurs; use 'now' in output arcs, the code segment or delays"
            )
    needed = [(v, used) for v, used in needed if v != NOW]

    free: list[str] = []
    for v, used in needed:
        if v in bound or v in code_outputs or v in free:
            continue
        decl = scope.get(v)
        if decl is None or decl.colour_set is None:
            raise InscriptionError(
                f"{where}: variable {v!r} (used in {used}) is bound by no input arc and is not declared; "
                f"bind it on an input arc, make it a code-segment output, or declare it with "
                f"cpn.var({v!r}, COLOURSET) on a small finite colour set to enumerate it"
            )
        cs = decl.colour_set
        if not cs.is_finite or cs.size > ENUMERATION_LIMIT:
            raise InscriptionError(
                f"{where}: variable {v!r} (used in {used}) is bound by no input arc and its colour set "
                f"{cs.describe()} is {'infinite' if not cs.is_finite else f'too large ({cs.size} values)'}; "
                f"free variables must range over a small finite colour set (at most {ENUMERATION_LIMIT} values)"
            )
        free.append(v)
        bound_cs[v] = cs
    variables = tuple(bound + free)

    touched = sorted(set(ins) | set(outs) | resets)
    # the places whose multiset an occurrence replaces (pure reads through
    # double arcs with one inscription leave theirs alone)
    written = set(resets)
    for pidx in touched:
        pl = places[pidx]
        if (pl.colour_set.timed or pidx in resets or pidx not in in_arcs or pidx not in out_arcs
                or not _same_arcs(in_arcs[pidx], out_arcs[pidx])):
            written.add(pidx)
    # places whose new multiset an explorer can look up by (old id, values moved): the
    # untimed written places, not reset, whose arcs of this transition are all patterns
    memo_places = frozenset(
        p for p in written
        if not places[p].colour_set.timed and p not in resets
        and all(isinstance(term, Pattern) for _, term in ins.get(p, ()))
        and all(isinstance(term, Pattern) for _, term, _ in outs.get(p, ()))
    )
    # errors a model is rejected for, found now rather than at the first occurrence
    if not timed_net:
        # CPN Tools rejects time inscriptions in a net without timed colour sets: no token
        # would carry the time, so the delay would silently do nothing
        if callable(tr.delay) or tr.delay:
            raise InscriptionError(
                f"{where} has the delay {tr.delay!r}, but no colour set of the net is timed, so no token "
                f"carries a time: make the colour sets of the places it feeds timed "
                f"(colours.integer('N', timed=True) ...) or drop the delay")
        for pidx, terms in outs.items():
            for _, _, adelay in terms:
                if adelay is not None:
                    raise InscriptionError(
                        f"{where}: the output arc to {places[pidx].name} has the time inscription @+{adelay!r}, "
                        f"but no colour set of the net is timed: make {places[pidx].colour_set.name} timed "
                        f"or drop the time inscription")
    for pidx, terms in outs.items():
        pl = places[pidx]
        for _, term, adelay in terms:
            if isinstance(term, Const) and check_colours:
                pl.colour_set.check(term.value, f"{where}, output arc to place {pl.name}")
            if adelay is not None and not callable(adelay) and not _num(adelay):
                raise InscriptionError(f"{where}: bad delay {adelay!r} on the arc to place {pl.name}")

    def build() -> tuple[dict, str]:
        """Generate and compile the functions of the plan above."""
        g = _Gen()
        for name, fn in (("_MS", MultiSet._make), ("_TMS", TimedMultiSet._make), ("_acc", _acc),
                         ("_covers", _covers), ("_ready", _ready), ("_sub_t", _sub_timed), ("_sub_e", _sub_expr), ("_add_u", _add_untimed),
                         ("_put", _put), ("_code_out", _code_out), ("_IE", InscriptionError),
                         ("_CPNError", CPNError), ("_MSType", MultiSet), ("_TMSType", TimedMultiSet),
                         ("_onew", object.__new__), ("_nonneg", _nonneg), ("_tnew", tuple.__new__), ("_BE", BindingElement),
                         ("_State", State), ("_T", None), ("_hget", _token_memo.get), ("_th", token_hash), ("_ihash", _items_hash)):
            g.ns[name] = fn

        def vname(v: str) -> str:
            return "now" if v == NOW else f"v_{v}"

        def value_code(pat: Any) -> str:
            if isinstance(pat, Var):
                return vname(pat.name)
            if isinstance(pat, Const):
                return g.const(pat.value)
            if isinstance(pat, Tuple):
                return "(" + "".join(value_code(i) + ", " for i in pat.items) + ")"
            raise AssertionError(pat)  # pragma: no cover

        def not_member(val: str, member: str) -> str:
            """Code for "*val* is not in the colour set held in constant *member*"."""
            container = g.ns[member]
            if isinstance(container, _IntOrStrSet) and container.ints:
                return f"({val} not in {member} or {val}.__class__ is bool or {val}.__class__ is float)"
            return f"{val} not in {member}"

        def call_code(fn: Callable) -> str:
            return f"{g.const(fn, '_f')}({', '.join(vname(p) for p in parameters(fn))})"

        def match_code(pat: Any, expr: str, bnd: set[str], depth: int, fail: str, src_cs: ColourSet) -> None:
            if isinstance(pat, Var):
                if pat.name in bnd:
                    g.emit(depth, f"if {expr} != {vname(pat.name)}: {fail}")
                else:
                    g.emit(depth, f"{vname(pat.name)} = {expr}")
                    bnd.add(pat.name)
                    vcs = pat.colour_set
                    bound_cs[pat.name] = src_cs
                    if vcs is not None and not same_colour_set(vcs, src_cs):
                        g.emit(depth, f"if {vname(pat.name)} not in {g.const(vcs, '_cs')}: {fail}")
                        bound_cs[pat.name] = vcs
            elif isinstance(pat, Const):
                g.emit(depth, f"if {expr} != {g.const(pat.value)}: {fail}")
            elif isinstance(pat, Tuple):
                t = g.tmp()
                g.emit(depth, f"{t} = {expr}")
                g.emit(depth, f"if not isinstance({t}, tuple) or len({t}) != {len(pat.items)}: {fail}")
                for i, item in enumerate(pat.items):
                    match_code(item, f"{t}[{i}]", bnd, depth, fail, _component_cs(src_cs, i))
            else:  # pragma: no cover
                raise AssertionError(pat)

        # ------------------------------------------------------------------
        # enum (and, for untimed nets, the fused successor generator)
        def emit_sub_inline(d: str, h: str, val: str, k: Any, depth: int) -> None:
            o = g.tmp("_o")
            g.emit(depth, f"{o} = {d}[{val}]")
            g.emit(depth, f"{h} -= {'' if k == 1 else f'{k} * '}(_hget({val}) or _th({val}))")
            g.emit(depth, f"if {o} > {k}: {d}[{val}] = {o} - {k}")
            g.emit(depth, f"elif {o} == {k}: del {d}[{val}]")
            g.emit(depth, f"else: raise KeyError({val})")

        def emit_add_inline(d: str, h: str, val: str, k: Any, depth: int) -> None:
            g.emit(depth, f"{d}[{val}] = {d}.get({val}, 0) + {k}")
            g.emit(depth, f"{h} += {'' if k == 1 else f'{k} * '}(_hget({val}) or _th({val}))")

        def gen_apply_body(depth: int, cache: dict, unpack: bool) -> None:
            if variables and unpack:
                g.emit(depth, ", ".join(vname(v) for v in variables) + ", = b")
            if tr.code is not None:
                if code_outputs:
                    g.emit(depth, ", ".join(vname(v) for v in code_outputs)
                           + f", = _code_out({call_code(tr.code)}, {code_outputs!r}, {where!r})")
                    for o in code_outputs:
                        decl = scope.get(o)
                        if decl is not None and decl.colour_set is not None and check_colours:
                            ocs = g.const(decl.colour_set, "_cs")
                            g.emit(depth, f"if {vname(o)} not in {ocs}: raise {g.const(_output_error, '_oe')}"
                                          f"({vname(o)}, {o!r}, {where!r}, {ocs})")
                else:
                    g.emit(depth, call_code(tr.code))
            if timed_net:
                if callable(tr.delay):
                    g.emit(depth, f"_tdelay = {call_code(tr.delay)}")
                    g.emit(depth, f"if not _tdelay >= 0: raise {g.const(_delay_error, '_de')}(_tdelay, {where!r}, 'the transition delay')")
                else:
                    g.emit(depth, f"_tdelay = {tr.delay!r}")
            g.emit(depth, "K = list(PK)" if cache.get("__explore__") else "L = list(M)")
            for pidx in touched:
                pl = places[pidx]
                timed = pl.colour_set.timed
                # pure read (double arcs with the same inscription): nothing changes
                if (not timed and pidx not in resets and pidx in in_arcs and pidx in out_arcs
                        and _same_arcs(in_arcs[pidx], out_arcs[pidx])):
                    continue
                memo = cache.get("__explore__") and pidx in memo_places
                if memo:
                    # the new id of this place depends only on its old id and the token values
                    # the occurrence moves: look it up before building the multiset
                    vals = [value_code(term) for _, term in ins.get(pidx, ())]
                    vals += [value_code(term) for _, term, _ in outs.get(pidx, ())]
                    mk, mj = g.tmp("_mk"), g.tmp("_mj")
                    g.emit(depth, f"{mk} = (PK[{pidx}], {''.join(v + ', ' for v in vals)})")
                    g.emit(depth, f"{mj} = _X{pidx}.get({mk})")
                    g.emit(depth, f"if {mj} is None:")
                    depth += 1
                d = g.tmp("_d")
                h = g.tmp("_h")
                if pidx in resets:
                    g.emit(depth, f"{d} = {{}}")
                    g.emit(depth, f"{h} = 0")
                else:
                    src = f"_P{pidx}" if cache.get("__fused__") and pidx in ins else f"M[{pidx}]._d"
                    g.emit(depth, f"{d} = dict({src})")
                    if not timed:
                        g.emit(depth, f"{h} = M[{pidx}]._h")
                    for i, (k, term) in enumerate(ins.get(pidx, ())):
                        if isinstance(term, Pattern):
                            val = value_code(term)
                            if timed:
                                g.emit(depth, f"_sub_t({d}, {val}, {k})")
                            else:
                                if not isinstance(term, Var):
                                    v = g.tmp("_v")
                                    g.emit(depth, f"{v} = {val}")
                                    val = v
                                emit_sub_inline(d, h, val, k, depth)
                        else:
                            r = cache.get((pidx, i))
                            if r is None:
                                r = g.tmp("_r")
                                g.emit(depth, f"{r} = {call_code(term)}")
                            if timed:
                                g.emit(depth, f"_sub_e({d}, {r}, {k}, True)")
                            else:
                                g.emit(depth, f"if isinstance({r}, _MSType):")
                                v, n = g.tmp("_v"), g.tmp("_n")
                                g.emit(depth + 1, f"for {v}, {n} in {r}._d.items():")
                                emit_sub_inline(d, h, v, f"({n} * {k})", depth + 2)
                                g.emit(depth, "else:")
                                emit_sub_inline(d, h, r, k, depth + 1)
                member = g.const(_member_test(pl.colour_set), "_in")
                cs = g.const(pl.colour_set, "_cs")
                for k, term, adelay in outs.get(pidx, ()):
                    if isinstance(term, Pattern):
                        val = value_code(term)
                        needs_check = check_colours and _needs_check(term, pl, bound_cs, code_outputs)
                        if isinstance(term, Const) and check_colours:
                            pl.colour_set.check(term.value, f"{where}, output arc to place {pl.name}")
                        if needs_check or not isinstance(term, Var):
                            t = g.tmp()
                            g.emit(depth, f"{t} = {val}")
                            val = t
                        if needs_check:
                            g.emit(depth, f"if {not_member(val, member)}: raise {g.const(_colour_error, '_ce')}({val}, {pl.name!r}, {where!r}, {cs})")
                        if timed:
                            g.emit(depth, f"_put({d}, {val}, now + _tdelay + {_delay_code(adelay, call_code)}, {k})")
                        else:
                            emit_add_inline(d, h, val, k, depth)
                    else:
                        r = g.tmp("_r")
                        g.emit(depth, f"{r} = {call_code(term)}")
                        helper = g.const(_add_expr, "_ae")
                        chk = member if check_colours else "None"
                        if timed:
                            g.emit(depth, f"{helper}({d}, {r}, {k}, {chk}, {cs}, {pl.name!r}, {where!r}, now + _tdelay + {_delay_code(adelay, call_code)})")
                        else:
                            g.emit(depth, f"if isinstance({r}, _MSType):")
                            v, n = g.tmp("_v"), g.tmp("_n")
                            g.emit(depth + 1, f"for {v}, {n} in {r}._d.items():")
                            if check_colours:
                                g.emit(depth + 2, f"if {not_member(v, member)}: raise {g.const(_colour_error, '_ce')}({v}, {pl.name!r}, {where!r}, {cs})")
                            emit_add_inline(d, h, v, f"({n} * {k})", depth + 2)
                            g.emit(depth, "else:")
                            if check_colours:
                                g.emit(depth + 1, f"if {not_member(r, member)}: raise {g.const(_colour_error, '_ce')}({r}, {pl.name!r}, {where!r}, {cs})")
                            emit_add_inline(d, h, r, k, depth + 1)
                if timed:
                    g.emit(depth, f"L[{pidx}] = _TMS({d})")
                elif memo:
                    g.emit(depth, f"{mj} = _I{pidx}({d}, {h})")
                    g.emit(depth, f"if len(_X{pidx}) >= {_MEMO_LIMIT}: _X{pidx}.clear()")
                    g.emit(depth, f"_X{pidx}[{mk}] = {mj}")
                    depth -= 1
                    g.emit(depth, f"K[{pidx}] = {mj}")
                elif cache.get("__explore__"):
                    # the store's place table interns the new contents: its id goes into the key
                    g.emit(depth, f"K[{pidx}] = _I{pidx}({d}, {h})")
                else:
                    m = g.tmp("_ms")
                    g.emit(depth, f"{m} = _onew(_MSType); {m}._d = {d}; {m}._h = {h}; {m}._n = None")
                    g.emit(depth, f"L[{pidx}] = {m}")

        def gen_enum(mode: str) -> str:
            """``"enum"``: the enabled bindings; ``"succ"``: fused with firing, yields
            ``(binding element, state)``; ``"explore"``: fused with firing and with
            interning the changed places through a state store's per-place
            ``intern_counts(counts, hash) -> id`` functions *I* (and memos *X*
            of place updates: (old id, values moved) -> new id), yields
            ``((transition, values), key)``."""
            fused = mode != "enum"
            g.lines = []
            if mode == "explore":
                g.emit(0, "def explore(I, X, M, PK):")
            else:
                g.emit(0, "def succ(M):" if fused else "def enum(M):")
            if fused:
                g.emit(1, "now = 0")
            depth = 1
            g.emit(depth, "try:")
            depth = 2
            input_places = sorted(ins)
            for pidx in input_places:
                g.emit(depth, f"_P{pidx} = M[{pidx}]._d")
            if mode == "explore":
                for pidx in sorted(written):
                    g.emit(depth, f"_I{pidx} = I[{pidx}]")
                for pidx in sorted(memo_places):
                    g.emit(depth, f"_X{pidx} = X[{pidx}]")
            for pidx, w in inhibitors:
                if w == 1:
                    g.emit(depth, f"if M[{pidx}]._d: return")
                else:
                    g.emit(depth, f"if M[{pidx}].size >= {w}: return")
            for pidx in input_places:
                if any(isinstance(t, Pattern) for _, t in ins[pidx]):
                    g.emit(depth, f"if not _P{pidx}: return")
            if timed_net:
                g.emit(depth, "_rt = 0")

            bnd: set[str] = set()
            cache: dict = {}
            guards_left = list(tr.guard)
            checks_left = list(input_places)
            fail = "return"
            single_matched: set[int] = set()

            def place_vars(pidx: int) -> set[str]:
                out: set[str] = set()
                for _, term in ins[pidx]:
                    out.update(_vars_of(term))
                return out

            def emit_ready(depth: int, fail: str) -> None:
                for gd in list(guards_left):
                    if set(parameters(gd)) <= bnd:
                        r = g.tmp("_gv")  # a guard returns a bool: "no", 1 or None are errors, not "true"
                        g.emit(depth, f"{r} = {call_code(gd)}")
                        g.emit(depth, f"if {r} is not True and ({r} is False or _gbool({r}, "
                                      f"{g.const(_guard_label(gd, where), '_gl')}) is False): {fail}")
                        guards_left.remove(gd)
                for pidx in list(checks_left):
                    if place_vars(pidx) <= bnd:
                        checks_left.remove(pidx)
                        if pidx in single_matched:
                            continue
                        emit_check(pidx, depth, fail)

            def emit_check(pidx: int, depth: int, fail: str) -> None:
                terms = ins[pidx]
                timed = places[pidx].colour_set.timed
                d = f"_P{pidx}"
                if not timed and len(terms) == 1 and isinstance(terms[0][1], Pattern):
                    k, term = terms[0]
                    val = value_code(term)
                    if k == 1:
                        g.emit(depth, f"if {val} not in {d}: {fail}")
                    else:
                        g.emit(depth, f"if {d}.get({val}, 0) < {k}: {fail}")
                    return
                incs = f"{g.const(places[pidx].colour_set, '_cs')}, {places[pidx].name!r}, {where!r}"
                if not timed and len(terms) == 1:
                    k, term = terms[0]
                    e = g.tmp("_e")
                    g.emit(depth, f"{e} = {call_code(term)}")
                    cache[(pidx, 0)] = e
                    g.emit(depth, f"if isinstance({e}, _MSType):")
                    g.emit(depth + 1, f"if not _covers({d}, {{_v: _n * {k} for _v, _n in {e}._d.items()}}): "
                                      f"_incs({e}, {incs}); {fail}")
                    g.emit(depth, f"elif {d}.get({e}, 0) < {k}: _incs({e}, {incs}); {fail}")
                    return
                if timed and len(terms) == 1 and isinstance(terms[0][1], Pattern):
                    k, term = terms[0]
                    t = g.tmp()
                    g.emit(depth, f"{t} = {d}.get({value_code(term)})")
                    g.emit(depth, f"if {t} is None or len({t}) < {k}: {fail}")
                    early = f" - {in_delay[pidx]!r}" if pidx in in_delay else ""
                    g.emit(depth, f"if {t}[{k - 1}]{early} > _rt: _rt = {t}[{k - 1}]{early}")
                    return
                m = g.tmp("_m")
                g.emit(depth, f"{m} = {{}}")
                exprs: list[str] = []
                for i, (k, term) in enumerate(terms):
                    if isinstance(term, Pattern):
                        val = value_code(term)
                        g.emit(depth, f"{m}[{val}] = {m}.get({val}, 0) + {k}")
                    else:
                        e = g.tmp("_e")
                        g.emit(depth, f"{e} = {call_code(term)}")
                        cache[(pidx, i)] = e
                        exprs.append(e)
                        g.emit(depth, f"_acc({m}, {e}, {k})")
                fail = "".join(f"_incs({e}, {incs}); " for e in exprs) + fail
                if timed:
                    r = g.tmp("_r")
                    g.emit(depth, f"{r} = _ready({d}, {m})")
                    g.emit(depth, f"if {r} is None: {fail}")
                    if pidx in in_delay:
                        g.emit(depth, f"{r} = {r} - {in_delay[pidx]!r}")
                    g.emit(depth, f"if {r} > _rt: _rt = {r}")
                else:
                    g.emit(depth, f"if not _covers({d}, {m}): {fail}")

            emit_ready(depth, fail)
            loop_no = itertools.count()

            def open_loop(header: str, depth: int) -> int:
                if timed_net:
                    saved = f"_rtl{next(loop_no)}"
                    g.emit(depth, f"{saved} = _rt")
                    g.emit(depth, header)
                    g.emit(depth + 1, f"_rt = {saved}")
                else:
                    g.emit(depth, header)
                return depth + 1

            for pidx, k, pat in matchers:
                tok = g.tmp("_tok")
                timed = places[pidx].colour_set.timed
                alone = len(ins[pidx]) == 1
                depth = open_loop(f"for {tok} in _P{pidx}:", depth)
                fail = "continue"
                if alone and not timed and k > 1:
                    g.emit(depth, f"if _P{pidx}[{tok}] < {k}: continue")
                if alone and timed:
                    ts = g.tmp()
                    g.emit(depth, f"{ts} = _P{pidx}[{tok}]")
                    if k > 1:
                        g.emit(depth, f"if len({ts}) < {k}: continue")
                match_code(pat, tok, bnd, depth, fail, places[pidx].colour_set)
                if alone:
                    single_matched.add(pidx)
                    if timed:
                        early = f" - {in_delay[pidx]!r}" if pidx in in_delay else ""
                        g.emit(depth, f"if {ts}[{k - 1}]{early} > _rt: _rt = {ts}[{k - 1}]{early}")
                emit_ready(depth, fail)
            for v in free:
                depth = open_loop(f"for {vname(v)} in {g.const(bound_cs[v].all(), '_all')}:", depth)
                fail = "continue"
                bnd.add(v)
                emit_ready(depth, fail)
            assert not guards_left and not checks_left, (guards_left, checks_left)
            btuple = "(" + "".join(vname(v) + ", " for v in variables) + ")"
            if mode == "explore":
                cache["__fused__"] = True
                cache["__explore__"] = True
                gen_apply_body(depth, cache, unpack=False)
                g.emit(depth, f"yield (_T, {btuple}), tuple(K)")
            elif fused:
                cache["__fused__"] = True
                gen_apply_body(depth, cache, unpack=False)
                g.emit(depth, f"yield _tnew(_BE, (_T, {btuple})), _tnew(_State, (tuple(L), 0))")
            elif timed_net:
                g.emit(depth, f"yield {btuple}, _rt")
            else:
                g.emit(depth, f"yield {btuple}")
            g.emit(1, "except _CPNError as e:")
            g.emit(2, f"raise _ctx(e, locals(), {where!r}, globals())")
            g.emit(1, "except Exception as e:")
            g.emit(2, f"raise _IE(_explain(e, locals(), {where!r}, globals())) from e")
            return "\n".join(g.lines)

        enum_src = gen_enum("enum")
        fused_src = gen_enum("succ") + "\n\n" + gen_enum("explore") if not timed_net else ''

        # apply
        g.lines = []
        g.emit(0, "def apply(M, b, now):")
        g.emit(1, "try:")
        gen_apply_body(2, {}, unpack=True)
        depth = 2
        g.emit(depth, "return tuple(L)")
        g.emit(1, "except _CPNError as e:")
        g.emit(2, f"raise _ctx(e, locals(), {where!r}, globals())")
        g.emit(1, "except Exception as e:")
        g.emit(2, f"raise _IE(_explain(e, locals(), {where!r}, globals())) from e")
        apply_src = "\n".join(g.lines)

        source = enum_src + "\n\n" + apply_src + "\n\n" + fused_src + "\n"
        ns = dict(g.ns)
        ns["_explain"] = _explain
        ns["_ctx"] = _in_context
        ns["_gbool"] = _guard_bool
        ns["_incs"] = _input_in_cs
        ns["_labels"] = _inscription_labels(tr, ins, outs, places)
        ns["_src"] = source.split("\n")
        exec(compile(source, f"<cpn transition {ft.name}>", "exec"), ns)
        return ns, source

    inputs = frozenset(ins) | frozenset(p for p, _ in inhibitors)
    writes = written
    return CompiledTransition(
        index=ft.index,
        name=ft.name,
        priority=tr.priority,
        variables=variables,
        reads=frozenset(inputs),
        writes=frozenset(writes),
        inputs=frozenset(ins),
        outputs=frozenset(outs),
        build=build,
        memo_places=memo_places,
    )


def _same_arcs(a: list, b: list) -> bool:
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


def _delay_code(d: Any, call_code: Callable) -> str:
    if d is None:
        return "0"
    if callable(d):
        return f"_nonneg({call_code(d)})"
    if _num(d):
        return repr(d)
    raise InscriptionError(f"bad delay {d!r}")


def _component_cs(cs: ColourSet, i: int) -> ColourSet:
    comps = getattr(cs, "components", None)
    if comps is None and hasattr(cs, "fields"):
        comps = tuple(cs.fields.values())  # type: ignore[attr-defined]
    if comps is None and hasattr(cs, "base"):
        return _component_cs(cs.base, i)  # type: ignore[attr-defined]
    if comps is not None and i < len(comps):
        return comps[i]
    return cs


def _needs_check(term: Any, pl: FlatPlace, bound_cs: dict, code_outputs: tuple) -> bool:
    if isinstance(term, Const):
        return False  # checked once at compile time
    if isinstance(term, Var):
        if term.name in code_outputs:
            return True
        src = bound_cs.get(term.name)
        return src is None or not same_colour_set(src, pl.colour_set)
    return True


def _inscription_labels(tr: Any, ins: dict, outs: dict, places: list) -> dict:
    """``{code object: "the guard" / "the arc expression to place P" / ...}``."""
    labels: dict = {}

    def add(fn: Any, label: str) -> None:
        code = getattr(fn, "__code__", None)
        if code is not None:
            labels.setdefault(code, label)

    for gd in tr.guard:
        add(gd, "the guard")
    if tr.code is not None:
        add(tr.code, "the code segment")
    if callable(tr.delay):
        add(tr.delay, "the transition delay")
    for pidx, terms in ins.items():
        for _, term in terms:
            if not isinstance(term, Pattern):
                add(term, f"the arc expression from place {places[pidx].name}")
    for pidx, terms in outs.items():
        for _, term, d in terms:
            if not isinstance(term, Pattern):
                add(term, f"the arc expression to place {places[pidx].name}")
            if callable(d):
                add(d, f"the delay of the arc to place {places[pidx].name}")
    return labels


def _explain(e: BaseException, loc: dict, where: str, ns: dict) -> str:
    """The message of an inscription failure: which inscription, where in the
    user's file, and the binding."""
    labels = ns["_labels"]
    label, origin = "an inscription", ""
    first = e.__traceback__
    tb = first.tb_next if first is not None else None  # skip the generated frame
    while tb is not None:
        code = tb.tb_frame.f_code
        if code in labels:
            label = labels[code]
            origin = f" ({code.co_filename}:{tb.tb_lineno})"
            break
        tb = tb.tb_next
    if tb is None and first is not None:
        # the failure is in the generated code, using what an inscription returned:
        # name the inscription called last before the failing line
        lines = ns.get("_src", [])
        for i in range(min(first.tb_lineno, len(lines)) - 1, -1, -1):
            for name in re.findall(r"\b(_f\d+)\(", lines[i]):
                code = getattr(ns.get(name), "__code__", None)
                if code in labels:
                    label = labels[code]
                    break
            else:
                continue
            break
    binding = ",".join(f"{k[2:]}={v!r}" for k, v in loc.items() if k.startswith("v_"))
    hint = ""
    if isinstance(e, TypeError) and "unhashable" in str(e):
        hint = "; an arc expression must return a MultiSet (cpn.ms(...)) or one hashable token, not a list/set/dict"
    return f"{where}: {label}{origin} raised {type(e).__name__}: {e} for binding <{binding}>{hint}"


def _guard_label(gd: Callable, where: str) -> str:
    code = getattr(gd, "__code__", None)
    origin = f" ({code.co_filename}:{code.co_firstlineno})" if code is not None else ""
    return f"{where}: the guard{origin}"


def _guard_bool(value: Any, label: str) -> bool:
    """What a guard returned, as a bool: a numpy bool is one; anything else is an error."""
    if type(value).__module__ == "numpy" and type(value).__name__ in ("bool", "bool_"):
        return bool(value)
    raise InscriptionError(f"{label} returned {value!r} ({type(value).__name__}); a guard must return a bool")


def _input_in_cs(r: Any, cs: ColourSet, place: str, where: str) -> None:
    """Raise when an input-arc expression asks for a token its place can never hold
    (called only when the demand is not covered, so the check costs nothing otherwise)."""
    for v in (r.distinct() if isinstance(r, MultiSet) else (r,)):
        if v not in cs:
            raise ColourError(
                f"{where} takes token {v!r} from place {place} (its input arc expression returned it), "
                f"which is not in colour set {cs.describe()}"
            )


def _in_context(e: CPNError, loc: dict, where: str, ns: dict) -> CPNError:
    """*e*, raised inside an inscription, with the transition instance, the inscription
    and the binding in front of its message (unless it names the transition already)."""
    if where in str(e):
        return e
    try:
        new = type(e)(_explain(e, loc, where, ns))
    except Exception:  # noqa: BLE001 -- an error class with another signature
        new = InscriptionError(_explain(e, loc, where, ns))
    new.__cause__ = e
    return new


def _output_error(value: Any, var: str, where: str, cs: ColourSet) -> ColourError:
    return ColourError(
        f"{where}: the code segment bound output variable {var!r} to {value!r}, "
        f"which is not in its colour set {cs.describe()}"
    )


def _delay_error(value: Any, where: str, what: str) -> InscriptionError:
    return InscriptionError(f"{where}: {what} returned {value!r}; delays must be numbers >= 0")


def _nonneg(value: Any) -> Any:
    if not value >= 0:
        raise InscriptionError(f"an arc delay returned {value!r}; delays must be numbers >= 0")
    return value


def _colour_error(value: Any, place: str, where: str, cs: ColourSet) -> ColourError:
    return ColourError(
        f"{where} produced token {value!r} on place {place}, which is not in colour set {cs.describe()}"
    )


def _member_test(cs: ColourSet) -> Any:
    """A container answering ``v in it`` fast: a frozenset for small finite sets
    of ints or strings (where no value of another type compares equal except
    ``True``/``1.0`` for ints, which the generated code rules out), else the
    colour set itself."""
    try:
        if cs.is_finite and cs.size <= ENUMERATION_LIMIT:
            values = cs.all()
            if all(isinstance(v, str) for v in values) or all(
                isinstance(v, int) and not isinstance(v, bool) for v in values
            ):
                return _IntOrStrSet(values)
    except TypeError:  # unhashable values
        pass
    return cs


class _IntOrStrSet(frozenset):
    """Marks a frozenset of ints or strings for :func:`compile_transition`."""

    __slots__ = ()

    @property
    def ints(self) -> bool:
        return any(isinstance(v, int) for v in self)


def _add_expr(d: dict, r: Any, k: int, member: Any, cs: ColourSet, place: str, where: str, t: Any) -> None:
    if isinstance(r, TimedMultiSet):
        items = [(v, ts) for v, ts in r.timed_items()]
        for v, ts in items:
            if member is not None and v not in member:
                raise _colour_error(v, place, where, cs)
            if t is None:
                _add_untimed(d, v, k)
            else:
                _put(d, v, t + ts, k)
        return
    if isinstance(r, MultiSet):
        for v, n in r.items():
            if member is not None and v not in member:
                raise _colour_error(v, place, where, cs)
            if t is None:
                _add_untimed(d, v, n * k)
            else:
                _put(d, v, t, n * k)
        return
    if member is not None and r not in member:
        raise _colour_error(r, place, where, cs)
    if t is None:
        _add_untimed(d, r, k)
    else:
        _put(d, r, t, k)
