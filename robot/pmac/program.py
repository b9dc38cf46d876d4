"""Motion program statements and the bounded buffers that hold them.

Program lines are parsed when they are sent to an open buffer (a syntax
error is ``ERR003`` then, as on the card) and stored as :class:`Statement`
values.  A line may hold several statements; all axis words of one line
form one move (``X10 Y20 I5 J0`` is one move).  Statements understood:

=====================  ===================================================
``LINEAR`` ``RAPID``   move modes (blended linear; point-to-point at jog
``CIRCLE1``            speed); circular clockwise / counter-clockwise in
``CIRCLE2``            the XY plane
``ABS`` ``INC``        absolute / incremental axis words
``TA`` ``TS`` ``TM``   acceleration, S-curve and move time, ms
``F``                  feedrate, axis units per Isx90 ms (selects F mode)
``X..W{v}``            axis words (``X10``, ``Y(P1*2)``)
``I J K {v}``          circle centre vector from the start point
``R{v}``               circle radius (< 0: arc longer than 180 degrees)
``DWELL`` ``DELAY``    stop, then wait (ms of program time)
``P1=expr`` ...        assignments to I, P, Q, M variables
``RETURN``             end of program
=====================  ===================================================

Not modelled: ``GOTO``/``GOSUB``/``CALL``, ``WHILE``/``IF``, ``PVT``,
``SPLINE``, ``NORMAL`` (always XY), ``ABS(R)``, ``HOME`` in programs, PLCs.

The buffers share one user memory of ``capacity`` words; each statement uses
one word, a rotary buffer reserves its whole size.  ``ERR006`` is the reply
when a line does not fit.

>>> parse_program_line("LINEARF100X10Y(P1)", 0)[0][2]
Statement(op='MOVE', args=((('X', ('num', 10.0)), ('Y', ('var', 'P', 1))), (), None), text='X10Y(P1)')
>>> mem = ProgramMemory(capacity=3)
>>> mem.store(1, parse_program_line("TA50X1Y2", 0)[0])   # TA + one move
>>> mem.used, mem.free
(2, 1)
"""

from __future__ import annotations

import re
from collections import deque
from dataclasses import dataclass

from robot.pmac.errors import PmacCommandError, PmacValueError
from robot.pmac.expr import Expr, parse_expression, parse_index, parse_value

__all__ = [
    "AXES",
    "Statement",
    "parse_program_line",
    "ProgramMemory",
    "RotaryBuffer",
]

#: Axis letters of a coordinate system, in vector order.
AXES = "XYZABCUVW"

_KEYWORDS_BARE = ("LINEAR", "RAPID", "CIRCLE1", "CIRCLE2", "ABS", "INC", "RETURN")
_KEYWORDS_VALUE = ("DWELL", "DELAY", "TA", "TS", "TM", "F")
_ASSIGN = re.compile(r"([IPQM])(\d+)=")
_CENTRE = re.compile(r"([IJK])(?=[-+.(\d])")
#: Online words that end a program line (handled by the command layer).
_ONLINE_STOP = ("CLOSE", "OPEN", "CLEAR")


@dataclass(frozen=True)
class Statement:
    """One stored motion-program statement.

    ``op`` is a keyword (``'LINEAR'``, ``'TA'``, ``'MOVE'``, ``'ASSIGN'`` ...)
    and ``args`` its parsed operands; ``text`` is the source, for listings.
    """

    op: str
    args: tuple = ()
    text: str = ""


def parse_program_line(
    text: str, pos: int, stop_at_unknown: bool = False
) -> tuple[list[Statement], int]:
    """Parse program statements from ``text[pos:]`` (upper case, no blanks).

    Stops at the end or at an online buffer word (``CLOSE``, ``OPEN``,
    ``CLEAR``); returns the statements and where it stopped.  A word that is
    not a program statement raises ``ERR003``, or with ``stop_at_unknown``
    ends the parse there (the command layer then tries it as an online
    command, as the card executes online-only commands while a buffer is
    open).

    >>> parse_program_line("X1PR", 0, stop_at_unknown=True)[1]
    2
    """
    out: list[Statement] = []
    axes: list[tuple[str, Expr]] = []
    centre: list[tuple[str, Expr]] = []
    radius: list[Expr] = []
    words: list[str] = []
    move_at = -1
    while pos < len(text) and not text.startswith(_ONLINE_STOP, pos):
        try:
            stmt, end = _parse_word(text, pos, axes, centre, radius)
        except PmacCommandError:
            if stop_at_unknown:
                break
            raise
        if stmt is None:
            if move_at < 0:
                move_at = len(out)
            words.append(text[pos:end])
        else:
            out.append(stmt)
        pos = end
    if move_at >= 0:
        args = (tuple(axes), tuple(centre), radius[-1] if radius else None)
        out.insert(move_at, Statement("MOVE", args, "".join(words)))
    return out, pos


def _parse_word(
    text: str,
    pos: int,
    axes: list[tuple[str, Expr]],
    centre: list[tuple[str, Expr]],
    radius: list[Expr],
) -> tuple[Statement | None, int]:
    """One program word; move words are collected and give ``None``."""
    word = next((k for k in _KEYWORDS_BARE if text.startswith(k, pos)), None)
    if word is not None:
        return Statement(word, (), word), pos + len(word)
    word = next((k for k in _KEYWORDS_VALUE if text.startswith(k, pos)), None)
    if word is not None:
        value, end = parse_value(text, pos + len(word))
        return Statement(word, (value,), text[pos:end]), end
    m = _ASSIGN.match(text, pos)
    if m:
        value, end = parse_expression(text, m.end())
        return Statement("ASSIGN", (m.group(1), parse_index(m.group(2), m.group()), value), text[pos:end]), end
    c = text[pos]
    if c in AXES or c == "R" or _CENTRE.match(text, pos):
        value, end = parse_value(text, pos + 1)
        if c in "IJK":
            centre.append((c, value))
        elif c == "R":
            radius.append(value)
        else:
            axes.append((c, value))
        return None, end
    raise PmacCommandError(3, text, f"unknown program word at column {pos + 1}")


class RotaryBuffer:
    """A coordinate system's rotary (streaming) buffer of ``size`` statements."""

    def __init__(self, size: int) -> None:
        self.size = int(size)
        self._queue: deque[Statement] = deque()

    def __len__(self) -> int:
        return len(self._queue)

    @property
    def free(self) -> int:
        return self.size - len(self._queue)

    def push(self, statements: list[Statement], command: str = "") -> None:
        """Queue statements, all or none (``ERR006`` when they do not fit)."""
        if len(statements) > self.free:
            raise PmacCommandError(
                6, command, f"rotary buffer full: {len(self._queue)}/{self.size} used"
            )
        self._queue.extend(statements)

    def pop(self) -> Statement | None:
        """Next statement to execute, or None when the buffer is empty."""
        return self._queue.popleft() if self._queue else None

    def clear(self) -> None:
        self._queue.clear()


class ProgramMemory:
    """User memory holding the numbered program buffers and rotary buffers.

    Parameters
    ----------
    capacity : int
        Words of user memory (one word per stored statement).
    """

    def __init__(self, capacity: int = 4096) -> None:
        if capacity < 0:
            raise PmacValueError(f"capacity must be >= 0 words, got {capacity!r}")
        self.capacity = int(capacity)
        self._programs: dict[int, list[Statement]] = {}
        self._rotary: dict[int, RotaryBuffer] = {}

    @property
    def used(self) -> int:
        """Words in use by programs and rotary reservations."""
        return sum(map(len, self._programs.values())) + sum(
            r.size for r in self._rotary.values()
        )

    @property
    def free(self) -> int:
        return self.capacity - self.used

    def programs(self) -> tuple[int, ...]:
        """Numbers of the existing program buffers."""
        return tuple(sorted(self._programs))

    def program(self, n: int) -> tuple[Statement, ...] | None:
        """The statements of program ``n`` (read-only), None if it does not exist."""
        prog = self._programs.get(n)
        return None if prog is None else tuple(prog)

    def open(self, n: int) -> None:
        """Create program ``n`` if it does not exist (``OPEN PROG n``)."""
        if not 1 <= n <= 32767:
            raise PmacCommandError(3, f"OPEN PROG {n}", "program number outside 1..32767")
        self._programs.setdefault(n, [])

    def store(self, n: int, statements: list[Statement], command: str = "") -> None:
        """Append statements to program ``n``, all or none (``ERR006``)."""
        if len(statements) > self.free:
            raise PmacCommandError(
                6, command, f"user memory full: {self.used}/{self.capacity} words used"
            )
        self._programs.setdefault(n, []).extend(statements)

    def clear(self, n: int) -> None:
        """Empty program ``n`` (``CLEAR``)."""
        if n in self._programs:
            self._programs[n].clear()

    def delete_all(self) -> None:
        self._programs.clear()
        self._rotary.clear()

    def rotary(self, cs: int) -> RotaryBuffer | None:
        return self._rotary.get(cs)

    def define_rotary(self, cs: int, size: int, command: str = "") -> RotaryBuffer:
        """Reserve a rotary buffer of ``size`` statements for ``cs``."""
        old = self._rotary.pop(cs, None)
        if size < 1 or size > self.free:
            if old is not None:
                self._rotary[cs] = old
            raise PmacCommandError(
                6, command, f"cannot reserve {size} words, {self.free} free"
            )
        self._rotary[cs] = RotaryBuffer(size)
        return self._rotary[cs]

    def delete_rotary(self, cs: int) -> None:
        self._rotary.pop(cs, None)
