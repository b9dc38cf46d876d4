"""The card: variables, motors, coordinate systems, memory and servo clock.

Time is simulated and deterministic: nothing happens between calls, and
:meth:`Card.tick` / :meth:`Card.advance` run whole servo cycles of I10
(default 442.71 us).  Each cycle every running coordinate system computes its
motors' commanded positions, then every motor runs its servo loop and plant;
the commanded and actual positions of each cycle are recorded in the trace.

>>> card = Card()
>>> round(card.servo_period * 1e6, 2)
442.71
>>> card.advance(0.01)
22
>>> trace = card.trace(1)
>>> len(trace.time), float(trace.actual[-1])
(22, 0.0)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from robot.pmac.errors import PmacValueError
from robot.pmac.motion import CoordinateSystem
from robot.pmac.motor import Motor
from robot.pmac.program import ProgramMemory
from robot.pmac.servo import Plant
from robot.pmac.variables import MIN_SERVO_PERIOD, Variables

__all__ = ["Card", "Trace", "MAX_CYCLES_PER_CALL"]

_I10_UNITS_PER_MS = 8388608.0

#: the most servo cycles one :meth:`Card.advance` or :meth:`Card.tick` runs
MAX_CYCLES_PER_CALL = 1_000_000


class Trace(NamedTuple):
    """Per-cycle record of one motor (numpy arrays of equal length).

    ``time`` in s; ``commanded`` and ``actual`` in motor counts (origin as
    at the time of the cycle); ``following_error`` is their difference.
    """

    time: np.ndarray
    commanded: np.ndarray
    actual: np.ndarray

    @property
    def following_error(self) -> np.ndarray:
        return self.commanded - self.actual


class Card:
    """A software Turbo PMAC.

    Parameters
    ----------
    motors : int
        Number of motors (1..32).
    coord_systems : int
        Number of coordinate systems (1..16).
    memory : int
        Words of user memory for program and rotary buffers.
    plants : sequence of Plant, optional
        One plant per motor; default :class:`~robot.pmac.servo.Plant()` each.
    servo_period : float, optional
        Servo period in seconds; sets I10.  Default I10 = 3713707 (442.71 us).
    trace : bool
        Record commanded and actual positions every cycle.
    """

    def __init__(
        self,
        motors: int = 8,
        coord_systems: int = 8,
        memory: int = 4096,
        plants: Sequence[Plant] | None = None,
        servo_period: float | None = None,
        trace: bool = True,
    ) -> None:
        if not 1 <= motors <= 32:
            raise PmacValueError(f"motors must be 1..32, got {motors!r}")
        if not 1 <= coord_systems <= 16:
            raise PmacValueError(f"coord_systems must be 1..16, got {coord_systems!r}")
        if plants is not None and len(plants) != motors:
            raise PmacValueError(f"need {motors} plants, got {len(plants)}")
        self.n_motors = motors
        self.n_cs = coord_systems
        self.vars = Variables(motors, coord_systems)
        if servo_period is not None:
            if not MIN_SERVO_PERIOD <= servo_period < math.inf:
                raise PmacValueError(f"servo_period must be >= {MIN_SERVO_PERIOD:g} s (and finite), got {servo_period!r}")
            self.vars.set("I", 10, servo_period * 1000.0 * _I10_UNITS_PER_MS)
        self.memory = ProgramMemory(memory)
        self.time = 0.0
        self.cycles = 0
        self._tracing = trace
        self._plants = list(plants) if plants is not None else None
        self.motors: dict[int, Motor] = {}
        self.coord_systems: dict[int, CoordinateSystem] = {}
        self._build()

    def _build(self) -> None:
        plants = self._plants or [Plant() for _ in range(self.n_motors)]
        self.motors = {n: Motor(n, plants[n - 1], self.vars) for n in range(1, self.n_motors + 1)}
        self.coord_systems = {x: CoordinateSystem(x, self) for x in range(1, self.n_cs + 1)}
        self._trace: dict[int, tuple[list[float], list[float]]] = {
            n: ([], []) for n in self.motors
        }
        self._trace_t: list[float] = []

    def reset(self) -> None:
        """``$$$``: defaults for every variable, buffers erased, motors at rest.

        The plants keep their physical position; positions restart from it.
        """
        self.vars.reset(self.n_motors, self.n_cs)
        self.memory.delete_all()
        for p in self._plants or []:
            p.velocity = 0.0
        old = self.motors
        for mt in old.values():  # a plant driven to an impossible state restarts at 0
            if not (math.isfinite(mt.plant.position) and math.isfinite(mt.plant.velocity)):
                mt.plant.position = mt.plant.velocity = 0.0
        self._build()
        for n, mt in self.motors.items():
            mt.plant = old[n].plant
            mt.plant.velocity = 0.0
            mt.actual = mt.commanded = mt._cmd_prev = mt._actual_prev = mt.plant.encoder

    # -- clock ------------------------------------------------------------------------------
    @property
    def servo_period(self) -> float:
        """Servo period in seconds (from I10)."""
        return self.vars.get("I", 10) / _I10_UNITS_PER_MS / 1000.0

    def tick(self, n: int = 1) -> None:
        """Run ``n`` servo cycles (at most :data:`MAX_CYCLES_PER_CALL`)."""
        if not 0 <= n <= MAX_CYCLES_PER_CALL:
            raise PmacValueError(f"cannot run {n!r} servo cycles in one call; expected 0..{MAX_CYCLES_PER_CALL}")
        for _ in range(int(n)):
            self._cycle()

    def advance(self, seconds: float) -> int:
        """Run the servo cycles that fit in ``seconds``; return how many.

        One call runs at most :data:`MAX_CYCLES_PER_CALL` cycles (about 7 minutes
        of card time at the default I10): a longer span is refused rather than
        left to run for hours; call ``advance`` in a loop for it.
        """
        if not 0 <= seconds < math.inf:
            raise PmacValueError(f"cannot advance by {seconds!r} s")
        n = math.floor(seconds / self.servo_period + 1e-9)
        if n > MAX_CYCLES_PER_CALL:
            raise PmacValueError(
                f"advance({seconds!r}) is {n} servo cycles of {self.servo_period * 1e6:.2f} us; one call runs at "
                f"most {MAX_CYCLES_PER_CALL} ({MAX_CYCLES_PER_CALL * self.servo_period:.1f} s)"
            )
        self.tick(n)
        return n

    def _cycle(self) -> None:
        dt = self.servo_period
        t = self.time + dt
        for cs in self.coord_systems.values():
            cs.update(dt)
        tripped = []
        for mt in self.motors.values():
            if mt.update(t, dt):
                tripped.append(mt)
        for mt in tripped:
            self._fatal_following_error(mt, t)
        self.time = t
        self.cycles += 1
        if self._tracing:
            self._trace_t.append(t)
            for n, mt in self.motors.items():
                cmd, act = self._trace[n]
                cmd.append(mt.commanded - mt.origin)
                act.append(mt.actual - mt.origin)

    def _fatal_following_error(self, motor: Motor, t: float) -> None:
        """Kill the motor; a program running on it is ended, its motors killed."""
        cs = self.cs_of(motor.number)
        if cs is not None and cs.running:
            for other in cs.motors():
                other.kill()
            cs.abort(t, f"fatal following error on motor {motor.number}")

    # -- lookup ---------------------------------------------------------------------------
    def cs_of(self, motor: int) -> CoordinateSystem | None:
        """The coordinate system motor ``motor`` is defined in, if any."""
        for cs in self.coord_systems.values():
            if motor in cs.definitions:
                return cs
        return None

    def set_variable(self, kind: str, n: int, value: float) -> None:
        """Assign a variable (from the host or a program)."""
        self.vars.set(kind, n, value)

    # -- data gathering -------------------------------------------------------------------
    def trace(self, motor: int) -> Trace:
        """Everything recorded for ``motor`` since the start or :meth:`clear_trace`."""
        if motor not in self.motors:
            raise PmacValueError(f"no motor {motor!r}; the card has 1..{self.n_motors}")
        cmd, act = self._trace[motor]
        return Trace(np.array(self._trace_t), np.array(cmd), np.array(act))

    def clear_trace(self) -> None:
        """Forget the recorded trace."""
        self._trace_t.clear()
        for cmd, act in self._trace.values():
            cmd.clear()
            act.clear()
