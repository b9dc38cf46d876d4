"""Simulation logs: write, read and replay.

A log is a list of :class:`cpn.simulator.LogEntry` (step, model time,
binding element).  On disk it is **JSON Lines** (UTF-8), one JSON object per
line:

* line 1, the header: ``{"format": "cpn-simulation-log", "version": 1,
  "net": NAME, "seed": SEED}`` (``seed`` may be ``null``);
* then one line per step: ``{"step": 1, "time": 0, "transition":
  "Top'Take 1", "binding": {"p": "1"}}`` -- the transition *instance* by
  name, each variable's value as a **Python literal** string (``repr`` of
  plain values, read back with :func:`ast.literal_eval`).  Colour-set values
  are written as their plain Python equivalents: index values as ``int``,
  records and union values as tuples, lists as tuples.  They compare equal to
  the engine's values, so replay finds the enabled binding element that
  matches.

:func:`replay` re-fires the logged binding elements one by one with
:meth:`cpn.Net.fire`, checking that each is enabled (and occurs at the logged
model time).

>>> import cpn, io
>>> from cpn.simulator import Simulator
>>> PH = cpn.colours.index("PH", 1, 3)
>>> p = cpn.var("p", PH)
>>> top = cpn.Module("Ring")
>>> a = top.place("A", PH, init=PH.all())
>>> mv = top.transition("Move")
>>> _ = top.arc(a, mv, p); _ = top.arc(mv, a, lambda p: PH.succ(p))
>>> net = cpn.Net(top)
>>> sim = Simulator(net, seed=7, log=True); _ = sim.run(steps=4)
>>> buf = io.StringIO(); write_log(sim.log, buf, net=net, seed=7)
>>> buf.getvalue().splitlines()[1]
'{"step": 1, "time": 0, "transition": "Ring\\'Move 1", "binding": {"p": "1"}}'
>>> _ = buf.seek(0); entries = read_log(buf, net)
>>> replay(net, entries) == sim.state
True
"""

from __future__ import annotations

import ast
import json
import os
from collections.abc import Iterable, Iterator
from typing import IO, Any

from .errors import CPNError, NotEnabledError
from .state import BindingElement, State
from .simulator import LogEntry

__all__ = ["write_log", "read_log", "replay", "LogFormatError", "to_literal", "FORMAT"]

FORMAT = "cpn-simulation-log"
VERSION = 1


class LogFormatError(CPNError, ValueError):
    """A log file that cannot be read (names the line and what was expected)."""


def to_literal(value: Any) -> Any:
    """The plain Python literal value equal to a colour-set value.

    >>> import cpn
    >>> PH = cpn.colours.index("PH", 1, 3)
    >>> to_literal((PH(2), "x", 1.5, None, True))
    (2, 'x', 1.5, None, True)
    """
    if value is None or type(value) in (bool, int, float, str, complex):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return float(value)
    if isinstance(value, str):
        return str(value)
    if isinstance(value, tuple):
        return tuple(to_literal(v) for v in value)
    if isinstance(value, list):
        return [to_literal(v) for v in value]
    if isinstance(value, frozenset):
        return frozenset(to_literal(v) for v in value)
    raise LogFormatError(
        f"value {value!r} of type {type(value).__name__} has no Python-literal form for the simulation log"
    )


def _literal_text(value: Any) -> str:
    v = to_literal(value)
    if isinstance(v, frozenset):
        return "frozenset(" + repr(set(v)) + ")" if v else "frozenset()"
    return repr(v)


def _parse_literal(text: str) -> Any:
    if text.startswith("frozenset(") and text.endswith(")"):
        inner = text[len("frozenset("):-1]
        return frozenset(ast.literal_eval(inner)) if inner else frozenset()
    return ast.literal_eval(text)


def write_log(entries: Iterable[LogEntry], file: str | os.PathLike | IO[str], net: Any = None,
              seed: Any = None) -> None:
    """Write *entries* as JSON Lines to a path (atomically: :func:`cpn.files.write_atomic`)
    or an open text file."""
    if isinstance(file, (str, os.PathLike)):
        import io

        from .files import write_atomic

        buf = io.StringIO()
        write_log(entries, buf, net, seed)
        write_atomic(file, buf.getvalue())
        return
    header = {"format": FORMAT, "version": VERSION, "net": getattr(net, "name", None), "seed": seed}
    file.write(json.dumps(header) + "\n")
    for e in entries:
        be = e.binding_element
        binding = {k: _literal_text(v) for k, v in zip(be.transition.variables, be.values)}
        file.write(json.dumps({"step": e.step, "time": e.time, "transition": be.transition.name,
                               "binding": binding}) + "\n")


def _lines(file: str | os.PathLike | IO[str]) -> Iterator[tuple[int, str]]:
    if isinstance(file, (str, os.PathLike)):
        with open(file, encoding="utf-8") as f:
            yield from enumerate(f.read().splitlines(), 1)
    else:
        yield from enumerate(file.read().splitlines(), 1)


def read_log(file: str | os.PathLike | IO[str], net: Any) -> list[LogEntry]:
    """Read a log written by :func:`write_log`; binding elements are rebuilt on *net*."""
    out: list[LogEntry] = []
    seen_header = False
    for lineno, line in _lines(file):
        if not line.strip():
            continue
        try:
            obj = json.loads(line)
        except json.JSONDecodeError as e:
            raise LogFormatError(f"simulation log line {lineno}: not JSON ({e})") from None
        if not seen_header:
            if obj.get("format") != FORMAT:
                raise LogFormatError(f"simulation log line {lineno}: expected a header with format {FORMAT!r}, got {line[:80]!r}")
            if obj.get("version") != VERSION:
                raise LogFormatError(f"simulation log: version {obj.get('version')!r} is not supported (expected {VERSION})")
            seen_header = True
            continue
        try:
            t = net.transition(obj["transition"])
            binding = {k: _parse_literal(v) for k, v in obj["binding"].items()}
            be = net.binding_element(t.name, **binding)
            out.append(LogEntry(int(obj["step"]), obj["time"], be))
        except (KeyError, TypeError) as e:
            raise LogFormatError(f"simulation log line {lineno}: {e} in {line[:120]!r}") from None
        except (ValueError, SyntaxError) as e:
            raise LogFormatError(f"simulation log line {lineno}: bad value ({e}) in {line[:120]!r}") from None
    if not seen_header:
        raise LogFormatError("simulation log is empty (no header line)")
    return out


def replay(net: Any, entries: Iterable[LogEntry], state: State | None = None, check_time: bool = True,
           simulator: Any = None) -> State:
    """Re-fire the logged binding elements from *state* (default: initial) and
    return the final state.  Each must be enabled -- the enabled binding
    element equal to the logged one is fired with :meth:`cpn.Net.fire` -- and,
    with ``check_time``, occur at the logged model time.  Pass a
    :class:`~cpn.simulator.Simulator` as *simulator* to replay through it (its
    monitors observe the replayed steps); it is not finished."""
    if simulator is not None:
        state = simulator.state
    elif state is None:
        state = net.initial_state
    for e in entries:
        logged = e.binding_element
        match: BindingElement | None = None
        enabled = net.enabled(state)
        for be in enabled:
            if be.transition.index == logged.transition.index and be.values == logged.values:
                match = be
                break
        if match is None:
            raise NotEnabledError(
                f"replay step {e.step}: logged binding element {logged!r} is not enabled at model time "
                f"{state.time} (enabled: {enabled[:10]})"
            )
        state = simulator.fire(match) if simulator is not None else net.fire(state, match)
        if check_time and state.time != e.time:
            raise NotEnabledError(
                f"replay step {e.step}: {logged!r} occurred at model time {state.time}, the log says {e.time}"
            )
    return state
