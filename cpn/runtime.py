"""What the generated code of a transition instance calls at run time.

:mod:`cpn.emit` writes the source of each transition instance's ``enum``,
``apply``, ``succ`` and ``explore``; the source names these helpers (under
short names in its namespace, see :func:`cpn.emit.runtime_namespace`):
updates of a place's ``{value: count}`` dict (untimed) or ``{value: sorted
timestamps}`` dict (timed), the demand and colour-set tests, and the messages
of the errors an inscription can cause, which name the transition instance,
the inscription (with its file and line) and the binding.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

from .colours import ENUMERATION_LIMIT, ColourSet, membership_code
from .errors import CPNError, ColourError, InscriptionError
from .multiset import MultiSet, TimedMultiSet

__all__ = [
    "add_demand", "covers", "ready_time", "sub_untimed", "sub_timed", "sub_expr", "add_untimed", "put_timed",
    "add_expr", "code_out", "explain", "in_context", "guard_label", "guard_bool", "input_in_colour_set",
    "output_error", "delay_error", "nonneg", "colour_error", "member_test", "IntOrStrSet", "is_number",
]


def is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)



def add_demand(dem: dict, r: Any, k: int) -> None:
    if isinstance(r, MultiSet):
        for v, n in r.items():
            dem[v] = dem.get(v, 0) + n * k
    else:
        dem[r] = dem.get(r, 0) + k


def covers(d: dict, dem: dict) -> bool:
    for v, n in dem.items():
        if n and d.get(v, 0) < n:
            return False
    return True


def ready_time(d: dict, dem: dict) -> Any:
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


def sub_untimed(d: dict, v: Any, k: int) -> None:
    c = d[v] - k
    if c:
        d[v] = c
    else:
        del d[v]


def sub_timed(d: dict, v: Any, k: int) -> None:
    rest = d[v][k:]
    if rest:
        d[v] = rest
    else:
        del d[v]


def sub_expr(d: dict, r: Any, k: int, timed: bool) -> None:
    dem: dict = {}
    add_demand(dem, r, k)
    for v, n in dem.items():
        if n:
            (sub_timed if timed else sub_untimed)(d, v, n)


def add_untimed(d: dict, v: Any, k: int) -> None:
    d[v] = d.get(v, 0) + k


def put_timed(d: dict, v: Any, t: Any, k: int) -> None:
    ts = d.get(v)
    if ts is None:
        d[v] = (t,) * k
    elif ts[-1] <= t:
        d[v] = ts + (t,) * k
    else:
        d[v] = tuple(sorted(ts + (t,) * k))


def code_out(result: Any, names: tuple[str, ...], where: str) -> tuple:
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


def explain(e: BaseException, loc: dict, where: str, ns: dict) -> str:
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


def guard_label(gd: Callable, where: str) -> str:
    code = getattr(gd, "__code__", None)
    origin = f" ({code.co_filename}:{code.co_firstlineno})" if code is not None else ""
    return f"{where}: the guard{origin}"


def guard_bool(value: Any, label: str) -> bool:
    """What a guard returned, as a bool: a numpy bool is one; anything else is an error."""
    if type(value).__module__ == "numpy" and type(value).__name__ in ("bool", "bool_"):
        return bool(value)
    raise InscriptionError(f"{label} returned {value!r} ({type(value).__name__}); a guard must return a bool")


def input_in_colour_set(r: Any, cs: ColourSet, place: str, where: str) -> None:
    """Raise when an input-arc expression asks for a token its place can never hold
    (called only when the demand is not covered, so the check costs nothing otherwise)."""
    for v in (r.distinct() if isinstance(r, MultiSet) else (r,)):
        if v not in cs:
            raise ColourError(
                f"{where} takes token {v!r} from place {place} (its input arc expression returned it), "
                f"which is not in colour set {cs.describe()}"
            )


def in_context(e: CPNError, loc: dict, where: str, ns: dict) -> CPNError:
    """*e*, raised inside an inscription, with the transition instance, the inscription
    and the binding in front of its message (unless it names the transition already)."""
    if where in str(e):
        return e
    try:
        new = type(e)(explain(e, loc, where, ns))
    except Exception:  # noqa: BLE001 -- an error class with another signature
        new = InscriptionError(explain(e, loc, where, ns))
    new.__cause__ = e
    return new


def output_error(value: Any, var: str, where: str, cs: ColourSet) -> ColourError:
    return ColourError(
        f"{where}: the code segment bound output variable {var!r} to {value!r}, "
        f"which is not in its colour set {cs.describe()}"
    )


def delay_error(value: Any, where: str, what: str) -> InscriptionError:
    return InscriptionError(f"{where}: {what} returned {value!r}; delays must be numbers >= 0")


def nonneg(value: Any) -> Any:
    if not value >= 0:
        raise InscriptionError(f"an arc delay returned {value!r}; delays must be numbers >= 0")
    return value


def colour_error(value: Any, place: str, where: str, cs: ColourSet) -> ColourError:
    return ColourError(
        f"{where} produced token {value!r} on place {place}, which is not in colour set {cs.describe()}"
    )


def member_test(cs: ColourSet) -> Any:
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
                return IntOrStrSet(values)
    except TypeError:  # unhashable values
        pass
    code = membership_code(cs, "v", "v in cs")
    if code is not None:
        return fast_member(cs, code)
    return cs


class FastMember:
    """``v in it`` is ``v in cs``, by the test :func:`cpn.colours.membership_code` writes
    for a simple colour set (one call instead of the colour set's layers); the
    generated code inlines :attr:`code` (written in terms of ``v`` and ``cs``)."""

    __slots__ = ("cs", "code")

    def __init__(self, cs: ColourSet, code: str) -> None:
        self.cs = cs
        self.code = code


class IntOrStrSet(frozenset):
    """Marks a frozenset of ints or strings (see :func:`member_test`): the generated test
    also refuses bools and floats."""

    __slots__ = ()

    @property
    def ints(self) -> bool:
        return any(isinstance(v, int) for v in self)


def fast_member(cs: ColourSet, code: str) -> FastMember:
    """A :class:`FastMember` of its own class (``__contains__`` is looked up on the type)."""
    ns: dict = {"cs": cs}
    exec(f"def __contains__(self, v):\n    return {code}\n", ns)  # noqa: S102 -- source made from the colour set
    cls = type("FastMember", (FastMember,), {"__slots__": (), "__contains__": ns["__contains__"]})
    return cls(cs, code)


def add_expr(d: dict, r: Any, k: int, member: Any, cs: ColourSet, place: str, where: str, t: Any) -> None:
    if r.__class__ is MultiSet:  # the common case first: ms(...) or empty
        for v, n in r._d.items():
            if member is not None and v not in member:
                raise colour_error(v, place, where, cs)
            if t is None:
                d[v] = d.get(v, 0) + n * k
            else:
                put_timed(d, v, t, n * k)
        return
    if isinstance(r, TimedMultiSet):
        items = [(v, ts) for v, ts in r.timed_items()]
        for v, ts in items:
            if member is not None and v not in member:
                raise colour_error(v, place, where, cs)
            if t is None:
                add_untimed(d, v, k)
            else:
                put_timed(d, v, t + ts, k)
        return
    if isinstance(r, MultiSet):
        for v, n in r.items():
            if member is not None and v not in member:
                raise colour_error(v, place, where, cs)
            if t is None:
                add_untimed(d, v, n * k)
            else:
                put_timed(d, v, t, n * k)
        return
    if member is not None and r not in member:
        raise colour_error(r, place, where, cs)
    if t is None:
        add_untimed(d, r, k)
    else:
        put_timed(d, r, t, k)
