"""One joint's closed loop: PID servo filter, amplifier and motor plant.

Each servo cycle the card reads the encoder, compares it with the commanded
position and writes an output (a 16-bit DAC value, ``+-32767``)::

    u = Kp*FE + Ki*sum(FE) - Kd*Vact + Kvff*Vcmd + Kaff*Acmd,   |u| <= Ixx69

with ``FE`` the following error in counts and velocities in counts/ms (the
gains are Ixx30..Ixx35; see :mod:`robot.pmac.variables` for units).  The
amplifier turns ``u`` into torque; the motor is an inertia with viscous
damping::

    dv/dt = (max_accel * (u + bias) / 32767) - v / time_constant

integrated exactly over the servo period (zero-order hold), and the encoder
reports the position quantised to ``resolution`` counts.

>>> plant = Plant()
>>> pid = PID()
>>> for _ in range(2000):   # hold position 100 counts from rest
...     u = pid.output(100.0 - plant.encoder, plant.velocity / 1000, 0.0, 0.0,
...                    kp=80, kd=860, kvff=925, ki=0, kaff=3277, limit=32767,
...                    integrate=True)
...     plant.step(u, 0.000442)
>>> round(plant.encoder)
100
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from robot.pmac.errors import PmacValueError

__all__ = ["Plant", "PID", "DAC_FULL_SCALE"]

#: the servo output at full scale (a 16-bit DAC: 32767 counts)
DAC_FULL_SCALE = 32767.0


@dataclass
class Plant:
    """Amplifier + motor + encoder of one axis, in encoder counts.

    Parameters
    ----------
    max_accel : float
        Acceleration at full output from rest, counts/s^2.
    time_constant : float
        Mechanical time constant inertia/damping, s (no-load speed is
        ``max_accel * time_constant``).
    resolution : float
        Encoder resolution in counts (0 = ideal).
    bias : float
        Constant disturbance at the amplifier input, DAC bits (gravity, a
        load); a PID without integral action then settles off target.
    home_flag : float
        Raw encoder position of the home switch edge, counts.
    position, velocity : float
        Initial state, counts and counts/s.
    """

    max_accel: float = 1.0e7
    time_constant: float = 0.05
    resolution: float = 1.0 / 32.0
    bias: float = 0.0
    home_flag: float = 0.0
    position: float = 0.0
    velocity: float = 0.0

    def __post_init__(self) -> None:
        if not self.max_accel > 0:
            raise PmacValueError(f"max_accel must be > 0 counts/s^2, got {self.max_accel!r}")
        if not self.time_constant > 0:
            raise PmacValueError(f"time_constant must be > 0 s, got {self.time_constant!r}")
        if self.resolution < 0:
            raise PmacValueError(f"resolution must be >= 0 counts, got {self.resolution!r}")

    @property
    def encoder(self) -> float:
        """The position as the encoder reads it, counts."""
        if self.resolution <= 0.0:
            return self.position
        return math.floor(self.position / self.resolution + 0.5) * self.resolution

    def step(self, output: float, dt: float) -> None:
        """Advance ``dt`` seconds with the amplifier input held at ``output``."""
        tau = self.time_constant
        v_inf = self.max_accel * tau * (output + self.bias) / DAC_FULL_SCALE
        decay = math.exp(-dt / tau)
        dv = self.velocity - v_inf
        self.position += v_inf * dt + dv * tau * (1.0 - decay)
        self.velocity = v_inf + dv * decay


class PID:
    """The servo filter state of one motor (integrator); see module docs."""

    def __init__(self) -> None:
        self.integral = 0.0
        self.last_output = 0.0

    def reset(self) -> None:
        """Clear the integrator (on kill and when the loop closes)."""
        self.integral = 0.0
        self.last_output = 0.0

    def output(
        self,
        ferr: float,
        v_act: float,
        v_cmd: float,
        a_cmd: float,
        *,
        kp: float,
        kd: float,
        kvff: float,
        ki: float,
        kaff: float,
        limit: float,
        integrate: bool,
    ) -> float:
        """One servo cycle's output; velocities in counts/ms, accel counts/ms^2."""
        if integrate and ki != 0.0:
            self.integral += ferr
        u = kp * ferr + ki * self.integral - kd * v_act + kvff * v_cmd + kaff * a_cmd
        if u > limit or u < -limit:
            if integrate and ki != 0.0:
                self.integral -= ferr  # no wind-up while saturated
            u = limit if u > 0 else -limit
        self.last_output = u
        return u
