"""The card's I, P, Q and M variables, with Turbo PMAC numbering.

Each kind holds 8192 numbers (``I0..I8191`` and so on).  Motor ``n``'s
I-variables are ``Ixx`` with ``xx = 100 n + item`` (I122 is motor 1's jog
speed), coordinate system ``x``'s are ``Isx = 5000 + 100 x + item`` (I5187 is
&1's default TA).  The I-variables the model reads, their units and defaults
are in :data:`MOTOR_ITEMS`, :data:`CS_ITEMS` and :data:`GLOBAL_ITEMS`; any
other I-variable is stored and reported but has no effect.

The Ixx30..Ixx35 servo gains keep the Turbo numbering but not its internal
scale factors: they are in this model's units (DAC bits per count, per
count/ms, per count/ms^2), and their defaults are tuned for the default
:class:`robot.pmac.servo.Plant`.

Q-variables are one global set here (the card gives each coordinate system
its own offset); M-variables are plain storage (the card's M-variables are
pointers to memory; ``Mn->`` definitions are not modelled).

>>> v = Variables()
>>> v.get("I", 122), v.motor(1, 22), v.cs(1, 87)
(32.0, 32.0, 10.0)
>>> v.set("P", 7, 2.5); v.get("P", 7)
2.5
"""

from __future__ import annotations

import math

from robot.pmac.errors import PmacCommandError

__all__ = ["Variables", "MOTOR_ITEMS", "CS_ITEMS", "GLOBAL_ITEMS", "VARIABLE_COUNT", "MIN_SERVO_PERIOD", "MIN_I10"]

VARIABLE_COUNT = 8192

#: the shortest servo period the model runs (20 kHz), in seconds, and the I10 value for it
MIN_SERVO_PERIOD = 50e-6
MIN_I10 = MIN_SERVO_PERIOD * 1000.0 * 8388608.0

#: Motor I-variable items ``Ixx``: (default, meaning and units).
MOTOR_ITEMS: dict[int, tuple[float, str]] = {
    11: (32000.0, "fatal following error limit, 1/16 count (0 = no limit)"),
    12: (16000.0, "warning following error limit, 1/16 count"),
    15: (0.25, "abort / kill deceleration rate, counts/ms^2"),
    16: (32.0, "maximum program velocity, counts/ms"),
    17: (0.5, "maximum program acceleration, counts/ms^2"),
    19: (0.015625, "maximum jog / home acceleration, counts/ms^2"),
    20: (0.0, "jog / home acceleration time, ms"),
    21: (50.0, "jog / home S-curve time, ms"),
    22: (32.0, "jog speed, counts/ms"),
    23: (32.0, "home speed and direction, counts/ms (0 = home in place)"),
    26: (0.0, "home offset, 1/16 count"),
    28: (160.0, "in-position band, 1/16 count"),
    30: (80.0, "proportional gain Kp, DAC bits per count"),
    31: (860.0, "derivative gain Kd on actual velocity, DAC bits per count/ms"),
    32: (925.0, "velocity feed-forward Kvff, DAC bits per count/ms"),
    33: (0.0, "integral gain Ki, DAC bits per (count x servo cycle)"),
    34: (1.0, "integration mode: 1 = only while desired velocity is zero, 0 = always"),
    35: (3277.0, "acceleration feed-forward Kaff, DAC bits per count/ms^2"),
    69: (32767.0, "output (DAC) limit, bits"),
}

#: Coordinate-system I-variable items ``Isx`` (x = 1..8).
CS_ITEMS: dict[int, tuple[float, str]] = {
    87: (10.0, "default program acceleration time TA, ms"),
    88: (50.0, "default program S-curve time TS, ms"),
    89: (1000.0, "default program feedrate F, axis units per Isx90 ms"),
    90: (1000.0, "feedrate time units, ms"),
    94: (1644.0, "time-base (% override) slew rate, I10 units per servo cycle"),
    95: (1644.0, "feed hold slew rate, I10 units per servo cycle"),
}

#: Global I-variables.
GLOBAL_ITEMS: dict[int, tuple[float, str]] = {
    10: (3713707.0, "servo interrupt time, 1/8388608 ms (3713707 = 442.71 us)"),
}


class Variables:
    """Storage for the four kinds of variables, with the card's defaults.

    Parameters
    ----------
    motors, coord_systems : int
        How many motors and coordinate systems get default I-variables.
    """

    def __init__(self, motors: int = 8, coord_systems: int = 8) -> None:
        self._store: dict[str, dict[int, float]] = {k: {} for k in "IPQM"}
        self.version = 0  # bumped on every I-variable change, for caches
        self.reset(motors, coord_systems)

    def reset(self, motors: int = 8, coord_systems: int = 8) -> None:
        """Clear every variable and load the defaults (the card's ``$$$``)."""
        for table in self._store.values():
            table.clear()
        self.version += 1
        ivars = self._store["I"]
        for n, (value, _) in GLOBAL_ITEMS.items():
            ivars[n] = value
        for m in range(1, motors + 1):
            for item, (value, _) in MOTOR_ITEMS.items():
                ivars[100 * m + item] = value
        for x in range(1, coord_systems + 1):
            for item, (value, _) in CS_ITEMS.items():
                ivars[5000 + 100 * x + item] = value

    @staticmethod
    def _check(kind: str, n: int) -> None:
        if kind not in "IPQM" or len(kind) != 1:
            raise PmacCommandError(3, f"{kind}{n}", f"no variable kind {kind!r}")
        if not 0 <= n < VARIABLE_COUNT:
            raise PmacCommandError(3, f"{kind}{n}", f"index {n} outside 0..{VARIABLE_COUNT - 1}")

    def get(self, kind: str, n: int) -> float:
        """Value of variable ``kind`` number ``n`` (0 if never set)."""
        self._check(kind, n)
        return self._store[kind].get(n, 0.0)

    def set(self, kind: str, n: int, value: float) -> None:
        """Assign variable ``kind`` number ``n``; the value must be a finite number.

        I10 (the servo interrupt time) must give a servo period of at least
        :data:`MIN_SERVO_PERIOD` seconds: a shorter one would make every
        ``advance`` run millions of simulated cycles.
        """
        self._check(kind, n)
        try:
            value = float(value)
        except (TypeError, ValueError, OverflowError):
            raise PmacCommandError(3, f"{kind}{n}={value!r}", "expected a number") from None
        if not math.isfinite(value):
            raise PmacCommandError(3, f"{kind}{n}={value}", "the value is not a finite number")
        if kind == "I" and n == 10 and not value >= MIN_I10:
            raise PmacCommandError(3, f"I10={value:g}", f"servo interrupt time must be >= {MIN_I10:g} "
                                                          f"({MIN_SERVO_PERIOD * 1e6:g} us)")
        self._store[kind][n] = float(value)
        if kind == "I":
            self.version += 1

    def motor(self, motor: int, item: int) -> float:
        """Motor ``motor``'s I-variable ``Ixx`` item, e.g. ``motor(1, 22)`` is I122."""
        return self._store["I"].get(100 * motor + item, 0.0)

    def cs(self, cs: int, item: int) -> float:
        """Coordinate system ``cs``'s ``Isx`` item, e.g. ``cs(1, 87)`` is I5187."""
        return self._store["I"].get(5000 + 100 * cs + item, 0.0)
