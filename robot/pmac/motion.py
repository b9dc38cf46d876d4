"""A coordinate system: axis definitions and the motion program interpreter.

Motors join a coordinate system through axis definitions
``#n->{a}X{+b}Y...{+offset}``: the motor position is a linear combination of
the axes plus an offset.  While a program runs, the interpreter reads
statements ahead of the motion (as the card does: variable assignments
happen before the preceding moves finish), turns each move into a nominal
segment of a :class:`~robot.pmac.profile.Path` in axis space, and every servo
cycle evaluates the path at *program time* and writes each motor's commanded
position.  Program time runs at the time-base rate: ``%`` (override, slewed
at Isx94) and feed hold ``H`` (slewed to zero and back at Isx95).

Move timing: LINEAR and CIRCLE moves take ``distance / F`` (vector distance of
X, Y, Z, else of all axes; F in units per Isx90 ms) or ``TM``; at least the
acceleration time; longer if a motor would exceed Ixx16; each blend's TA is
stretched so no motor exceeds Ixx17.  RAPID moves are straight,
un-blended, timed by the slowest motor at its jog speed Ixx22 with jog
acceleration.  DWELL stops and waits.  ``Q`` ends the program after the
moves already computed, ``S`` runs one move, ``A`` decelerates every motor
at Ixx15 and ends the program.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Protocol

import numpy as np

from robot.pmac.errors import PmacCommandError
from robot.pmac.expr import evaluate
from robot.pmac.motor import Motor
from robot.pmac.profile import Arc, Line, Path, kernel_widths, limit_kernel
from robot.pmac.program import AXES, ProgramMemory, Statement
from robot.pmac.variables import Variables

__all__ = ["AxisDefinition", "CardState", "CoordinateSystem"]


class CardState(Protocol):
    """What a coordinate system reads and writes of its card.

    :class:`robot.pmac.card.Card` has all of it; naming it here (rather than
    importing the card) keeps the card above its coordinate systems: the card
    builds them, they never import it.
    """

    vars: Variables
    motors: Mapping[int, Motor]
    memory: ProgramMemory
    time: float

    def set_variable(self, kind: str, n: int, value: float) -> None:
        """Assign a variable (from the host or a program)."""

_FEED_AXES = (0, 1, 2)


class AxisDefinition:
    """``motor = coeffs . axes + offset`` for one motor."""

    def __init__(self, coeffs: np.ndarray, offset: float) -> None:
        self.coeffs = np.asarray(coeffs, dtype=float)
        self.offset = float(offset)

    def __repr__(self) -> str:
        return f"AxisDefinition({self.text()!r})"

    def text(self) -> str:
        """The definition as the card lists it, e.g. ``'1000X+500'``."""
        parts = []
        for c, name in zip(self.coeffs, AXES):
            if c != 0.0:
                s = _fmt(c)
                parts.append(("+" if parts and c > 0 else "") + s + name)
        if self.offset:
            parts.append(("+" if self.offset > 0 else "") + _fmt(self.offset))
        return "".join(parts) or "0"


def _fmt(v: float) -> str:
    return str(int(v)) if float(v).is_integer() else f"{v:.6f}".rstrip("0").rstrip(".")


class CoordinateSystem:
    """Coordinate system ``&number`` of ``card`` (a :class:`~robot.pmac.card.Card`, or any :class:`CardState`)."""

    def __init__(self, number: int, card: CardState) -> None:
        self.number = number
        self.card = card
        self.definitions: dict[int, AxisDefinition] = {}
        self.program_number: int | None = None  # B n; 0 = rotary
        self.pc = 0  # index of the next statement in the program
        self.running = False
        self.single_step = False
        self.hold = False
        self.override = 1.0
        self.rate = 1.0
        self.tau = 0.0
        self.path: Path | None = None
        self.exhausted = False
        self.runtime_error = ""
        self.axes = np.zeros(len(AXES))
        self.reset_modes()

    def reset_modes(self) -> None:
        """Modal program state as after power-up (Isx87..Isx89 defaults)."""
        v = self.card.vars
        self.move_mode = "LINEAR"
        self.incremental = False
        self.ta = v.cs(self.number, 87)
        self.ts = v.cs(self.number, 88)
        self.feedrate = v.cs(self.number, 89)
        self.move_time = 0.0
        self.timed = False

    # -- axes and motors -----------------------------------------------------------------
    def motors(self) -> list[Motor]:
        return [self.card.motors[n] for n in sorted(self.definitions)]

    def _matrix(self) -> tuple[np.ndarray, np.ndarray]:
        nums = sorted(self.definitions)
        m = np.array([self.definitions[n].coeffs for n in nums]).reshape(len(nums), len(AXES))
        off = np.array([self.definitions[n].offset for n in nums])
        return m, off

    def axis_positions(self) -> np.ndarray:
        """Axis positions implied by the motors' commanded positions."""
        if not self.definitions:
            return self.axes.copy()
        m, off = self._matrix()
        mpos = np.array([mt.commanded_position for mt in self.motors()]) - off
        used = np.any(m != 0.0, axis=0)
        axes = self.axes.copy()
        if np.any(used):
            sol, *_ = np.linalg.lstsq(m[:, used], mpos, rcond=None)
            axes[used] = sol
        return axes

    # -- program control -------------------------------------------------------------
    def _check_can_run(self, command: str) -> None:
        if not self.definitions:
            raise PmacCommandError(14, command, f"&{self.number} has no axis definitions")
        n = self.program_number
        if n is None:
            raise PmacCommandError(15, command, f"&{self.number} points to no program")
        if n == 0:
            if self.card.memory.rotary(self.number) is None:
                raise PmacCommandError(15, command, f"&{self.number} has no rotary buffer")
        else:
            prog = self.card.memory.program(n)
            if prog is None or not prog:
                raise PmacCommandError(15, command, f"PROG {n} does not exist or is empty")
            if self.pc >= len(prog):
                self.pc = 0
        for mt in self.motors():
            if not mt.closed_loop:
                raise PmacCommandError(12, command, f"motor {mt.number} is killed (open loop)")
            if mt.path is not None:
                raise PmacCommandError(11, command, f"motor {mt.number} is still moving")

    def run(self, command: str = "R", step: bool = False) -> None:
        """``R`` (or ``S`` with ``step``): start, resume from hold, or step."""
        if self.running:
            self.hold = False
            if step:
                self.single_step = True
            return
        self._check_can_run(command)
        self.axes = self.axis_positions()
        self.tau = 0.0
        self.rate = self.override
        self.hold = False
        self.single_step = step
        self.exhausted = False
        self.runtime_error = ""
        self.path = Path(0.0, self.axes.copy())
        self.running = True
        for mt in self.motors():
            mt.cs_target = mt.commanded

    def quit(self) -> None:
        """``Q``: stop after the moves already computed."""
        if self.running and not self.exhausted:
            self.exhausted = True
            self._close_path()

    def feed_hold(self) -> None:
        """``H``: ramp the time base to zero; ``R`` resumes."""
        if self.running:
            self.hold = True

    def abort(self, now: float, error: str = "") -> None:
        """``A``: every motor of the system decelerates at Ixx15; program ends."""
        self._release()
        self.runtime_error = error
        for mt in self.motors():
            if mt.closed_loop:
                mt.brake(now)

    def _release(self) -> None:
        self.running = False
        self.hold = False
        self.exhausted = True
        self.path = None
        for mt in self.motors():
            mt.cs_target = None

    # -- the servo cycle --------------------------------------------------------------
    def update(self, dt: float) -> None:
        """Advance program time by one servo cycle and command the motors."""
        if not self.running or self.path is None:
            return
        i10 = self.card.vars.get("I", 10)
        target = 0.0 if self.hold else self.override
        slew = self.card.vars.cs(self.number, 95 if self.hold else 94) / i10
        if self.rate < target:
            self.rate = min(target, self.rate + slew)
        elif self.rate > target:
            self.rate = max(target, self.rate - slew)
        self.tau += self.rate * dt
        self._plan(dt)
        if self.path is None:
            return
        pos = self.path.position(self.tau)
        m, off = self._matrix()
        targets = m @ pos + off
        for mt, p in zip(self.motors(), targets):
            mt.cs_target = float(p) + mt.origin
        if self.exhausted and self.tau >= self.path.finish_time:
            if self.program_number and not self.single_step and not self.runtime_error:
                prog = self.card.memory.program(self.program_number) or ()
                if self.pc >= len(prog):
                    self.pc = 0
            self._release()

    # -- look-ahead interpreter ----------------------------------------------------
    def _h(self) -> float:
        a, b = kernel_widths(self.ta / 1000.0, self.ts / 1000.0)
        return 0.5 * (a + b)

    def _horizon(self) -> float:
        assert self.path is not None
        return self.path.end_time if self.path.moving else self.path.free_time

    def _plan(self, dt: float) -> None:
        guard = 0
        while not self.exhausted and self.path is not None:
            lookahead = self._h() + 3.0 * dt * max(self.rate, 1.0)
            if self._horizon() >= self.tau + lookahead:
                return
            stmt = self._next_statement()
            if stmt is None:
                if self.program_number == 0:  # rotary: wait for the host
                    if self.path.moving and self.path.end_time - self.tau <= self._h() + 2 * dt:
                        self._close_path()
                    return
                self.exhausted = True
                self._close_path()
                return
            try:
                moved = self._execute(stmt)
            except PmacCommandError as exc:
                self.abort(self.card.time, f"run-time error in {stmt.text!r}: {exc}")
                return
            if moved and self.single_step:
                self.exhausted = True
                self._close_path()
            guard += 1
            if guard > 100000:
                self.abort(self.card.time, "program computes without moving")
                return

    def _next_statement(self) -> Statement | None:
        if self.program_number == 0:
            rot = self.card.memory.rotary(self.number)
            return rot.pop() if rot is not None else None
        prog = self.card.memory.program(self.program_number or -1) or ()
        if self.pc >= len(prog):
            return None
        stmt = prog[self.pc]
        self.pc += 1
        return stmt

    def _close_path(self) -> None:
        if self.path is not None and self.path.moving:
            a, b = kernel_widths(self.ta / 1000.0, self.ts / 1000.0)
            self.path.stop(a, b)

    def _value(self, tree: tuple) -> float:
        return evaluate(tree, self.card.vars.get)

    def _execute(self, stmt: Statement) -> bool:
        op = stmt.op
        if op in ("LINEAR", "RAPID", "CIRCLE1", "CIRCLE2"):
            self.move_mode = op
        elif op == "ABS":
            self.incremental = False
        elif op == "INC":
            self.incremental = True
        elif op == "TA":
            self.ta = max(self._value(stmt.args[0]), 0.0)
        elif op == "TS":
            self.ts = max(self._value(stmt.args[0]), 0.0)
        elif op == "TM":
            self.move_time = max(self._value(stmt.args[0]), 0.0)
            self.timed = True
        elif op == "F":
            f = self._value(stmt.args[0])
            if f <= 0:
                raise PmacCommandError(3, stmt.text, f"feedrate must be > 0, got {f!r}")
            self.feedrate = f
            self.timed = False
        elif op in ("DWELL", "DELAY"):
            self._close_path()
            assert self.path is not None
            start = max(self.path.free_time, self.tau)
            self.path.rest_until(start + max(self._value(stmt.args[0]), 0.0) / 1000.0)
        elif op == "ASSIGN":
            kind, n, tree = stmt.args
            self.card.set_variable(kind, n, self._value(tree))
        elif op == "RETURN":
            if self.program_number:
                prog = self.card.memory.program(self.program_number) or ()
                self.pc = len(prog)
        elif op == "MOVE":
            self._move(stmt)
            return True
        return False

    def _targets(self, stmt: Statement) -> np.ndarray:
        target = self.axes.copy()
        for name, tree in stmt.args[0]:
            i = AXES.index(name)
            v = self._value(tree)
            target[i] = target[i] + v if self.incremental else v
        return target

    def _speed(self) -> float:
        return self.feedrate / (self.card.vars.cs(self.number, 90) / 1000.0)

    def _move(self, stmt: Statement) -> None:
        assert self.path is not None
        start = self.axes.copy()
        target = self._targets(stmt)
        m, _ = self._matrix()
        if self.move_mode == "RAPID":
            self._rapid(start, target, m)
        elif self.move_mode == "LINEAR":
            self._linear(start, target, m)
        else:
            self._circle(stmt, start, target, m)
        self.axes = target

    def _move_time(self, length: float) -> float:
        if self.timed:
            return self.move_time / 1000.0
        return length / self._speed()

    def _place(self, make: Callable[[float, float], Line | Arc], t_move: float, m: np.ndarray) -> None:
        """Append a blended segment of duration ``t_move`` built by ``make(t0, T)``."""
        assert self.path is not None
        a, b = kernel_widths(self.ta / 1000.0, self.ts / 1000.0)
        t_move = max(t_move, a + b)
        dv_axes = make(0.0, t_move).v0 - self.path.end_velocity
        for i, mt in enumerate(self.motors()):
            a, b = limit_kernel(a, b, float(m[i] @ dv_axes), mt.ivar(17) * 1.0e6)
        t_move = max(t_move, a + b)
        h = 0.5 * (a + b)
        if self.path.moving:
            t0 = self.path.end_time
        else:
            t0 = max(self.path.free_time, self.tau) + h
        if h > 0 and t0 - h < self.tau:  # late: shorten the ramp rather than jump
            scale = max(t0 - self.tau, 0.0) / h
            a, b = a * scale, b * scale
        self.path.append(make(t0, t_move), a, b)

    def _linear(self, start: np.ndarray, target: np.ndarray, m: np.ndarray) -> None:
        d = target - start
        length = float(np.linalg.norm(d[list(_FEED_AXES)])) or float(np.linalg.norm(d))
        t_move = self._move_time(length)
        for i, mt in enumerate(self.motors()):
            vmax = mt.ivar(16) * 1000.0
            if vmax > 0:
                t_move = max(t_move, abs(float(m[i] @ d)) / vmax)
        self._place(lambda t0, T: Line(t0, t0 + T, start, target), t_move, m)

    def _rapid(self, start: np.ndarray, target: np.ndarray, m: np.ndarray) -> None:
        assert self.path is not None
        self._close_path()
        d = target - start
        t_move, a, b = 0.0, 0.0, 0.0
        for i, mt in enumerate(self.motors()):
            dm = abs(float(m[i] @ d))
            speed = mt.ivar(22) * 1000.0
            if speed > 0:
                t_move = max(t_move, dm / speed)
            ka, kb = kernel_widths(mt.ivar(20) / 1000.0, mt.ivar(21) / 1000.0)
            ka, kb = limit_kernel(ka, kb, dm / max(t_move, 1e-9), mt.ivar(19) * 1.0e6)
            a, b = max(a, ka), max(b, kb)
        if t_move <= 0.0:
            return
        a, b = max(a, b), b
        for i, mt in enumerate(self.motors()):
            a, b = limit_kernel(a, b, abs(float(m[i] @ d)) / t_move, mt.ivar(19) * 1.0e6)
        t_move = max(t_move, a + b)
        t0 = max(self.path.free_time, self.tau) + 0.5 * (a + b)
        self.path.append(Line(t0, t0 + t_move, start, target), a, b)
        self.path.stop(a, b)

    def _circle(self, stmt: Statement, start: np.ndarray, target: np.ndarray, m: np.ndarray) -> None:
        ccw = self.move_mode == "CIRCLE2"
        p0 = start[:2]
        p1 = target[:2]
        centre_words = dict(stmt.args[1])
        radius_tree = stmt.args[2]
        if centre_words:
            off = np.array([self._value(centre_words.get(k, ("num", 0.0))) for k in "IJ"])
            centre = p0 + off
        elif radius_tree is not None:
            centre = _centre_from_radius(p0, p1, self._value(radius_tree), ccw, stmt.text)
        else:  # no centre given: the card moves linearly
            self._linear(start, target, m)
            return
        r0 = float(np.linalg.norm(p0 - centre))
        r1 = float(np.linalg.norm(p1 - centre))
        if r0 <= 0.0:
            raise PmacCommandError(3, stmt.text, "circle centre at the start point")
        th0 = math.atan2(p0[1] - centre[1], p0[0] - centre[0])
        th1 = math.atan2(p1[1] - centre[1], p1[0] - centre[0])
        if ccw:
            sweep = (th1 - th0) % (2.0 * math.pi)
        else:
            sweep = -((th0 - th1) % (2.0 * math.pi))
        if abs(sweep) < 1e-9:
            sweep = 2.0 * math.pi if ccw else -2.0 * math.pi
        arc = abs(sweep) * 0.5 * (r0 + r1)
        other = target[2:3] - start[2:3]
        length = math.hypot(arc, float(np.linalg.norm(other)))
        c = (float(centre[0]), float(centre[1]))

        def make(t0: float, T: float) -> Arc:
            return Arc(t0, t0 + T, start, target, (0, 1), c, r0, r1, th0, sweep)

        self._place(make, self._move_time(length), m)


def _centre_from_radius(p0: np.ndarray, p1: np.ndarray, r: float, ccw: bool, text: str) -> np.ndarray:
    chord = p1 - p0
    d = float(np.linalg.norm(chord))
    if d == 0.0 or abs(r) < d / 2.0 - 1e-9:
        raise PmacCommandError(
            3, text, f"radius {r!r} cannot join points {d!r} apart"
        )
    h = math.sqrt(max(r * r - d * d / 4.0, 0.0))
    left = np.array([-chord[1], chord[0]]) / d
    side = 1.0 if ccw else -1.0
    if r < 0:
        side = -side
    return (p0 + p1) / 2.0 + side * h * left
