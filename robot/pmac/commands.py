"""The online command language of one communication port.

A :class:`CommandPort` holds what the card keeps per port: the modally
addressed motor (``#n``) and coordinate system (``&n``), and the open
buffer.  :meth:`CommandPort.execute` takes one line, which may hold several
commands (``#1J+#2J-``, ``&1B1R``), and returns the reply lines.  Blanks are
ignored and case does not matter, as on the card; ``;`` starts a comment.
A rejected command stops the rest of the line.

Online commands
---------------
``#n`` ``&n`` (``#``/``&`` alone report the addressed one);
``#n->{def}`` axis definition (``1000X``, ``500X+500Y+100``, ``0`` to remove,
empty to report), ``UNDEFINE``, ``UNDEFINE ALL``;
motor: ``J+ J- J/ J= J={pos} J:{d}`` (relative to commanded) ``J^{d}``
(relative to actual), ``HM`` ``HMZ`` ``K`` ``$`` (close the loop) ``P`` ``V``
``F`` ``?``;
coordinate system: ``B{n}`` ``R`` ``S`` ``Q`` ``A`` ``H`` ``%`` ``%{n}`` ``??``
``PR`` ``DEFINE ROT {n}`` ``DELETE ROT``;
variables: ``P1`` ``P1=expr`` ``P1..3`` ``P1..3=expr`` (I, P, Q, M);
buffers: ``OPEN PROG {n}`` ``OPEN ROT`` ``CLEAR`` ``CLOSE`` ``LIST PROG {n}``
``SIZE``; card: ``$$$`` (reset), control characters ``^A`` (abort all),
``^K`` (kill all), ``^X`` (flush).

While a buffer is open every other word is a program statement
(:mod:`robot.pmac.program`).  ``V`` is in counts per servo cycle and ``P``,
``F`` in counts, as the card reports them.

>>> from robot.pmac.card import Card
>>> port = CommandPort(Card())
>>> port.execute("P1..3=7 P2")
['7']
>>> port.execute("I122 #2 #")
['32', '2']
"""

from __future__ import annotations

import re
from collections.abc import Callable

import numpy as np

from robot.pmac.card import Card
from robot.pmac.errors import PmacCommandError
from robot.pmac.expr import evaluate, finite, parse_expression, parse_index, parse_number
from robot.pmac.motion import AxisDefinition, CoordinateSystem
from robot.pmac.program import AXES, parse_program_line
from robot.pmac.status import cs_status, motor_status

__all__ = ["CommandPort", "format_value", "MAX_POSITION"]

#: the card's position registers hold +-2**47 counts (48 bits)
MAX_POSITION = float(2**47)

_NUM = r"(?:\d+\.?\d*|\.\d+)"
_AXIS_DEF = re.compile(
    rf"((?:[+-]?{_NUM}?[{AXES}])+)([+-]{_NUM}(?![{AXES}\d.]))?|(0)(?![\d.])"
)
_AXIS_TERM = re.compile(rf"([+-]?)({_NUM})?([{AXES}])")
_BUFFER_WORDS = ("CLOSE", "OPEN", "CLEAR")


def format_value(v: float) -> str:
    """A number as the card prints it: integers bare, else up to 4 decimals.

    >>> format_value(32.0), format_value(-0.03125), format_value(1e-7)
    ('32', '-0.0312', '0')
    """
    if float(v).is_integer():
        return str(int(v))
    s = f"{v:.4f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


class CommandPort:
    """One host port of ``card``: modal addressing, open buffer, command parser."""

    def __init__(self, card: Card) -> None:
        self.card = card
        self.motor = 1
        self.cs = 1
        self.open_buffer: tuple[str, int] | None = None  # ('PROG', n) or ('ROT', cs)
        self._table: list[tuple[re.Pattern[str], Callable[[re.Match[str], str], int | None]]] = [
            (re.compile(r"#(\d+)->"), self._axis_definition),
            (re.compile(r"#(\d*)"), self._address_motor),
            (re.compile(r"&(\d*)"), self._address_cs),
            (re.compile(r"OPENPROG(\d+)"), self._open_prog),
            (re.compile(r"OPENROT"), self._open_rot),
            (re.compile(r"CLOSE"), self._close),
            (re.compile(r"CLEAR"), self._clear),
            (re.compile(r"LISTPROG(\d+)"), self._list),
            (re.compile(r"DEFINEROT(\d+)"), self._define_rot),
            (re.compile(r"DELETEROT"), self._delete_rot),
            (re.compile(r"SIZE"), self._size),
            (re.compile(r"UNDEFINEALL"), self._undefine_all),
            (re.compile(r"UNDEFINE"), self._undefine),
            (re.compile(r"\$\$\$"), self._reset),
            (re.compile(r"\$"), self._enable),
            (re.compile(r"HMZ"), self._home_zero),
            (re.compile(r"HM"), self._home),
            (re.compile(r"J([-+/])"), self._jog),
            (re.compile(r"J([=:^])"), self._jog_to),
            (re.compile(r"M(\d+)->"), self._m_definition),
            (re.compile(r"([IPQM])(\d+)(?:\.\.(\d+))?(=)?"), self._variable),
            (re.compile(r"\?\?"), self._cs_status),
            (re.compile(r"\?"), self._motor_status),
            (re.compile(r"%"), self._override),
            (re.compile(r"PR"), self._rotary_remaining),
            (re.compile(r"B(\d+)"), self._point),
            (re.compile(r"[PVF]"), self._query_motor),
            (re.compile(r"K"), self._kill),
            (re.compile(r"[ARSQH]"), self._cs_command),
        ]
        self._out: list[str] = []

    # -- entry point ----------------------------------------------------------------
    def execute(self, line: str) -> list[str]:
        """Run one command line; return its reply lines.

        Raises
        ------
        PmacCommandError
            For the first rejected command; ``exc.partial`` holds the reply
            lines of the commands before it.
        """
        self._out = []
        text = re.sub(r"[ \t]+", "", line.split(";", 1)[0].upper())
        pos = 0
        try:
            while pos < len(text):
                c = text[pos]
                if c < " ":
                    self._control(c)
                    pos += 1
                elif self.open_buffer is not None and not text.startswith(_BUFFER_WORDS, pos):
                    stmts, end = parse_program_line(text, pos, stop_at_unknown=True)
                    self._store(stmts, line)
                    if end == pos:  # an online-only command while the buffer is open
                        pos = self._online(text, pos)
                    else:
                        pos = end
                else:
                    pos = self._online(text, pos)
        except PmacCommandError as exc:
            exc.partial = list(self._out)  # type: ignore[attr-defined]
            raise
        return list(self._out)

    def _online(self, text: str, pos: int) -> int:
        for pattern, handler in self._table:
            m = pattern.match(text, pos)
            if m:
                end = handler(m, text)
                return m.end() if end is None else end
        raise PmacCommandError(3, text[pos:], f"unrecognized at column {pos + 1}")

    def _control(self, c: str) -> None:
        now = self.card.time
        if c == "\x01":  # ^A abort all
            for cs in self.card.coord_systems.values():
                cs.abort(now)
            for mt in self.card.motors.values():
                if mt.closed_loop and mt.path is not None:
                    mt.brake(now)
        elif c == "\x0b":  # ^K kill all
            for cs in self.card.coord_systems.values():
                if cs.running:
                    cs.abort(now, "killed")
            for mt in self.card.motors.values():
                mt.kill()
        elif c == "\x18":  # ^X flush
            self._out.clear()

    # -- helpers ------------------------------------------------------------------------
    @property
    def _cs(self) -> CoordinateSystem:
        return self.card.coord_systems[self.cs]

    def _motor_free(self, cmd: str) -> None:
        cs = self.card.cs_of(self.motor)
        if cs is not None and cs.running:
            raise PmacCommandError(1, cmd, f"motor {self.motor} is in &{cs.number}, running a program")

    def _motor_closed(self, cmd: str) -> None:
        if not self.card.motors[self.motor].closed_loop:
            raise PmacCommandError(12, cmd, f"motor {self.motor} is killed (open loop)")

    def _store(self, stmts: list, line: str) -> None:
        if not stmts:
            return
        kind, n = self.open_buffer  # type: ignore[misc]
        if kind == "PROG":
            self.card.memory.store(n, stmts, line.strip())
        else:
            rot = self.card.memory.rotary(n)
            assert rot is not None
            rot.push(stmts, line.strip())

    # -- addressing and definitions ----------------------------------------------------
    def _address_motor(self, m: re.Match[str], text: str) -> None:
        if not m.group(1):
            self._out.append(str(self.motor))
            return
        n = parse_index(m.group(1), m.group())
        if n not in self.card.motors:
            raise PmacCommandError(3, m.group(), f"no motor {n}; the card has 1..{self.card.n_motors}")
        self.motor = n

    def _address_cs(self, m: re.Match[str], text: str) -> None:
        if not m.group(1):
            self._out.append(str(self.cs))
            return
        n = parse_index(m.group(1), m.group())
        if n not in self.card.coord_systems:
            raise PmacCommandError(3, m.group(), f"no coordinate system {n}; 1..{self.card.n_cs}")
        self.cs = n

    def _axis_definition(self, m: re.Match[str], text: str) -> int:
        n = parse_index(m.group(1), m.group())
        if n not in self.card.motors:
            raise PmacCommandError(3, m.group(), f"no motor {n}")
        self.motor = n
        d = _AXIS_DEF.match(text, m.end())
        if d is None:  # query
            defn = self._cs.definitions.get(n)
            self._out.append(defn.text() if defn else "0")
            return m.end()
        cs = self._cs
        owner = self.card.cs_of(n)
        for c in {cs, owner} - {None}:
            if c.running:  # type: ignore[union-attr]
                raise PmacCommandError(1, text[m.start():d.end()], f"&{c.number} is running")  # type: ignore[union-attr]
        if owner is not None:
            del owner.definitions[n]
        if d.group(3) is None:
            coeffs = np.zeros(len(AXES))
            for sign, num, axis in _AXIS_TERM.findall(d.group(1)):
                value = finite(float(num), d.group(), "scale factor") if num else 1.0
                coeffs[AXES.index(axis)] += -value if sign == "-" else value
            offset = finite(float(d.group(2)), d.group(), "offset") if d.group(2) else 0.0
            cs.definitions[n] = AxisDefinition(coeffs, offset)
        return d.end()

    def _undefine(self, m: re.Match[str], text: str) -> None:
        if self._cs.running:
            raise PmacCommandError(1, "UNDEFINE", f"&{self.cs} is running")
        self._cs.definitions.clear()

    def _undefine_all(self, m: re.Match[str], text: str) -> None:
        if any(cs.running for cs in self.card.coord_systems.values()):
            raise PmacCommandError(1, "UNDEFINE ALL", "a program is running")
        for cs in self.card.coord_systems.values():
            cs.definitions.clear()

    # -- buffers ---------------------------------------------------------------------
    def _open_prog(self, m: re.Match[str], text: str) -> None:
        n = parse_index(m.group(1), m.group())
        for cs in self.card.coord_systems.values():
            if cs.running and cs.program_number == n:
                raise PmacCommandError(1, m.group(), f"PROG {n} is running in &{cs.number}")
        self.card.memory.open(n)
        self.open_buffer = ("PROG", n)

    def _open_rot(self, m: re.Match[str], text: str) -> None:
        if self.card.memory.rotary(self.cs) is None:
            raise PmacCommandError(3, "OPEN ROT", f"&{self.cs} has no rotary buffer (DEFINE ROT n)")
        self.open_buffer = ("ROT", self.cs)

    def _close(self, m: re.Match[str], text: str) -> None:
        self.open_buffer = None

    def _clear(self, m: re.Match[str], text: str) -> None:
        if self.open_buffer is None:
            raise PmacCommandError(5, "CLEAR", "no buffer is open")
        kind, n = self.open_buffer
        if kind == "PROG":
            self.card.memory.clear(n)
        else:
            rot = self.card.memory.rotary(n)
            if rot is not None:
                rot.clear()

    def _list(self, m: re.Match[str], text: str) -> None:
        prog = self.card.memory.program(parse_index(m.group(1), m.group()))
        if prog is None:
            raise PmacCommandError(15, m.group(), f"no PROG {m.group(1)}")
        self._out.extend(s.text for s in prog)

    def _define_rot(self, m: re.Match[str], text: str) -> None:
        if self._cs.running and self._cs.program_number == 0:
            raise PmacCommandError(1, m.group(), f"&{self.cs} is running its rotary buffer")
        self.card.memory.define_rotary(self.cs, parse_index(m.group(1), m.group()), m.group())

    def _delete_rot(self, m: re.Match[str], text: str) -> None:
        if self._cs.running and self._cs.program_number == 0:
            raise PmacCommandError(1, m.group(), f"&{self.cs} is running its rotary buffer")
        self.card.memory.delete_rotary(self.cs)

    def _size(self, m: re.Match[str], text: str) -> None:
        self._out.append(str(self.card.memory.free))

    def _rotary_remaining(self, m: re.Match[str], text: str) -> None:
        rot = self.card.memory.rotary(self.cs)
        self._out.append(str(len(rot) if rot is not None else 0))

    def _reset(self, m: re.Match[str], text: str) -> None:
        self.card.reset()
        self.motor, self.cs, self.open_buffer = 1, 1, None

    # -- variables -------------------------------------------------------------------
    def _m_definition(self, m: re.Match[str], text: str) -> None:
        raise PmacCommandError(3, m.group(), "M-variable definitions are not modelled")

    def _variable(self, m: re.Match[str], text: str) -> int | None:
        kind, first = m.group(1), parse_index(m.group(2), m.group())
        last = parse_index(m.group(3), m.group()) if m.group(3) else first
        if last < first:
            raise PmacCommandError(3, m.group(), f"range {first}..{last} is empty")
        if m.group(4):
            tree, end = parse_expression(text, m.end())
            value = evaluate(tree, self.card.vars.get)
            for n in range(first, last + 1):
                self.card.set_variable(kind, n, value)
            return end
        for n in range(first, last + 1):
            self._out.append(format_value(self.card.vars.get(kind, n)))
        return None

    # -- motor commands --------------------------------------------------------------
    def _query_motor(self, m: re.Match[str], text: str) -> None:
        mt = self.card.motors[self.motor]
        c = m.group()
        if c == "P":
            v = mt.position
        elif c == "F":
            v = mt.following_error
        else:
            v = mt.velocity * self.card.servo_period
        self._out.append(format_value(v))

    def _motor_status(self, m: re.Match[str], text: str) -> None:
        self._out.append(motor_status(self.card, self.motor))

    def _jog(self, m: re.Match[str], text: str) -> None:
        cmd = m.group()
        mt = self.card.motors[self.motor]
        now = self.card.time
        if m.group(1) == "/":
            self._motor_free(cmd)
            if not mt.closed_loop:
                mt.enable()
            else:
                mt.homing = None
                mt.jog_velocity(now, 0.0)
            return
        self._motor_free(cmd)
        self._motor_closed(cmd)
        mt.prejog = mt.commanded
        mt.homing = None
        speed = mt.ivar(22) * 1000.0
        mt.jog_velocity(now, speed if m.group(1) == "+" else -speed)

    def _jog_to(self, m: re.Match[str], text: str) -> int:
        kind = m.group(1)
        num = parse_number(text, m.end())
        cmd = text[m.start(): num[1] if num else m.end()]
        if num is None and kind != "=":
            raise PmacCommandError(3, cmd, "expected a distance")
        mt = self.card.motors[self.motor]
        self._motor_free(cmd)
        self._motor_closed(cmd)
        if kind == "=":
            if num is None:
                target = mt.prejog
            else:
                target = num[0] + mt.origin
                mt.prejog = target
        elif kind == ":":
            mt.prejog = mt.commanded
            target = mt.commanded + num[0]  # type: ignore[index]
        else:
            mt.prejog = mt.commanded
            target = mt.actual + num[0]  # type: ignore[index]
        speed = mt.ivar(22) * 1000.0
        if speed <= 0:
            raise PmacCommandError(3, cmd, f"jog speed I{self.motor}22 is {mt.ivar(22)!r}")
        if not abs(target) <= MAX_POSITION:
            raise PmacCommandError(3, cmd, f"target {target - mt.origin:g} counts is outside the card's position "
                                           f"range +-2**47 counts")
        mt.homing = None
        mt.jog_to(self.card.time, target, speed)
        return num[1] if num else m.end()

    def _home(self, m: re.Match[str], text: str) -> None:
        self._motor_free("HM")
        self._motor_closed("HM")
        self.card.motors[self.motor].home(self.card.time)

    def _home_zero(self, m: re.Match[str], text: str) -> None:
        self._motor_free("HMZ")
        self.card.motors[self.motor].home_zero()

    def _kill(self, m: re.Match[str], text: str) -> None:
        mt = self.card.motors[self.motor]
        cs = self.card.cs_of(self.motor)
        mt.kill()
        if cs is not None and cs.running:
            cs.abort(self.card.time, f"motor {self.motor} killed")

    def _enable(self, m: re.Match[str], text: str) -> None:
        self._motor_free("$")
        self.card.motors[self.motor].enable()

    # -- coordinate-system commands ------------------------------------------------
    def _point(self, m: re.Match[str], text: str) -> None:
        cs = self._cs
        if cs.running:
            raise PmacCommandError(1, m.group(), f"&{cs.number} is running")
        cs.program_number = parse_index(m.group(1), m.group())
        cs.pc = 0

    def _cs_command(self, m: re.Match[str], text: str) -> None:
        cs = self._cs
        c = m.group()
        if c == "R":
            cs.run("R")
        elif c == "S":
            cs.run("S", step=True)
        elif c == "Q":
            cs.quit()
        elif c == "H":
            cs.feed_hold()
        else:
            now = self.card.time
            cs.abort(now)
            for mt in cs.motors():
                if mt.closed_loop and mt.path is not None and not mt.aborting:
                    mt.brake(now)

    def _cs_status(self, m: re.Match[str], text: str) -> None:
        self._out.append(cs_status(self.card, self.cs))

    def _override(self, m: re.Match[str], text: str) -> int:
        num = parse_number(text, m.end())
        if num is None:
            self._out.append(format_value(self._cs.override * 100.0))
            return m.end()
        if num[0] < 0:
            raise PmacCommandError(3, text[m.start():num[1]], f"override {num[0]!r} < 0")
        self._cs.override = num[0] / 100.0
        return num[1]
