"""A motor channel of the card: servo state, jog/home moves, kill, abort.

Positions are kept in raw encoder counts; the motor position the host sees
is ``raw - origin`` (homing moves the origin).  A motor's commanded position
comes, in order of precedence, from the coordinate system running a program
on it, from its own 1-D :class:`~robot.pmac.profile.Path` (jog, home, abort
deceleration), or it holds still.  A killed motor is open loop: zero output,
and the commanded position follows the actual one.

Jog and home moves use Ixx19 (max accel), Ixx20/Ixx21 (TA/TS), Ixx22 (jog
speed) and Ixx23 (home speed); abort uses Ixx15.  Point-to-point jogs from
rest are trapezoids (or triangles for short moves) meeting both Ixx19 and
the TA/TS minimum; changes of a jog on the fly blend from the present
commanded position and velocity.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from robot.pmac.errors import PmacValueError
from robot.pmac.profile import Line, Path, kernel_widths, limit_kernel
from robot.pmac.servo import PID, Plant

if TYPE_CHECKING:
    from robot.pmac.variables import Variables

__all__ = ["Motor"]

_VEL_EPS = 1e-9  # counts/s


class Motor:
    """Servo and trajectory state of motor ``number``."""

    def __init__(self, number: int, plant: Plant, variables: "Variables") -> None:
        self.number = number
        self.plant = plant
        self.vars = variables
        self.pid = PID()
        self.actual = plant.encoder
        self._actual_prev = self.actual
        self.commanded = self.actual
        self._cmd_prev = self.actual
        self.v_cmd = 0.0  # counts/s
        self.a_cmd = 0.0  # counts/s^2
        self.origin = 0.0
        self.path: Path | None = None
        self.cs_target: float | None = None  # set each cycle by a running CS
        self.closed_loop = True
        self.fatal_fe = False
        self.warning_fe = False
        self.aborting = False
        self.homing: str | None = None  # None | 'search' | 'settle'
        self._home_target = 0.0
        self.home_complete = False
        self.prejog = 0.0  # raw counts
        self.output = 0.0

    # -- what the host sees ------------------------------------------------------
    @property
    def position(self) -> float:
        """Actual position, motor counts (``#nP``)."""
        return self.actual - self.origin

    @property
    def commanded_position(self) -> float:
        return self.commanded - self.origin

    @property
    def following_error(self) -> float:
        """Commanded minus actual, counts (``#nF``)."""
        return self.commanded - self.actual

    @property
    def velocity(self) -> float:
        """Actual velocity, counts/s (from the last servo cycle's encoder change)."""
        return self._v_act

    _v_act = 0.0

    @property
    def moving(self) -> bool:
        """A jog, home or abort move is in progress (or a CS drives the motor)."""
        return self.path is not None or self.cs_target is not None

    def ivar(self, item: int) -> float:
        return self.vars.motor(self.number, item)

    _gains_version = -1
    _gains: tuple[float, ...] = ()

    def _refresh_gains(self) -> None:
        iv = self.ivar
        self._gains = (
            iv(30), iv(31), iv(32), iv(33), iv(35), iv(69), iv(34),
            iv(11) / 16.0, iv(12) / 16.0,
        )
        self._gains_version = self.vars.version

    # -- motion commands ------------------------------------------------------------
    def _jog_kernel(self, dv: float) -> tuple[float, float]:
        a, b = kernel_widths(self.ivar(20) / 1000.0, self.ivar(21) / 1000.0)
        return limit_kernel(a, b, dv, self.ivar(19) * 1.0e6)

    def _from_state(self, now: float) -> Path:
        v = self.v_cmd if abs(self.v_cmd) > _VEL_EPS else 0.0
        return Path(now, np.array([self.commanded]), np.array([v]) if v else None)

    def jog_velocity(self, now: float, velocity: float) -> None:
        """Jog at ``velocity`` counts/s (0: stop) from the present state."""
        path = self._from_state(now)
        dv = velocity - (self.v_cmd if path.moving else 0.0)
        a, b = self._jog_kernel(dv)
        path.cruise(now + 0.5 * (a + b), np.array([velocity]), a, b)
        self.path = path if path.moving or path.free_time > now else None

    def jog_to(self, now: float, target: float, speed: float) -> None:
        """Jog to raw position ``target`` at ``speed`` counts/s, ending at rest."""
        speed = abs(speed)
        if speed <= 0.0:
            raise PmacValueError(f"jog speed must be > 0 counts/s, got {speed!r}")
        path = self._from_state(now)
        if not path.moving:
            self._jog_from_rest(now, target, speed)
            return
        v0 = self.v_cmd
        a, b = self._jog_kernel(speed - v0)
        for _ in range(2):  # direction depends on where the ramp ends
            tc = now + 0.5 * (a + b)
            pc = self.commanded + v0 * (tc - now)
            v1 = math.copysign(speed, target - pc) if target != pc else 0.0
            a, b = self._jog_kernel(v1 - v0)
        tc = now + 0.5 * (a + b)
        pc = self.commanded + v0 * (tc - now)
        if v1 == 0.0:
            path.cruise(tc, np.array([0.0]), a, b)
        else:
            t1 = tc + abs(target - pc) / speed
            path.append(Line(tc, t1, np.array([pc]), np.array([target])), a, b)
            path.stop(*self._jog_kernel(v1))
        self.path = path

    def _jog_from_rest(self, now: float, target: float, speed: float) -> None:
        dist = abs(target - self.commanded)
        if dist <= 0.0:
            self.path = None
            return
        a_min, b = kernel_widths(self.ivar(20) / 1000.0, self.ivar(21) / 1000.0)
        amax = self.ivar(19) * 1.0e6
        a = max(a_min, speed / amax) if amax > 0 else a_min
        if dist / speed < a + b:  # too short to reach speed: lower it
            if amax > 0:
                speed = (-b + math.sqrt(b * b + 4.0 * dist / amax)) * amax / 2.0
                a = speed / amax
            if amax <= 0 or a < a_min:
                a = a_min
                speed = dist / (a_min + b) if a_min + b > 0 else speed
        h = 0.5 * (a + b)
        path = Path(now, np.array([self.commanded]))
        t0 = now + h
        t1 = t0 + dist / speed
        path.append(Line(t0, t1, np.array([self.commanded]), np.array([target])), a, b)
        path.stop(a, b)
        self.path = path

    def brake(self, now: float) -> None:
        """Decelerate to a stop at the Ixx15 rate (abort)."""
        decel = self.ivar(15) * 1.0e6
        if abs(self.v_cmd) <= _VEL_EPS:
            self.path = None
            return
        a = abs(self.v_cmd) / decel if decel > 0 else 0.0
        path = self._from_state(now)
        path.cruise(now + 0.5 * a, np.array([0.0]), a, 0.0)
        self.path = path
        self.aborting = True
        self.homing = None

    def home(self, now: float) -> None:
        """Start a home search at Ixx23 (0: home in place)."""
        speed = self.ivar(23) * 1000.0
        self.home_complete = False
        if speed == 0.0:
            self.origin = self.commanded
            self.home_complete = True
            self.homing = None
            return
        self.jog_velocity(now, speed)
        self.homing = "search"

    def home_zero(self) -> None:
        """``HMZ``: make the present commanded position zero without moving."""
        self.origin = self.commanded
        self.home_complete = True
        self.homing = None

    def kill(self) -> None:
        """Open the loop: output zero, amplifier disabled."""
        self.closed_loop = False
        self.path = None
        self.cs_target = None
        self.homing = None
        self.aborting = False
        self.output = 0.0
        self.pid.reset()

    def enable(self) -> None:
        """Close the loop at the present actual position."""
        if not self.closed_loop:
            self.closed_loop = True
            self.fatal_fe = False
            self.commanded = self._cmd_prev = self.actual
            self.v_cmd = self.a_cmd = 0.0
            self.pid.reset()

    # -- the servo cycle ---------------------------------------------------------------
    def update(self, t: float, dt: float) -> bool:
        """The servo interrupt at time ``t``; True if a fatal FE tripped.

        The plant first runs ``dt`` with the previous output; then the
        encoder is read, the commanded position for ``t`` computed and the
        new output written, so position, command and error all refer to ``t``.
        """
        self.plant.step(self.output, dt)
        self._actual_prev, self.actual = self.actual, self.plant.encoder
        self._v_act = (self.actual - self._actual_prev) / dt
        if not self.closed_loop:
            self.output = 0.0
            self.commanded = self._cmd_prev = self.actual
            self.v_cmd = self.a_cmd = 0.0
            return False
        if self.cs_target is not None:
            cmd = self.cs_target
        elif self.path is not None:
            cmd = float(self.path.position(t)[0])
            if t >= self.path.finish_time:
                self.path = None
                self.aborting = False
        else:
            cmd = self.commanded
        self._cmd_prev, self.commanded = self.commanded, cmd
        v = (cmd - self._cmd_prev) / dt
        self.a_cmd = (v - self.v_cmd) / dt
        self.v_cmd = v
        ferr = cmd - self.actual
        if self._gains_version != self.vars.version:
            self._refresh_gains()
        kp, kd, kvff, ki, kaff, out_limit, imode, limit, warn = self._gains
        self.output = self.pid.output(
            ferr,
            self._v_act / 1000.0,
            v / 1000.0,
            self.a_cmd / 1.0e6,
            kp=kp,
            kd=kd,
            kvff=kvff,
            ki=ki,
            kaff=kaff,
            limit=out_limit,
            integrate=imode == 0.0 or abs(v) <= _VEL_EPS,
        )
        fe = abs(ferr)
        self.warning_fe = warn > 0 and fe > warn
        if (limit > 0 and fe > limit) or not fe < math.inf:  # a command the servo cannot follow trips too
            self.kill()
            self.commanded = self._cmd_prev = cmd  # report the error that tripped
            self.fatal_fe = True
            return True
        if self.homing is not None:
            self._home_step(t)
        return False

    def _home_step(self, t: float) -> None:
        flag = self.plant.home_flag
        if self.homing == "search":
            lo, hi = sorted((self._actual_prev, self.actual))
            if lo <= flag <= hi and self._actual_prev != self.actual:
                self._home_target = flag + self.ivar(26) / 16.0
                self.jog_to(t, self._home_target, abs(self.ivar(23)) * 1000.0)
                self.homing = "settle"
        elif self.homing == "settle" and self.path is None:
            self.origin = self._home_target
            self.home_complete = True
            self.homing = None
